// Numerical robustness of EM (issue 6 "Numerics"): an update whose smoother
// finds no trajectory is skipped and counted with θ kept, and the M-step stays
// finite with constant controls and with data that drive variances to a_min.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "FilterRun.h"
#include "Synthetic.h"
#include "amm/core/Log.h"
#include "amm/em/Em.h"
#include "amm/em/MStep.h"
#include "amm/sim/Simulator.h"

using namespace amm;
using motion::VelocityControl;
using motion::VelocityModel;
using MotionParams = motion::VelocityNoise;

namespace
{
constexpr int V = VelocityModel::V;

/// The thesis world (sim::SimConfig's defaults: v = 3, w = 0.1, 4 beacons,
/// range σ 2 m, true noise 0.05 everywhere) over `steps` steps.
sim::SimResult thesisWorld(int steps, uint64_t seed)
{
    sim::SimConfig c;
    c.steps = steps;
    return sim::simulate(c, seed);
}

void expectFinite(const motion::NoiseTable& p, double a_min)
{
    for (int c = 0; c < motion::kChannels; ++c)
    {
        for (int k = 0; k < 3; ++k)
        {
            EXPECT_TRUE(std::isfinite(p.a[c][k])) << c << k;
            if (c < 2) { EXPECT_GE(p.a[c][k], a_min) << c << k; }
        }
        EXPECT_TRUE(std::isfinite(p.b[c])) << c;
    }
}

void expectFinite(const em::MStepResult& r, double a_min)
{
    expectFinite(r.params, a_min);
    for (int c = 0; c < 2; ++c)
    {
        EXPECT_TRUE(r.channels[c].learned);
        EXPECT_TRUE(std::isfinite(r.channels[c].log_likelihood)) << c;
        EXPECT_TRUE(std::isfinite(r.channels[c].objective)) << c;
        EXPECT_FALSE(std::isnan(r.channels[c].decrement)) << c;
        for (int k = 0; k < 3; ++k) EXPECT_FALSE(std::isnan(r.channels[c].identifiability.a_std_error[k]));
    }
    EXPECT_FALSE(r.summary().empty());
}
}  // namespace

namespace
{
/// 60 good steps with online EM, 6 steps under a degenerate θ (every update
/// fails), then good θ again to the end (130 steps); `late` is the largest
/// position error over steps ≥ 100.
void degenerateThetaRun(uint64_t world_seed, uint64_t filter_seed, uint64_t em_seed, double& late)
{
    const sim::SimResult w = thesisWorld(130, world_seed);
    filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, MotionParams{}, filter_seed);
    pf.initialize();
    sensors::BeaconRangeSensor ranges(w.map, sensors::RangeSensorConfig{});
    std::vector<std::string> warnings;
    const log::ScopedSink capture([&](log::Level l, const std::string& m) {
        if (l == log::Level::Warning) warnings.push_back(m);
    });
    filter::BackwardSmootherConfig sc;
    sc.method = filter::SmootherMethod::Ffbsi;  // needs the backward weights (IMH does not: see below)
    em::OnlineEm<VelocityModel> online(em::EmConfig{}, sc, {}, em_seed);
    // θ whose transition density is zero for every particle pair: the variances
    // are below any floor (denormal), 0.5/s overflows.
    MotionParams degenerate;
    degenerate.a = {{{0, 0, 1e-320}, {0, 0, 1e-320}, {0, 0, 1e-320}}};
    size_t k = 0;
    test::stepThrough(w.dataset, ranges, pf, 0, 60, [&](size_t, const filter::StepStats&) { online.afterStep(pf); });
    k = 60;
    ASSERT_GT(online.updates(), 0u);
    ASSERT_EQ(online.failedUpdates(), 0u);
    ASSERT_TRUE(warnings.empty());
    const size_t updates_before = online.updates();
    for (; k < 66; ++k)
    {
        pf.setNoise(degenerate);
        test::stepThrough(w.dataset, ranges, pf, k, k + 1);
        EXPECT_FALSE(online.afterStep(pf)) << k;
        EXPECT_EQ(pf.noise(), degenerate);  // θ kept, learn flags and all
        EXPECT_FALSE(std::isnan(pf.lastStats().estimate.x) || std::isnan(pf.lastStats().estimate.y));
    }
    EXPECT_EQ(online.failedUpdates(), 6u);
    EXPECT_EQ(online.updates(), updates_before);
    // Each failure is a warning naming the step.
    ASSERT_EQ(warnings.size(), 6u);
    for (size_t i = 0; i < 6; ++i)
        EXPECT_EQ(warnings[i].find("step " + std::to_string(61 + i) + ": EM update skipped: "), 0u) << warnings[i];
    // Good θ again: updates resume, estimates and θ finite, filter on track.
    pf.setNoise(MotionParams{});
    late = 0;
    test::stepThrough(w.dataset, ranges, pf, k, 0, [&](size_t j, const filter::StepStats& st) {
        online.afterStep(pf);
        ASSERT_FALSE(std::isnan(st.estimate.x) || std::isnan(st.estimate.y)) << j;
        if (j >= 100) late = std::max(late, std::hypot(st.estimate.x - w.truth[j + 1].x, st.estimate.y - w.truth[j + 1].y));
    });
    EXPECT_GT(online.updates(), updates_before + 10);
    EXPECT_EQ(online.failedUpdates(), 6u);
    expectFinite(pf.noise(), em::MStepOptions{}.a_min);
}
}  // namespace

