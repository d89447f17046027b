// Numerical robustness of the particle filter and the backward smoother
// (issue 6 "Numerics"): observations no particle can explain are counted and
// skipped, estimates and weights never become NaN, and the filter recovers when
// good data return; a smoother window without weight throws naming the step.
#include "ThesisWorld.h"
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/ParticleFilter.h"

using namespace amm;

namespace
{
using test::World;
/// The thesis world with range σ 2 m (ThesisWorld.h).
World thesisWorld(size_t steps, uint32_t seed) { return test::thesisWorld(steps, 2.0, seed); }

constexpr size_t kSteps = 140, kBadFrom = 60, kBadTo = 70;  // bad data on steps [60, 70)

struct RunResult
{
    std::vector<double> err;  ///< position error per step
    bool nan = false;
    size_t rejected = 0, unknown = 0, rejected_flags = 0;
};

/// Runs the filter on the thesis world with `corrupt` applied to the steps in
/// [kBadFrom, kBadTo); checks weights and estimates for NaN at every step.
RunResult run(const std::function<void(data::Step&)>& corrupt, uint32_t seed = 3)
{
    World w = thesisWorld(kSteps, seed);
    for (size_t k = kBadFrom; k < kBadTo; ++k) corrupt(w.ds.steps[k]);
    filter::FilterConfig cfg;
    filter::ParticleFilter pf(cfg, w.map, motion::MotionParams{}, 100 + seed);
    pf.initialize();
    RunResult r;
    for (size_t k = 0; k < w.ds.steps.size(); ++k)
    {
        const auto& st = pf.step(w.ds.steps[k]);
        if (st.observation_rejected) ++r.rejected_flags;
        if (std::isnan(st.estimate.x) || std::isnan(st.estimate.y) || std::isnan(st.estimate.yaw) ||
            std::isnan(st.ess))
            r.nan = true;
        for (double l : pf.logWeights())
            if (std::isnan(l)) r.nan = true;
        for (size_t i = 0; i < pf.particles().size(); ++i)
            if (!std::isfinite(pf.particles().x[i]) || !std::isfinite(pf.particles().y[i])) r.nan = true;
        r.err.push_back(std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y));
    }
    r.rejected = pf.rejectedObservations();
    r.unknown = pf.unknownBeaconMeasurements();
    return r;
}

/// Converged before the bad data, back below 5 m within 30 steps after it and
/// staying there.
void expectRecovers(const RunResult& r)
{
    EXPECT_FALSE(r.nan);
    EXPECT_LT(r.err[kBadFrom - 1], 5.0) << "not converged before the bad data";
    double worst_late = 0;
    for (size_t k = kBadTo + 30; k < r.err.size(); ++k) worst_late = std::max(worst_late, r.err[k]);
    EXPECT_LT(worst_late, 5.0) << "error at the end of the bad data: " << r.err[kBadTo - 1];
    std::printf("error before %.2f m, end of bad data %.2f m, from 30 steps after %.2f m (worst)\n",
                r.err[kBadFrom - 1], r.err[kBadTo - 1], worst_late);
}
}  // namespace

TEST(FilterRobustness, CleanRunIsTheReference)
{
    const RunResult r = run([](data::Step&) {});
    expectRecovers(r);
    EXPECT_EQ(r.rejected, 0u);
    EXPECT_EQ(r.unknown, 0u);
}

TEST(FilterRobustness, OutlierRangeOfAMillionMetresIsRejectedAndCounted)
{
    // Every range of the step is 1e6 m: no particle can explain it.
    const RunResult r = run([](data::Step& s) {
        for (auto& m : s.ranges) m.range_m = 1e6;
    });
    EXPECT_EQ(r.rejected, 4 * (kBadTo - kBadFrom));  // each measurement counts
    EXPECT_EQ(r.rejected_flags, kBadTo - kBadFrom);
    expectRecovers(r);
}

TEST(FilterRobustness, OneOutlierAmongGoodRangesIsRejected)
{
    const RunResult r = run([](data::Step& s) { s.ranges[1].range_m = 1e6; });
    EXPECT_EQ(r.rejected, kBadTo - kBadFrom);
    expectRecovers(r);
    // The three good ranges kept the estimate: no jump during the bad steps.
    for (size_t k = kBadFrom; k < kBadTo; ++k) EXPECT_LT(r.err[k], 5.0) << k;
}

TEST(FilterRobustness, NonFiniteRangesAreRejected)
{
    const RunResult r = run([](data::Step& s) {
        s.ranges[0].range_m = std::numeric_limits<double>::quiet_NaN();
        s.ranges[1].range_m = std::numeric_limits<double>::infinity();
        s.ranges[2].range_m = 1e300;
        s.ranges[3].range_m = -1e300;
    });
    EXPECT_EQ(r.rejected, 4 * (kBadTo - kBadFrom));
    expectRecovers(r);
}

