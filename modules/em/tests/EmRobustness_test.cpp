// Numerical robustness of EM (issue 6 "Numerics"): an update whose smoother
// finds no trajectory is skipped and counted with θ kept, and the M-step stays
// finite with constant controls and with data that drive variances to a_min.
#include "../../filter/tests/ThesisWorld.h"
#include <gtest/gtest.h>

#include <cmath>

#include "Synthetic.h"
#include "amm/em/Em.h"
#include "amm/em/MStep.h"

using namespace amm;
using motion::Channel;
using motion::Control;
using motion::MotionParams;

namespace
{
using test::World;
/// The thesis world with range σ 2 m (ThesisWorld.h).
World thesisWorld(size_t steps, uint32_t seed) { return test::thesisWorld(steps, 2.0, seed); }

void expectFinite(const MotionParams& p, double a_min)
{
    for (int c = 0; c < motion::kNumChannels; ++c)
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

TEST(EmRobustness, UpdateWithoutSmoothedTrajectoryIsCountedAndKeepsTheta)
{
    World w = thesisWorld(130, 4);
    filter::ParticleFilter pf(filter::FilterConfig{}, w.map, MotionParams{}, 11);
    pf.initialize();
    filter::BackwardSmootherConfig sc;
    sc.method = filter::SmootherMethod::Ffbsi;  // needs the backward weights (IMH does not: see below)
    em::OnlineEm online(em::EmConfig{}, sc, {}, 5);
    // θ whose transition density is zero for every particle pair: the variances
    // are below any floor (denormal), 0.5/s overflows.
    MotionParams degenerate;
    degenerate.a = {{{0, 0, 1e-320}, {0, 0, 1e-320}, {0, 0, 1e-320}}};
    size_t k = 0;
    for (; k < 60; ++k)
    {
        pf.step(w.ds.steps[k]);
        online.afterStep(pf);
    }
    ASSERT_GT(online.updates(), 0u);
    ASSERT_EQ(online.failedUpdates(), 0u);
    const size_t updates_before = online.updates();
    for (; k < 66; ++k)
    {
        pf.setParams(degenerate);
        pf.step(w.ds.steps[k]);
        EXPECT_FALSE(online.afterStep(pf)) << k;
        EXPECT_EQ(pf.params().a, degenerate.a);  // θ kept
        EXPECT_FALSE(std::isnan(pf.lastStats().estimate.x) || std::isnan(pf.lastStats().estimate.y));
    }
    EXPECT_EQ(online.failedUpdates(), 6u);
    EXPECT_EQ(online.updates(), updates_before);
    // Good θ again: updates resume, estimates and θ finite, filter on track.
    pf.setParams(MotionParams{});
    double late = 0;
    for (; k < w.ds.steps.size(); ++k)
    {
        const auto& st = pf.step(w.ds.steps[k]);
        online.afterStep(pf);
        ASSERT_FALSE(std::isnan(st.estimate.x) || std::isnan(st.estimate.y)) << k;
        if (k >= 100) late = std::max(late, std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y));
    }
    EXPECT_GT(online.updates(), updates_before + 10);
    EXPECT_EQ(online.failedUpdates(), 6u);
    expectFinite(pf.params(), em::MStepOptions{}.a_min);
    EXPECT_LT(late, 5.0);
}

TEST(EmRobustness, ConstantZeroControlsStayFinite)
{
    // v = w = 0 throughout: the regressor is (0, 0, 1), only a_c1 is seen.
    MotionParams truth;
    truth.a[0] = {0.5, 0.05, 0.05};
    auto still = [](mrpt::random::CRandomGenerator&) { return Control{0.0, 0.0, 1.0}; };
    for (const bool prior : {true, false})
    {
        SCOPED_TRACE(prior ? "prior 1" : "no prior");
        em::MStepOptions opt;
        if (!prior) opt.prior_weight = 0.0;
        const em::MStepData d = em::test::directData(1200, truth, still, 21);
        const auto r = em::MStep(opt).run(d, MotionParams{});
        expectFinite(r, opt.a_min);
        // The total variance at the operating point (a_c1) is what the data say.
        EXPECT_NEAR(r.params.variance(Channel::V, 0, 0), 0.05, 4 * 0.05 * std::sqrt(2.0 / 1200));
    }
}

TEST(EmRobustness, ConstantControlsThroughTheFullChainStayFinite)
{
    MotionParams truth;
    truth.a[1] = {0.02, 0.5, 0.01};
    auto constant = [](mrpt::random::CRandomGenerator&) { return Control{3.0, 0.1, 1.0}; };
    MotionParams start;
    start.learn_bias = true;
    const em::MStepData d = em::test::chainData(1200, truth, start, constant, 22);
    const em::MStepOptions opt;
    const auto r = em::MStep(opt).run(d, start);
    expectFinite(r, opt.a_min);
}

TEST(EmRobustness, EveryVarianceDrivenToTheFloorStaysFinite)
{
    // Zero errors in V and W with constant controls: both channels' coefficients
    // go to a_min; the likelihood there is large but finite.
    auto constant = [](mrpt::random::CRandomGenerator&) { return Control{3.0, 0.1, 1.0}; };
    const em::MStepData d0 = em::test::directData(600, MotionParams{}, constant, 23);
    em::MStepData d;
    for (const auto& s : d0.samples())
    {
        motion::InverseResult inv = s.inv;
        inv.forward.vel.V = inv.backward.vel.V = s.u.v;
        inv.forward.vel.W = inv.backward.vel.W = s.u.w;
        d.add(s.u, inv, 1.0);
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
            EXPECT_LT(r.params.variance(static_cast<Channel>(c), 3.0, 0.1), 1e-4) << c;
        }
        // And from a previous estimate already at the floor (the next EM iteration).
        const auto r2 = em::MStep(opt).run(d, r.params);
        expectFinite(r2, opt.a_min);
    }
}