// The bound on the late tracking error (5 m, range σ 2 m) is the old one; the
// spread with the new streams (DISABLED_LateErrorSpreadOverSeeds, seeds 1–20):
// median 3.37 m, range 2.42–4.64 m: every seed is below it.
TEST(EmRobustness, UpdateWithoutSmoothedTrajectoryIsCountedAndKeepsTheta)
{
    double late = 0;
    degenerateThetaRun(4, 11, 5, late);
    std::printf("largest position error over steps 100-130: %.2f m\n", late);
    EXPECT_LT(late, 5.0);
}

TEST(EmRobustness, DISABLED_LateErrorSpreadOverSeeds)
{
    std::vector<double> late(20);
    for (uint64_t seed = 1; seed <= 20; ++seed) degenerateThetaRun(seed, seed + 100, seed + 200, late[seed - 1]);
    std::sort(late.begin(), late.end());
    std::printf("late error: median %.2f range %.2f-%.2f (sorted:", 0.5 * (late[9] + late[10]), late.front(), late.back());
    for (double x : late) std::printf(" %.2f", x);
    std::printf(")\n");
}

TEST(EmRobustness, ConstantZeroControlsStayFinite)
{
    // v = w = 0 throughout: the regressor is (0, 0, 1), only a_c1 is seen.
    MotionParams truth;
    truth.a[0] = {0.5, 0.05, 0.05};
    auto still = [](Rng&) { return VelocityControl{0.0, 0.0, 1.0}; };
    for (const bool prior : {true, false})
    {
        SCOPED_TRACE(prior ? "prior 1" : "no prior");
        em::MStepOptions opt;
        if (!prior) opt.prior_weight = 0.0;
        const auto d = em::test::directData(1200, truth, still, 21);
        const auto r = em::MStep(opt).run(d, MotionParams{});
        expectFinite(r, opt.a_min);
        // The total variance at the operating point (a_c1) is what the data say.
        EXPECT_NEAR(r.params.variance(V, {0, 0}), 0.05, 4 * 0.05 * std::sqrt(2.0 / 1200));
    }
}

TEST(EmRobustness, ConstantControlsThroughTheFullChainStayFinite)
{
    MotionParams truth;
    truth.a[1] = {0.02, 0.5, 0.01};
    auto constant = [](Rng&) { return VelocityControl{3.0, 0.1, 1.0}; };
    MotionParams start;
    start.learn_bias = true;
    const auto d = em::test::chainData(1200, truth, constant, 22);  // branch posteriors under start
    const em::MStepOptions opt;
    const auto r = em::MStep(opt).run(d, start);
    expectFinite(r, opt.a_min);
}

