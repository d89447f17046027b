#include "ThesisWorld.h"
#include "amm/filter/ParticleFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <tuple>
#include <cmath>

using namespace amm;

namespace
{
using test::World;
using test::thesisWorld;
}  // namespace

TEST(ParticleFilter, ConvergesFromUniformStartOnThesisWorld)
{
    std::vector<double> late_err;
    for (uint32_t seed = 1; seed <= 5; ++seed)
    {
        World w = thesisWorld(200, 2.0, seed);
        filter::FilterConfig cfg;  // 500 particles, uniform over 400 × 400
        filter::ParticleFilter pf(cfg, w.map, motion::MotionParams{}, 100 + seed);
        pf.initialize();
        double sum = 0;
        int n = 0;
        for (size_t k = 0; k < w.ds.steps.size(); ++k)
        {
            const auto& st = pf.step(w.ds.steps[k]);  // estimate of x_{k+1}
            if (k >= 100)
            {
                sum += std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y);
                ++n;
            }
        }
        late_err.push_back(sum / n);
    }
    std::sort(late_err.begin(), late_err.end());
    for (double e : late_err) std::printf("mean error steps 100-200: %.2f\n", e);
    EXPECT_LT(late_err[2], 2.0);  // median over seeds: below the range noise std
    EXPECT_LT(late_err[4], 5.0);  // every seed converged
}

TEST(ParticleFilter, InflatedProposalIsReweightedToTheModel)
{
    // One prediction step from a fixed pose, no observation: the weighted
    // particles of an inflated or mixture proposal must have the model's moments.
    auto moments = [](double kvw, double kg, double alpha) {
        filter::FilterConfig cfg;
        cfg.particles = 400000;
        cfg.init = filter::FilterConfig::Init::Gaussian;
        cfg.init_std_xy_m = 0;
        cfg.init_std_yaw_deg = 0;
        cfg.resample_beta = 1e-9;  // never resample
        cfg.keep_history = false;
        cfg.proposal_inflation_vw = kvw;
        cfg.proposal_inflation_g = kg;
        cfg.proposal_mixture = alpha;
        motion::MotionParams p;
        p.a = {{{0, 0, 0.3}, {0, 0, 0.05}, {0, 0, 0.01}}};
        filter::ParticleFilter pf(cfg, io::BeaconMap{}, p, 3);
        pf.initialize();
        data::Step s;
        s.u = {2.0, 0.3, 1.0};
        pf.step(s);
        std::vector<double> w;
        filter::normaliseLogWeights(pf.logWeights(), w);
        const auto& ps = pf.particles();
        double mx = 0, my = 0, vx = 0, vy = 0;
        for (size_t i = 0; i < ps.size(); ++i)
        {
            mx += w[i] * ps.x[i];
            my += w[i] * ps.y[i];
        }
        for (size_t i = 0; i < ps.size(); ++i)
        {
            vx += w[i] * (ps.x[i] - mx) * (ps.x[i] - mx);
            vy += w[i] * (ps.y[i] - my) * (ps.y[i] - my);
        }
        return std::array<double, 4>{mx, my, vx, vy};
    };
    const auto ref = moments(1, 1, 0);
    for (const auto& [k, kg, a] : {std::tuple{4.0, 1.0, 1.0}, std::tuple{4.0, 25.0, 0.5}, std::tuple{9.0, 25.0, 0.3}})
    {
        const auto m = moments(k, kg, a);
        EXPECT_NEAR(m[0], ref[0], 0.01) << k << " " << a;
        EXPECT_NEAR(m[1], ref[1], 0.01) << k << " " << a;
        EXPECT_NEAR(m[2] / ref[2], 1.0, 0.05) << k << " " << a;
        EXPECT_NEAR(m[3] / ref[3], 1.0, 0.05) << k << " " << a;
    }
    // An unweighted inflated cloud would be much wider: the test can fail.
    EXPECT_GT(ref[2], 0.1);
}

TEST(ParticleFilter, RangeBearingLandmarksLocaliseAndFixHeading)
{
    // Same world observed as CObservationBearingRange (range σ 2 m, bearing σ 2°):
    // the bearing makes the heading observable, so the yaw error must be small too.
    World w = thesisWorld(150, 2.0, 4);
    mrpt::random::CRandomGenerator rng(8);
    for (size_t k = 0; k < w.ds.steps.size(); ++k)
    {
        auto& s = w.ds.steps[k];
        const auto& x = w.truth[k + 1];
        s.ranges.clear();
        for (const auto& b : w.map.beacons)
            s.bearings.push_back({b.id, std::hypot(b.x - x.x, b.y - x.y) + 2.0 * rng.drawGaussian1D_normalized(),
                                  motion::wrapToPi(std::atan2(b.y - x.y, b.x - x.x) - x.yaw +
                                                   2.0 * M_PI / 180 * rng.drawGaussian1D_normalized())});
    }
    filter::FilterConfig cfg;
    cfg.particles = 2000;
    filter::ParticleFilter pf(cfg, w.map, motion::MotionParams{}, 9);
    pf.initialize();
    double exy = 0, eyaw = 0;
    int n = 0;
    for (size_t k = 0; k < w.ds.steps.size(); ++k)
    {
        const auto& st = pf.step(w.ds.steps[k]);
        if (k >= 50)
        {
            exy += std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y);
            eyaw += std::abs(motion::wrapToPi(st.estimate.yaw - w.truth[k + 1].yaw));
            ++n;
        }
    }
    std::printf("mean error %.2f m, %.2f deg\n", exy / n, eyaw / n * 180 / M_PI);
    EXPECT_LT(exy / n, 2.0);
    EXPECT_LT(eyaw / n, 3.0 * M_PI / 180);
}