TEST(FilterRobustness, BeaconAbsentFromTheMapIsCounted)
{
    const RunResult r = run([](data::Step& s) {
        for (auto& m : s.ranges) m.beacon_id += 1000;
    });
    EXPECT_EQ(r.unknown, 4 * (kBadTo - kBadFrom));
    EXPECT_EQ(r.rejected, 0u);  // no observation applied: a prediction-only step
    expectRecovers(r);
}

TEST(FilterRobustness, LandmarksOutOfRangeForTenStepsDeadReckons)
{
    const RunResult r = run([](data::Step& s) { s.ranges.clear(); });
    EXPECT_EQ(r.rejected, 0u);
    expectRecovers(r);
}

TEST(FilterRobustness, ExtraLikelihoodOfMinusInfEverywhereIsRejected)
{
    World w = thesisWorld(kSteps, 5);
    filter::ParticleFilter pf(filter::FilterConfig{}, w.map, motion::MotionParams{}, 7);
    pf.setExtraLikelihood([](const data::Step& s, const filter::ParticleSet&, std::vector<double>& ll) {
        if (s.t < kBadFrom + 1 || s.t >= kBadTo + 1) return false;
        for (double& l : ll) l = std::numeric_limits<double>::quiet_NaN();  // NaN counts as −inf
        return true;
    });
    pf.initialize();
    double late = 0;
    for (size_t k = 0; k < w.ds.steps.size(); ++k)
    {
        const auto& st = pf.step(w.ds.steps[k]);
        ASSERT_FALSE(std::isnan(st.estimate.x) || std::isnan(st.estimate.y)) << k;
        if (k >= kBadTo + 30) late = std::max(late, std::hypot(st.estimate.x - w.truth[k + 1].x,
                                                               st.estimate.y - w.truth[k + 1].y));
    }
    EXPECT_EQ(pf.rejectedObservations(), kBadTo - kBadFrom);
    EXPECT_LT(late, 5.0);
}

namespace
{
std::vector<filter::StepRecord> history(size_t T, size_t N)
{
    std::vector<filter::StepRecord> h(T + 1);
    mrpt::random::CRandomGenerator rng(1);
    for (size_t t = 0; t <= T; ++t)
    {
        auto& r = h[t];
        r.particles.resize(N);
        for (size_t i = 0; i < N; ++i)
        {
            r.particles.x[i] = 3.0 * t + rng.drawGaussian1D_normalized();
            r.particles.y[i] = rng.drawGaussian1D_normalized();
            r.particles.yaw[i] = 0.0;
        }
        r.logw.assign(N, -std::log(static_cast<double>(N)));
        if (t > 0)
        {
            r.ancestors.resize(N);
            for (size_t i = 0; i < N; ++i) r.ancestors[i] = static_cast<uint32_t>(i);
        }
        r.u = {3.0, 0.0, 1.0};
    }
    return h;
}

void expectThrowsNamingStep(const std::vector<filter::StepRecord>& h, size_t T, filter::SmootherMethod m,
                            size_t step)
{
    filter::BackwardSmootherConfig cfg;
    cfg.method = m;
    mrpt::random::CRandomGenerator rng(2);
    try
    {
        filter::backwardSmooth(filter::HistoryWindow(h, 0, 0, T), cfg, motion::MotionParams{}, rng);
        ADD_FAILURE() << "no exception";
    }
    catch (const std::runtime_error& e)
    {
        EXPECT_NE(std::string(e.what()).find("step " + std::to_string(step)), std::string::npos) << e.what();
    }
}
}  // namespace

TEST(FilterRobustness, SmootherWindowWithoutWeightThrowsNamingTheStep)
{
    const size_t T = 8, N = 50;
    auto h = history(T, N);
    for (auto& r : h) r.logw.assign(N, -std::numeric_limits<double>::infinity());
    expectThrowsNamingStep(h, T, filter::SmootherMethod::Ffbsi, T);
    expectThrowsNamingStep(h, T, filter::SmootherMethod::Imh, T);
}

TEST(FilterRobustness, SmootherStepWithoutWeightThrowsNamingThatStep)
{
    const size_t T = 8, N = 50;
    auto h = history(T, N);
    for (auto& l : h[3].logw) l = std::numeric_limits<double>::quiet_NaN();
    expectThrowsNamingStep(h, T, filter::SmootherMethod::Ffbsi, 3);
    expectThrowsNamingStep(h, T, filter::SmootherMethod::Imh, 3);
    // The clean history smooths.
    mrpt::random::CRandomGenerator rng(2);
    EXPECT_NO_THROW(filter::backwardSmooth(filter::HistoryWindow(history(T, N), 0, 0, T), {},
                                           motion::MotionParams{}, rng));
}