TEST(EmRobustness, EveryVarianceDrivenToTheFloorStaysFinite)
{
    // Zero errors in V and W with constant controls: both channels' coefficients
    // go to a_min; the likelihood there is large but finite.
    auto constant = [](Rng&) { return VelocityControl{3.0, 0.1, 1.0}; };
    const auto d0 = em::test::directData(600, MotionParams{}, constant, 23);
    em::test::VelocityData d;
    for (const auto& s : d0.samples())
    {
        motion::InverseResult inv = s.transition;
        inv.forward.vel.V = inv.backward.vel.V = s.u.v;
        inv.forward.vel.W = inv.backward.vel.W = s.u.w;
        d.add({s.u, inv});
    }
    for (const double a_min : {1e-6, 1e-12})
    for (const double prior : {0.0, 1.0})
    {
        SCOPED_TRACE("a_min " + std::to_string(a_min) + ", prior " + std::to_string(prior));
        em::MStepOptions opt;
        opt.a_min = a_min;
        opt.prior_weight = prior;
        const auto r = em::MStep(opt).run(d, MotionParams{});
        expectFinite(r, opt.a_min);
        for (int c = 0; c < 2; ++c)
        {
            // Without prior every coefficient sits at a_min; with it, a_cw (regressor
            // w² = 0.01) stops where the prior balances the data, the total variance
            // is still near the floor.
            if (prior == 0.0)
            {
                for (int k = 0; k < 3; ++k) EXPECT_EQ(r.params.a[c][k], a_min) << c << k;
            }
            EXPECT_LT(r.params.variance(c, {3.0, 0.1}), 1e-4) << c;
        }
        // And from a previous estimate already at the floor (the next EM iteration).
        const auto r2 = em::MStep(opt).run(d, r.as(MotionParams{}));
        expectFinite(r2, opt.a_min);
    }
}

TEST(EmRobustness, FloorThenGoodDataStaysFinite)
{
    // From an estimate at the floor, M-steps on data with real noise stay finite
    // and move every variance up.
    MotionParams floor;
    for (int c = 0; c < 2; ++c) floor.a[c] = {1e-6, 1e-6, 1e-6};
    const auto d = em::test::directData(20000, MotionParams{}, em::test::regionsDesign, 24);
    const em::MStepOptions opt;
    MotionParams theta = floor;
    for (int it = 0; it < 6; ++it)
    {
        const auto r = em::MStep(opt).run(d, theta);
        expectFinite(r, opt.a_min);
        for (int c = 0; c < 2; ++c) EXPECT_GT(r.params.variance(c, {3.0, 0.1}), 0.1);
        theta = r.as(theta);
    }
}

// Warm-started at the floor, the projected Newton M-step used to report
// convergence at a_Vv ≈ a_Vw ≈ a_min, a_V1 ≈ 0.24 (the variance of the mixed
// regions lumped into the constant term) although the data (truth 0.05
// everywhere, three control regions) determine all three coefficients: in
// η = log a the gradient of a coefficient at the floor is ∝ a, so the
// decrement test passed there. MStep now restarts floored coefficients from a
// lifted start and keeps the better objective; the first M-step recovers.
TEST(EmRobustness, FloorThenGoodDataRecovers)
{
    // After an estimate at the floor, data with real noise bring it back up.
    MotionParams floor;
    for (int c = 0; c < 2; ++c) floor.a[c] = {1e-6, 1e-6, 1e-6};
    const MotionParams truth;
    const auto d = em::test::directData(20000, truth, em::test::regionsDesign, 24);
    const em::MStepOptions opt;
    MotionParams theta = floor;
    for (int it = 0; it < 6; ++it)
    {
        const auto r = em::MStep(opt).run(d, theta);
        expectFinite(r, opt.a_min);
        theta = r.as(theta);
        std::printf("from the floor, M-step %d (converged %d, iterations %d/%d): V %.4g %.4g %.4g, W %.4g %.4g %.4g\n", it,
                    r.converged(), r.channels[0].iterations, r.channels[1].iterations, theta.a[0][0], theta.a[0][1],
                    theta.a[0][2], theta.a[1][0], theta.a[1][1], theta.a[1][2]);
    }
    for (int c = 0; c < 2; ++c)
    {
        EXPECT_NEAR(theta.variance(c, {3.0, 0.1}), truth.variance(c, {3.0, 0.1}), 0.2 * truth.variance(c, {3.0, 0.1}));
        // Every coefficient off the floor and near the truth (0.05).
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(theta.a[c][k], 0.05, 0.015) << "channel " << c << " coefficient " << k;
    }
    // And already after one M-step.
    const auto once = em::MStep(opt).run(d, floor);
    for (int c = 0; c < 2; ++c)
        for (int k = 0; k < 3; ++k) EXPECT_GT(once.params.a[c][k], 0.02) << "channel " << c << " coefficient " << k;
}
