// Numerical robustness of the particle filter and the backward smoother
// (issue 6 "Numerics"): observations no particle can explain are counted and
// skipped, estimates and weights never become NaN, and the filter recovers when
// good data return; a smoother window without weight throws naming the step.
//
// The per-measurement outlier gate and unknown-ID counts belong to the sensor
// model (modules/sensors tests its own); here the test-local RangeSensor
// (TestWorld.h) gates like it, and with its gate off the non-finite terms
// reach the filter, which turns NaN into −∞ and rejects an all-zero step.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "TestWorld.h"
#include "amm/core/Log.h"
#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/ParticleFilter.h"

using namespace amm;

namespace
{
using test::World;
using VelocityFilter = filter::ParticleFilter<motion::VelocityModel>;
/// The thesis world with range σ 2 m (TestWorld.h).
World thesisWorld(size_t steps, uint32_t seed) { return test::thesisWorld(steps, 2.0, seed); }

constexpr size_t kSteps = 140, kBadFrom = 60, kBadTo = 70;  // bad data on steps [60, 70)

struct RunResult
{
    std::vector<double> err;  ///< position error per step
    bool nan = false;
    size_t rejected = 0, rejected_flags = 0;  ///< the filter's: steps no particle explains
    size_t gated = 0, unknown = 0;            ///< the sensor's: ranges skipped
    std::vector<std::string> warnings;
};

/// Runs the filter on the thesis world with `corrupt` applied to the ranges of
/// the steps in [kBadFrom, kBadTo); checks weights and estimates for NaN at
/// every step.
RunResult run(const std::function<void(std::vector<test::RangeMeasurement>&)>& corrupt, bool gate = true,
              uint32_t seed = 3)
{
    World w = thesisWorld(kSteps, seed);
    for (size_t k = kBadFrom; k < kBadTo; ++k) corrupt(w.ranges[k]);
    RunResult r;
    log::ScopedSink capture([&](log::Level level, const std::string& m) {
        if (level == log::Level::Warning) r.warnings.push_back(m);
    });
    filter::FilterConfig cfg;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 100 + seed);
    pf.initialize();
    test::RangeSensor sensor(w.beacons, 2.0, gate);
    test::runOnWorld(pf, w, sensor, [&](size_t k, const filter::StepStats& st) {
        if (st.observation_rejected) ++r.rejected_flags;
        if (std::isnan(st.estimate.x) || std::isnan(st.estimate.y) || std::isnan(st.estimate.yaw) ||
            std::isnan(st.ess))
            r.nan = true;
        for (double l : pf.logWeights())
            if (std::isnan(l)) r.nan = true;
        for (size_t i = 0; i < pf.particles().size(); ++i)
            if (!std::isfinite(pf.particles().x[i]) || !std::isfinite(pf.particles().y[i])) r.nan = true;
        r.err.push_back(std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y));
    });
    r.rejected = pf.rejectedObservations();
    r.gated = sensor.gated;
    r.unknown = sensor.unknown;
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
    const RunResult r = run([](std::vector<test::RangeMeasurement>&) {});
    expectRecovers(r);
    EXPECT_EQ(r.rejected, 0u);
    EXPECT_EQ(r.gated, 0u);
    EXPECT_EQ(r.unknown, 0u);
    EXPECT_TRUE(r.warnings.empty());
}

TEST(FilterRobustness, OutlierRangeOfAMillionMetresIsRejectedAndCounted)
{
    // Every range of the step is 1e6 m: no particle can explain it. The
    // sensor's gate skips each measurement; the steps become prediction-only.
    const RunResult r = run([](std::vector<test::RangeMeasurement>& s) {
        for (auto& m : s) m.range_m = 1e6;
    });
    EXPECT_EQ(r.gated, 4 * (kBadTo - kBadFrom));  // each measurement counts
    EXPECT_EQ(r.rejected, 0u);                     // nothing reached the filter
    EXPECT_EQ(r.rejected_flags, 0u);
    expectRecovers(r);
}

TEST(FilterRobustness, OneOutlierAmongGoodRangesIsRejected)
{
    const RunResult r = run([](std::vector<test::RangeMeasurement>& s) { s[1].range_m = 1e6; });
    EXPECT_EQ(r.gated, kBadTo - kBadFrom);
    EXPECT_EQ(r.rejected, 0u);
    expectRecovers(r);
    // The three good ranges kept the estimate: no jump during the bad steps.
    for (size_t k = kBadFrom; k < kBadTo; ++k) EXPECT_LT(r.err[k], 5.0) << k;
}

TEST(FilterRobustness, NonFiniteRangesAreRejected)
{
    auto corrupt = [](std::vector<test::RangeMeasurement>& s) {
        s[0].range_m = std::numeric_limits<double>::quiet_NaN();
        s[1].range_m = std::numeric_limits<double>::infinity();
        s[2].range_m = 1e300;
        s[3].range_m = -1e300;
    };
    // Gated by the sensor: each measurement counted.
    const RunResult g = run(corrupt);
    EXPECT_EQ(g.gated, 4 * (kBadTo - kBadFrom));
    EXPECT_EQ(g.rejected, 0u);
    expectRecovers(g);
    // Ungated: NaN and −∞ log-likelihoods reach the filter, which finds no
    // particle explaining the step, skips it, counts it and warns.
    const RunResult r = run(corrupt, /*gate=*/false);
    EXPECT_EQ(r.gated, 0u);
    EXPECT_EQ(r.rejected, kBadTo - kBadFrom);
    EXPECT_EQ(r.rejected_flags, kBadTo - kBadFrom);
    ASSERT_EQ(r.warnings.size(), kBadTo - kBadFrom);  // the first 10 are reported
    EXPECT_NE(r.warnings[0].find("step " + std::to_string(kBadFrom + 1) + ":"), std::string::npos) << r.warnings[0];
    expectRecovers(r);
    // A rejected step is a prediction-only step: the same run as with the gate.
    EXPECT_EQ(r.err, g.err);
}

