// EM learns the odometry model's noise from data that follow the model with
// known noise (OdometryWorld.h): the learned variances at the two operating
// points of the data (straight legs, turns) within ±20 % of the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include "OdometryWorld.h"
#include "amm/em/Em.h"

using namespace amm;

namespace
{
motion::MotionParams truthParams()
{
    motion::MotionParams p = motion::MotionParams::odometryDefaults();
    constexpr double kDeg = M_PI / 180.0;
    p.a = {{{0.05 * 0.05, 1e-6, 0.005 * 0.005},      // X: 5 % of d, 5 mm
            {0.02 * 0.02, 1e-6, 0.005 * 0.005},      // Y: 2 % of d, 5 mm
            {(2 * kDeg) * (2 * kDeg), 0.1 * 0.1, (0.3 * kDeg) * (0.3 * kDeg)}}};  // P
    return p;
}

filter::FilterConfig filterConfig()
{
    filter::FilterConfig fc;
    fc.particles = std::getenv("NP") ? std::atoi(std::getenv("NP")) : 800;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = 2.0;
    fc.init_y_m = 2.0;
    fc.init_yaw_deg = 0.0;
    fc.init_std_xy_m = 0.1;
    fc.init_std_yaw_deg = 2.0;
    fc.range_std_m = 0.05;
    return fc;
}
}  // namespace

TEST(OdometryEm, BatchEmLearnsKnownOdometryNoise)
{
    const motion::MotionParams truth = truthParams();
    const auto w = test::odometryWorld(400, truth, 0.05, 11);
    em::EmConfig ec;
    ec.batch_iterations = std::getenv("IT") ? std::atoi(std::getenv("IT")) : 12;
    ec.overrelax = std::getenv("OMEGA") ? std::atof(std::getenv("OMEGA")) : 1.0;
    const motion::MotionParams start = motion::MotionParams::odometryDefaults();
    const em::BatchResult br = em::batchEm(w.ds, w.map, filterConfig(), start, ec, {}, {}, 5, {});
    ASSERT_FALSE(br.trace.empty());
    for (const auto& it : br.trace) std::cout << "iteration: log-evidence " << it.log_evidence << " s_X(0.2,0) " << it.params.variance(motion::Channel::V, 0.2, 0) << "\n";
    struct Op
    {
        const char* name;
        double d, r;
    };
    for (const Op op : {Op{"straight", 0.2, 0.0}, Op{"turn", 0.05, 0.25}})
        for (int c = 0; c < 3; ++c)
        {
            const auto ch = static_cast<motion::Channel>(c);
            const double s_true = truth.variance(ch, op.d, op.r), s_learned = br.params.variance(ch, op.d, op.r),
                         s_start = start.variance(ch, op.d, op.r);
            std::cout << op.name << " s_" << motion::channelName(motion::MotionModel::Odometry, ch)
                      << ": start/true " << s_start / s_true << ", learned/true " << s_learned / s_true << "\n";
            EXPECT_NEAR(s_learned / s_true, 1.0, 0.2)
                << op.name << " channel " << motion::channelName(motion::MotionModel::Odometry, ch);
        }
}

TEST(OdometryEm, OnlineEmRunsOnOdometryAndMovesTowardTheTruth)
{
    const motion::MotionParams truth = truthParams();
    const auto w = test::odometryWorld(1200, truth, 0.05, 12);
    const motion::MotionParams start = motion::MotionParams::odometryDefaults();
    filter::ParticleFilter pf(filterConfig(), w.map, start, 3);
    pf.initialize();
    em::OnlineEm online({}, {}, {}, 3);
    for (const auto& s : w.ds.steps)
    {
        pf.step(s);
        online.afterStep(pf);
    }
    EXPECT_GT(online.updates(), 200u);
    for (auto [d, r] : {std::pair{0.2, 0.0}, {0.05, 0.25}})
        for (int c = 0; c < 3; ++c)
            std::cout << "online d=" << d << " ch " << c << " learned/true "
                      << pf.params().variance(static_cast<motion::Channel>(c), d, r) / truth.variance(static_cast<motion::Channel>(c), d, r) << "\n";
    // X on the straight legs: the default starts 4× too low in variance.
    const double ratio = pf.params().variance(motion::Channel::V, 0.2, 0.0) / truth.variance(motion::Channel::V, 0.2, 0.0);
    std::cout << "online: s_X(straight) learned/true " << ratio << "\n";
    EXPECT_NEAR(ratio, 1.0, 0.35);
}