TEST(EmRobustness, FloorThenGoodDataStaysFinite)
{
    // From an estimate at the floor, M-steps on data with real noise stay finite
    // and move every variance up.
    MotionParams floor;
    for (int c = 0; c < 2; ++c) floor.a[c] = {1e-6, 1e-6, 1e-6};
    const em::MStepData d = em::test::directData(20000, MotionParams{}, em::test::regionsDesign, 24);
    const em::MStepOptions opt;
    MotionParams theta = floor;
    for (int it = 0; it < 6; ++it)
    {
        const auto r = em::MStep(opt).run(d, theta);
        expectFinite(r, opt.a_min);
        for (int c = 0; c < 2; ++c) EXPECT_GT(r.params.variance(static_cast<Channel>(c), 3.0, 0.1), 0.1);
        theta = r.params;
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
    const em::MStepData d = em::test::directData(20000, truth, em::test::regionsDesign, 24);
    const em::MStepOptions opt;
    MotionParams theta = floor;
    for (int it = 0; it < 6; ++it)
    {
        const auto r = em::MStep(opt).run(d, theta);
        expectFinite(r, opt.a_min);
        theta = r.params;
        std::printf("from the floor, M-step %d (converged %d, iterations %d/%d): V %.4g %.4g %.4g, W %.4g %.4g %.4g\n", it,
                    r.converged(), r.channels[0].iterations, r.channels[1].iterations, theta.a[0][0], theta.a[0][1],
                    theta.a[0][2], theta.a[1][0], theta.a[1][1], theta.a[1][2]);
    }
    for (int c = 0; c < 2; ++c)
    {
        EXPECT_NEAR(theta.variance(static_cast<Channel>(c), 3.0, 0.1), truth.variance(static_cast<Channel>(c), 3.0, 0.1),
                    0.2 * truth.variance(static_cast<Channel>(c), 3.0, 0.1));
        // Every coefficient off the floor and near the truth (0.05).
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(theta.a[c][k], 0.05, 0.015) << "channel " << c << " coefficient " << k;
    }
    // And already after one M-step.
    const auto once = em::MStep(opt).run(d, floor);
    for (int c = 0; c < 2; ++c)
        for (int k = 0; k < 3; ++k) EXPECT_GT(once.params.a[c][k], 0.02) << "channel " << c << " coefficient " << k;
}