TEST(FilterRobustness, BeaconAbsentFromTheMapIsCounted)
{
    const RunResult r = run([](std::vector<test::RangeMeasurement>& s) {
        for (auto& m : s) m.beacon_id += 1000;
    });
    EXPECT_EQ(r.unknown, 4 * (kBadTo - kBadFrom));
    EXPECT_EQ(r.rejected, 0u);  // no observation applied: a prediction-only step
    expectRecovers(r);
}

TEST(FilterRobustness, LandmarksOutOfRangeForTenStepsDeadReckons)
{
    const RunResult r = run([](std::vector<test::RangeMeasurement>& s) { s.clear(); });
    EXPECT_EQ(r.rejected, 0u);
    expectRecovers(r);
}

namespace
{
/// A second sensor model: NaN at every particle on the bad steps.
class NanOnBadSteps : public filter::SensorModel
{
   public:
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override
    {
        if (view.step < kBadFrom + 1 || view.step >= kBadTo + 1) return false;
        for (size_t i = 0; i < view.particles.size(); ++i) loglik[i] = std::numeric_limits<double>::quiet_NaN();
        return true;  // NaN counts as −inf
    }
};
}  // namespace

TEST(FilterRobustness, ExtraLikelihoodOfMinusInfEverywhereIsRejected)
{
    const World w = thesisWorld(kSteps, 5);
    VelocityFilter pf(filter::FilterConfig{}, motion::VelocityNoise{}, 7);
    pf.initialize();
    test::RangeSensor ranges(w.beacons, 2.0);
    NanOnBadSteps extra;
    size_t warnings = 0;
    log::ScopedSink capture([&](log::Level, const std::string&) { ++warnings; });
    double late = 0;
    for (size_t k = 0; k < w.steps(); ++k)
    {
        ranges.setObservation(w.ranges[k]);
        const auto& st = pf.step(w.controls[k], {&ranges, &extra});
        ASSERT_FALSE(std::isnan(st.estimate.x) || std::isnan(st.estimate.y)) << k;
        if (k >= kBadTo + 30) late = std::max(late, std::hypot(st.estimate.x - w.truth[k + 1].x,
                                                               st.estimate.y - w.truth[k + 1].y));
    }
    EXPECT_EQ(pf.rejectedObservations(), kBadTo - kBadFrom);
    EXPECT_EQ(warnings, kBadTo - kBadFrom);
    EXPECT_LT(late, 5.0);
}

TEST(FilterRobustness, AtMostTenRejectionWarnings)
{
    std::vector<std::string> warnings;
    log::ScopedSink capture([&](log::Level, const std::string& m) { warnings.push_back(m); });
    filter::FilterConfig cfg;
    cfg.particles = 50;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 8);
    struct Impossible : filter::SensorModel
    {
        bool addLogLikelihood(const filter::ParticleView& v, double* ll) override
        {
            for (size_t i = 0; i < v.particles.size(); ++i) ll[i] = -std::numeric_limits<double>::infinity();
            return true;
        }
    } impossible;
    for (int t = 0; t < 25; ++t) pf.step({3.0, 0.1, 1.0}, {&impossible});
    EXPECT_EQ(pf.rejectedObservations(), 25u);
    EXPECT_EQ(warnings.size(), 10u);
    EXPECT_EQ(warnings.back(), "step 10: every particle has zero likelihood; observation skipped");
}

namespace
{
using Record = filter::StepRecord<filter::ParticleSet, motion::VelocityControl>;

std::vector<Record> history(size_t T, size_t N)
{
    std::vector<Record> h(T + 1);
    Rng rng = Rng::stream(1, Stream::Test);
    for (size_t t = 0; t <= T; ++t)
    {
        auto& r = h[t];
        r.particles.resize(N);
        for (size_t i = 0; i < N; ++i) r.particles.set(i, {3.0 * t + rng.gaussian(), rng.gaussian(), 0.0});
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

void expectThrowsNamingStep(const std::vector<Record>& h, size_t T, filter::SmootherMethod m, size_t step)
{
    filter::BackwardSmootherConfig cfg;
    cfg.method = m;
    Rng rng = Rng::stream(2, Stream::Test);
    try
    {
        filter::backwardSmooth<motion::VelocityModel>(filter::HistoryWindow(h, 0, 0, T), cfg, motion::VelocityNoise{},
                                                      rng);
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
    Rng rng = Rng::stream(2, Stream::Test);
    const auto clean = history(T, N);
    EXPECT_NO_THROW(filter::backwardSmooth<motion::VelocityModel>(filter::HistoryWindow(clean, 0, 0, T), {},
                                                                  motion::VelocityNoise{}, rng));
}
