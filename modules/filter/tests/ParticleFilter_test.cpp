// The particle filter over the generic motion and sensor models: convergence
// on the thesis world, the proposal's importance weights, several sensor
// models at once, weights and evidence of a step, resampling, determinism.
#include "amm/filter/ParticleFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include "TestWorld.h"
#include "amm/core/Log.h"
#include "amm/motion/OdometryModel.h"

using namespace amm;
using test::thesisWorld;
using test::World;
using VelocityFilter = filter::ParticleFilter<motion::VelocityModel>;

namespace
{
/// A sensor model whose per-particle log-likelihood is a given function of
/// the pose; records what it was shown.
class FunctionSensor : public filter::SensorModel
{
   public:
    using Fn = std::function<double(const motion::Pose2&, size_t step)>;
    explicit FunctionSensor(Fn f, bool applies = true) : f_(std::move(f)), applies_(applies) {}
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override
    {
        ++calls;
        steps.push_back(view.step);
        view_logw = view.logw;
        view_ancestors = view.ancestors;
        view_x = view.particles.x;
        if (!applies_) return false;
        for (size_t i = 0; i < view.particles.size(); ++i) loglik[i] += f_(view.particles.pose(i), view.step);
        return true;
    }
    size_t calls = 0;
    std::vector<size_t> steps;
    std::vector<double> view_logw, view_x;
    std::vector<uint32_t> view_ancestors;

   private:
    Fn f_;
    bool applies_;
};

filter::FilterConfig smallConfig()
{
    filter::FilterConfig cfg;
    cfg.particles = 300;
    cfg.init = filter::FilterConfig::Init::Gaussian;
    cfg.init_std_xy_m = 1.0;
    cfg.resample_beta = 1e-9;  // never resample: compare the weights of a step
    return cfg;
}

double logSumExp(const std::vector<double>& l)
{
    std::vector<double> w;
    return filter::normaliseLogWeights(l, w);
}
}  // namespace

TEST(ParticleFilter, ConvergesFromUniformStartOnThesisWorld)
{
    std::vector<double> late_err;
    for (uint32_t seed = 1; seed <= 5; ++seed)
    {
        const World w = thesisWorld(200, 2.0, seed);
        filter::FilterConfig cfg;  // 500 particles, uniform over 400 × 400
        VelocityFilter pf(cfg, motion::VelocityNoise{}, 100 + seed);
        pf.initialize();
        test::RangeSensor sensor(w.beacons, 2.0);
        double sum = 0;
        int n = 0;
        test::runOnWorld(pf, w, sensor, [&](size_t k, const filter::StepStats& st) {  // estimate of x_{k+1}
            if (k >= 100)
            {
                sum += std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y);
                ++n;
            }
        });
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
        motion::VelocityNoise p;
        p.a = {{{0, 0, 0.3}, {0, 0, 0.05}, {0, 0, 0.01}}};
        VelocityFilter pf(cfg, p, 3);
        pf.initialize();
        pf.step({2.0, 0.3, 1.0});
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
    // Same world observed as range and bearing (range σ 2 m, bearing σ 2°):
    // the bearing makes the heading observable, so the yaw error must be small too.
    const World w = thesisWorld(150, 2.0, 4);
    Rng rng = Rng::stream(8, Stream::Test);
    const double bearing_std = 2.0 * kDegToRad;
    test::RangeBearingSensor sensor(w.beacons, 2.0, bearing_std);
    filter::FilterConfig cfg;
    cfg.particles = 2000;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 9);
    pf.initialize();
    double exy = 0, eyaw = 0;
    int n = 0;
    for (size_t k = 0; k < w.steps(); ++k)
    {
        const auto& x = w.truth[k + 1];
        std::vector<test::BearingRangeMeasurement> m;
        for (const auto& b : w.beacons)
        {
            const double r = std::hypot(b.x - x.x, b.y - x.y) + 2.0 * rng.gaussian();
            const double br = motion::wrapToPi(std::atan2(b.y - x.y, b.x - x.x) - x.yaw + bearing_std * rng.gaussian());
            m.push_back({b.id, r, br});
        }
        sensor.setObservation(m);
        const auto& st = pf.step(w.controls[k], {&sensor});
        if (k >= 50)
        {
            exy += std::hypot(st.estimate.x - x.x, st.estimate.y - x.y);
            eyaw += std::abs(motion::wrapToPi(st.estimate.yaw - x.yaw));
            ++n;
        }
    }
    std::printf("mean error %.2f m, %.2f deg\n", exy / n, eyaw / n / kDegToRad);
    EXPECT_LT(exy / n, 2.0);
    EXPECT_LT(eyaw / n, 3.0 * kDegToRad);
}

TEST(ParticleFilter, OdometryModelMovesParticlesInTheirOwnFrame)
{
    // (Was OdometryFilter.ParticlesFollowTheOdometryInTheirOwnFrame.)
    filter::FilterConfig fc = smallConfig();
    fc.particles = 2000;
    fc.init_x_m = 5;
    fc.init_y_m = 4;
    fc.init_std_xy_m = 1e-6;
    fc.init_yaw_deg = 90;
    fc.init_std_yaw_deg = 1e-6;
    filter::ParticleFilter<motion::OdometryModel> pf(fc, motion::OdometryNoise{}, 3);
    const auto& st = pf.step({1.0, 0.0, 0.5});  // 1 m forward, heading 90°: +y
    EXPECT_NEAR(st.estimate.x, 5.0, 0.02);
    EXPECT_NEAR(st.estimate.y, 5.0, 0.02);
    EXPECT_NEAR(st.estimate.yaw, kPi / 2 + 0.5, 0.01);
    // (A velocity control into an odometry-model filter no longer compiles:
    // the control type is the model's.)
}

TEST(ParticleFilter, TwoSensorModelsAddTheirLogLikelihoods)
{
    // Weights after one step with sensors f and g = the prediction's weights
    // plus f + g, normalised; and the same as one sensor adding f + g.
    auto f = [](const motion::Pose2& x, size_t) { return -0.5 * std::pow(x.x - 201.0, 2); };
    auto g = [](const motion::Pose2& x, size_t) { return -0.1 * std::pow(x.y - 171.0, 2) + 3.0; };
    const motion::VelocityControl u{3.0, 0.1, 1.0};
    VelocityFilter none(smallConfig(), motion::VelocityNoise{}, 11), two(smallConfig(), motion::VelocityNoise{}, 11),
        one(smallConfig(), motion::VelocityNoise{}, 11);
    FunctionSensor sf(f), sg(g), sfg([&](const motion::Pose2& x, size_t t) { return f(x, t) + g(x, t); });
    none.step(u);
    two.step(u, {&sf, &sg});
    one.step(u, {&sfg});
    const auto& ps = two.particles();
    ASSERT_EQ(ps.x, none.particles().x);  // the same motion draws
    std::vector<double> expect(ps.size());
    for (size_t i = 0; i < ps.size(); ++i) expect[i] = none.logWeights()[i] + f(ps.pose(i), 1) + g(ps.pose(i), 1);
    const double lse = logSumExp(expect);
    for (size_t i = 0; i < ps.size(); ++i)
    {
        ASSERT_NEAR(two.logWeights()[i], expect[i] - lse, 1e-9) << i;
        ASSERT_NEAR(one.logWeights()[i], two.logWeights()[i], 1e-9) << i;
    }
    // Both sensors were asked once, at step 1, about the predicted particles.
    EXPECT_EQ(sf.calls, 1u);
    EXPECT_EQ(sg.steps, std::vector<size_t>{1});
    EXPECT_EQ(sf.view_x, ps.x);
    // The evidence of the step is log Σ w_prediction · e^{f+g}.
    EXPECT_NEAR(two.logEvidence(), lse - logSumExp(none.logWeights()) + none.logEvidence(), 1e-9);
}

TEST(ParticleFilter, ASensorWithNothingToWeighLeavesTheWeights)
{
    const motion::VelocityControl u{3.0, 0.1, 1.0};
    VelocityFilter none(smallConfig(), motion::VelocityNoise{}, 12), idle(smallConfig(), motion::VelocityNoise{}, 12);
    FunctionSensor nothing([](const motion::Pose2&, size_t) { return 1e9; }, /*applies=*/false);
    for (int k = 0; k < 5; ++k)
    {
        none.step(u);
        idle.step(u, {&nothing, nullptr});  // a null entry is skipped
        ASSERT_EQ(idle.logWeights(), none.logWeights()) << k;
        ASSERT_EQ(idle.particles().x, none.particles().x) << k;
        EXPECT_FALSE(idle.lastStats().observation_rejected);
    }
    EXPECT_EQ(nothing.calls, 5u);
    EXPECT_EQ(nothing.steps, (std::vector<size_t>{1, 2, 3, 4, 5}));
    EXPECT_EQ(idle.logEvidence(), none.logEvidence());
    EXPECT_EQ(idle.rejectedObservations(), 0u);
}

TEST(ParticleFilter, NanLikelihoodIsMinusInfinityAndAnAllZeroStepIsRejectedWithAWarning)
{
    std::vector<std::string> warnings;
    log::ScopedSink capture([&](log::Level level, const std::string& m) {
        if (level == log::Level::Warning) warnings.push_back(m);
    });
    const motion::VelocityControl u{3.0, 0.1, 1.0};
    VelocityFilter ref(smallConfig(), motion::VelocityNoise{}, 13), pf(smallConfig(), motion::VelocityNoise{}, 13);
    // Step 1: NaN at every other particle: those get weight 0, the others
    // keep their relative weights.
    FunctionSensor half([](const motion::Pose2& x, size_t) { return x.x > 203.0 ? std::nan("") : 0.0; });
    ref.step(u);
    pf.step(u, {&half});
    size_t zero = 0;
    std::vector<double> expect = ref.logWeights();
    for (size_t i = 0; i < expect.size(); ++i)
        if (ref.particles().x[i] > 203.0) expect[i] = kNegInf, ++zero;
    ASSERT_GT(zero, 10u);
    ASSERT_LT(zero, expect.size() - 10);
    const double lse = logSumExp(expect);
    for (size_t i = 0; i < expect.size(); ++i)
    {
        if (expect[i] == kNegInf)
            ASSERT_EQ(pf.logWeights()[i], kNegInf) << i;
        else
            ASSERT_NEAR(pf.logWeights()[i], expect[i] - lse, 1e-9) << i;
    }
    EXPECT_FALSE(pf.lastStats().observation_rejected);
    EXPECT_TRUE(warnings.empty());

    // Step 2: NaN everywhere and another sensor's −∞: no particle explains the
    // step; the prediction is kept, the step counted and a warning names it.
    VelocityFilter pred(smallConfig(), motion::VelocityNoise{}, 13);
    pred.step(u, {&half});
    pred.step(u);
    FunctionSensor nan([](const motion::Pose2&, size_t) { return std::nan(""); });
    FunctionSensor minf([](const motion::Pose2&, size_t) { return kNegInf; });
    const double evidence = pf.logEvidence();
    const auto& st = pf.step(u, {&nan, &minf});
    EXPECT_TRUE(st.observation_rejected);
    EXPECT_EQ(pf.rejectedObservations(), 1u);
    EXPECT_EQ(pf.logWeights(), pred.logWeights());
    EXPECT_EQ(pf.logEvidence(), evidence);  // a skipped observation adds no evidence
    for (double l : pf.logWeights()) ASSERT_FALSE(std::isnan(l));
    EXPECT_FALSE(std::isnan(st.estimate.x) || std::isnan(st.estimate.y) || std::isnan(st.ess));
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("step 2"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("zero likelihood"), std::string::npos) << warnings[0];
}

TEST(ParticleFilter, SameSeedSameRunDifferentSeedsDiffer)
{
    const World w = thesisWorld(40, 2.0, 21);
    auto run = [&](uint64_t seed) {
        VelocityFilter pf(filter::FilterConfig{}, motion::VelocityNoise{}, seed);
        test::RangeSensor sensor(w.beacons, 2.0);
        std::vector<double> out;
        test::runOnWorld(pf, w, sensor, [&](size_t, const filter::StepStats& st) {
            out.insert(out.end(), {st.estimate.x, st.estimate.y, st.estimate.yaw, st.ess});
        });
        out.push_back(pf.logEvidence());
        out.insert(out.end(), pf.particles().x.begin(), pf.particles().x.end());
        return out;
    };
    const auto a = run(5), b = run(5), c = run(6);
    EXPECT_EQ(a, b);  // bitwise
    ASSERT_EQ(a.size(), c.size());
    size_t differ = 0;
    for (size_t i = 0; i < a.size(); ++i) differ += a[i] != c[i];
    EXPECT_GT(differ, a.size() / 2);
    // The initial draw depends on the seed only.
    VelocityFilter pf(filter::FilterConfig{}, motion::VelocityNoise{}, 5);
    pf.initialize();
    const auto x0 = pf.particles().x;
    VelocityFilter pf2(filter::FilterConfig{}, motion::VelocityNoise{}, 5);
    pf2.initialize();
    EXPECT_EQ(pf2.particles().x, x0);
}

TEST(ParticleFilter, ResamplingResetsTheWeightsAndRecordsTheAncestors)
{
    const World w = thesisWorld(10, 2.0, 22);
    filter::FilterConfig cfg = smallConfig();
    cfg.init_x_m = 200;
    cfg.init_y_m = 170;
    cfg.resample_beta = 1.0;  // resample at every step
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 23);
    pf.initialize();
    test::RangeSensor sensor(w.beacons, 2.0);
    const double uniform = -std::log(double(cfg.particles));
    for (size_t k = 0; k < w.steps(); ++k)
    {
        sensor.setObservation(w.ranges[k]);
        const auto& st = pf.step(w.controls[k], {&sensor});
        ASSERT_TRUE(st.resampled) << k;
        EXPECT_LT(st.ess, double(cfg.particles));
        for (double l : pf.logWeights()) ASSERT_EQ(l, uniform) << k;
        const auto& rec = pf.history().back();  // step k + 1, before resampling
        ASSERT_EQ(pf.history().size(), k + 2);
        ASSERT_TRUE(std::is_sorted(pf.ancestors().begin(), pf.ancestors().end()));
        for (size_t i = 0; i < cfg.particles; ++i)
        {
            ASSERT_EQ(pf.particles().x[i], rec.particles.x[pf.ancestors()[i]]) << i;
            ASSERT_EQ(pf.particles().cos_yaw[i], rec.particles.cos_yaw[pf.ancestors()[i]]) << i;
        }
        // The record's weights are the filtering weights (normalised, unequal).
        EXPECT_NEAR(logSumExp(rec.logw), 0.0, 1e-9);
        EXPECT_NE(rec.logw[0], uniform);
    }
    // Ancestors of record t + 1 are the resampling of step t.
    VelocityFilter again(cfg, motion::VelocityNoise{}, 23);
    again.initialize();
    test::RangeSensor s2(w.beacons, 2.0);
    std::vector<std::vector<uint32_t>> chosen;
    for (size_t k = 0; k < w.steps(); ++k)
    {
        s2.setObservation(w.ranges[k]);
        again.step(w.controls[k], {&s2});
        chosen.push_back(again.ancestors());
    }
    for (size_t t = 1; t < w.steps(); ++t) EXPECT_EQ(again.history()[t + 1].ancestors, chosen[t - 1]) << t;

    // Without resampling the ancestors are the identity and the weights carry over.
    VelocityFilter keep(smallConfig(), motion::VelocityNoise{}, 24);
    test::RangeSensor s3(w.beacons, 2.0);
    s3.setObservation(w.ranges[0]);
    const auto& st = keep.step(w.controls[0], {&s3});
    EXPECT_FALSE(st.resampled);
    for (size_t i = 0; i < keep.ancestors().size(); ++i) ASSERT_EQ(keep.ancestors()[i], i);
    EXPECT_EQ(keep.logWeights(), keep.history().back().logw);
}

TEST(ParticleFilter, SensorsSeeTheStepAncestorsAndNormalisedPredictionWeights)
{
    // The ParticleView of step t: the predicted particles, the ancestors of
    // the resampling at t − 1, and "their normalised log-weights before this
    // observation" (SensorModel.h).
    for (const double mixture : {0.0, 0.5})
    {
        SCOPED_TRACE("proposal_mixture " + std::to_string(mixture));
        filter::FilterConfig cfg = smallConfig();
        cfg.resample_beta = 1.0;
        cfg.proposal_mixture = mixture;  // 0: bootstrap; 0.5 with κ = 9: the default proposal
        VelocityFilter pf(cfg, motion::VelocityNoise{}, 25);
        FunctionSensor s([](const motion::Pose2& x, size_t) { return -0.5 * std::pow(x.x - 203.0, 2); });
        pf.step({3.0, 0.1, 1.0}, {&s});
        const auto a1 = pf.ancestors();
        pf.step({3.0, 0.1, 1.0}, {&s});
        EXPECT_EQ(s.steps, (std::vector<size_t>{1, 2}));
        EXPECT_EQ(s.view_ancestors, a1);
        EXPECT_EQ(s.view_x, pf.history()[2].particles.x);
        // With any proposal the view's logw are the normalised predictive
        // weights (w_{t−1}·p/q normalised; under the mixture they used to sum
        // to ≈ 1.07, found while porting the tests).
        EXPECT_NEAR(logSumExp(s.view_logw), 0.0, 1e-9);
    }
}

TEST(ParticleFilter, EvidenceOfAConstantLikelihoodUnderTheBootstrap)
{
    // With q = p and log p(y_t | x) = c at every particle, log p(y_1:t) = t·c exactly.
    filter::FilterConfig cfg = smallConfig();
    cfg.proposal_inflation_vw = 1;
    cfg.proposal_inflation_g = 1;
    cfg.resample_beta = 0.5;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 26);
    FunctionSensor c([](const motion::Pose2&, size_t) { return -1.75; });
    for (int t = 1; t <= 8; ++t) pf.step({3.0, 0.1, 1.0}, {&c});
    EXPECT_NEAR(pf.logEvidence(), 8 * -1.75, 1e-9);
    EXPECT_EQ(pf.stepCount(), 8u);
}

TEST(ParticleFilter, HistoryIsTrimmedAndRestartedByInitialize)
{
    filter::FilterConfig cfg = smallConfig();
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 27);
    pf.initialize();
    ASSERT_EQ(pf.history().size(), 1u);
    EXPECT_TRUE(pf.history()[0].ancestors.empty());
    for (int t = 1; t <= 6; ++t) pf.step({3.0, 0.1, 1.0});
    ASSERT_EQ(pf.history().size(), 7u);
    EXPECT_EQ(pf.history()[3].u.v, 3.0);
    pf.trimHistory(4);
    EXPECT_EQ(pf.firstHistoryStep(), 3u);
    ASSERT_EQ(pf.history().size(), 4u);
    EXPECT_EQ(pf.history().back().particles.x, pf.particles().x);
    pf.trimHistory(10);  // nothing to drop
    EXPECT_EQ(pf.firstHistoryStep(), 3u);
    pf.initialize();
    EXPECT_EQ(pf.firstHistoryStep(), 0u);
    EXPECT_EQ(pf.history().size(), 1u);
    EXPECT_EQ(pf.stepCount(), 0u);
    cfg.keep_history = false;
    VelocityFilter off(cfg, motion::VelocityNoise{}, 27);
    off.step({3.0, 0.1, 1.0});
    EXPECT_TRUE(off.history().empty());
    // Noise can be changed between steps (EM's M-step).
    motion::VelocityNoise n;
    n.a[0][2] = 0.5;
    pf.setNoise(n);
    EXPECT_EQ(pf.noise().a[0][2], 0.5);
}

TEST(ParticleFilter, EvidenceIsTheSumOfTheStepsPredictiveLikelihoods)
{
    // log p̂(y_1:t) = Σ_t log Σ_i w_{t−1}^i (p/q)_i g_t(x_t^i), the sum of the
    // steps' log_predictive. The sensor sees the predictive weights w·p/q
    // normalised: with the bootstrap proposal (p/q = 1) the term is exactly
    // log Σ w̃ g over what the sensor saw; with the defensive mixture it adds
    // the normaliser log Σ w·p/q, which the mixture bounds by log 1/(1 − α).
    for (const double mixture : {0.0, 0.5})
    {
        SCOPED_TRACE("proposal_mixture " + std::to_string(mixture));
        filter::FilterConfig cfg = smallConfig();
        cfg.resample_beta = 0.5;
        cfg.proposal_mixture = mixture;
        VelocityFilter pf(cfg, motion::VelocityNoise{}, 28);
        auto g = [](const motion::Pose2& x, size_t t) { return -0.5 * std::pow(x.x - 200.0 - 3.0 * t, 2) / 0.5; };
        FunctionSensor s(g);
        double expect = 0;
        size_t resampled = 0;
        for (size_t t = 1; t <= 12; ++t)
        {
            const auto& st = pf.step({3.0, 0.0, 1.0}, {&s});
            resampled += st.resampled;
            std::vector<double> l = s.view_logw;
            const auto& rec = pf.history().back();
            for (size_t i = 0; i < l.size(); ++i) l[i] += g(rec.particles.pose(i), t);
            const double normaliser = st.log_predictive - logSumExp(l);
            if (mixture == 0.0)
                EXPECT_NEAR(normaliser, 0.0, 1e-12);
            else
                EXPECT_LE(normaliser, std::log(1.0 / (1.0 - mixture)) + 1e-12);
            expect += st.log_predictive;
            // and the step's ESS and max weight from the recorded weights
            std::vector<double> w;
            filter::normaliseLogWeights(rec.logw, w);
            EXPECT_NEAR(st.ess, filter::effectiveSampleSize(w), 1e-9 * st.ess);
            EXPECT_NEAR(st.max_minus_mean_w, *std::max_element(w.begin(), w.end()) - 1.0 / double(w.size()), 1e-12);
        }
        EXPECT_GT(resampled, 2u);
        EXPECT_NEAR(pf.logEvidence(), expect, 1e-9 * std::abs(expect));
    }
}

TEST(ParticleFilter, EstimateUsesTheCircularMeanOfTheHeading)
{
    // Headings spread across the ±π seam: the estimate is near π, not near 0.
    filter::FilterConfig cfg = smallConfig();
    cfg.particles = 5000;
    cfg.init_yaw_deg = 180;
    cfg.init_std_yaw_deg = 5;
    filter::ParticleFilter<motion::OdometryModel> pf(cfg, motion::OdometryNoise{}, 29);
    pf.initialize();
    size_t negative = 0;
    for (double yaw : pf.particles().yaw) negative += yaw < 0;
    ASSERT_GT(negative, 1000u);
    ASSERT_LT(negative, 4000u);
    const auto& st = pf.step({0.0, 0.0, 0.0});
    EXPECT_NEAR(motion::wrapToPi(st.estimate.yaw - kPi), 0.0, 0.01);
    EXPECT_NEAR(st.estimate.x, cfg.init_x_m, 0.1);
}

TEST(ParticleFilter, InitialDrawFollowsTheConfiguration)
{
    filter::FilterConfig cfg;
    cfg.particles = 20000;
    cfg.init_x_min_m = -10;
    cfg.init_x_max_m = 30;
    cfg.init_y_min_m = 5;
    cfg.init_y_max_m = 6;
    VelocityFilter u(cfg, motion::VelocityNoise{}, 30);
    u.initialize();
    const auto& p = u.particles();
    double mx = 0, myaw = 0;
    for (size_t i = 0; i < p.size(); ++i)
    {
        ASSERT_TRUE(p.x[i] >= -10 && p.x[i] < 30) << p.x[i];
        ASSERT_TRUE(p.y[i] >= 5 && p.y[i] < 6) << p.y[i];
        ASSERT_TRUE(p.yaw[i] > -kPi && p.yaw[i] <= kPi) << p.yaw[i];
        ASSERT_NEAR(p.cos_yaw[i], std::cos(p.yaw[i]), 1e-15);
        mx += p.x[i] / double(p.size());
        myaw += std::abs(p.yaw[i]) / double(p.size());
    }
    EXPECT_NEAR(mx, 10.0, 5 * 40 / std::sqrt(12.0 * p.size()));
    EXPECT_NEAR(myaw, kPi / 2, 5 * kPi / std::sqrt(12.0 * p.size()));
    for (double l : u.logWeights()) ASSERT_EQ(l, -std::log(double(cfg.particles)));
    EXPECT_EQ(u.stepCount(), 0u);
    EXPECT_FALSE(u.lastStats().resampled);

    cfg.init = filter::FilterConfig::Init::Gaussian;
    cfg.init_x_m = 7;
    cfg.init_y_m = -2;
    cfg.init_yaw_deg = 30;
    cfg.init_std_xy_m = 0.5;
    cfg.init_std_yaw_deg = 2;
    VelocityFilter g(cfg, motion::VelocityNoise{}, 31);
    g.initialize();
    double sx = 0, sx2 = 0, syaw = 0;
    for (size_t i = 0; i < g.particles().size(); ++i)
    {
        sx += g.particles().x[i];
        sx2 += g.particles().x[i] * g.particles().x[i];
        syaw += g.particles().yaw[i];
    }
    const double n = double(cfg.particles), m = sx / n;
    EXPECT_NEAR(m, 7.0, 5 * 0.5 / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sx2 / n - m * m), 0.5, 5 * 0.5 / std::sqrt(2 * n));
    EXPECT_NEAR(syaw / n, 30 * kDegToRad, 5 * 2 * kDegToRad / std::sqrt(n));
}

TEST(ParticleFilter, TheMotionModelChoosesWhichChannelsTheProposalInflates)
{
    // Velocity: proposal_inflation_g inflates Γ, so it changes the run.
    // Odometry: every channel uses proposal_inflation_vw; _g has no effect.
    auto velocity = [](double kg) {
        filter::FilterConfig cfg = smallConfig();
        cfg.proposal_inflation_g = kg;
        VelocityFilter pf(cfg, motion::VelocityNoise{}, 32);
        pf.step({3.0, 0.1, 1.0});
        return pf.particles().yaw;
    };
    auto odometry = [](double kg, double kvw) {
        filter::FilterConfig cfg = smallConfig();
        cfg.proposal_inflation_g = kg;
        cfg.proposal_inflation_vw = kvw;
        filter::ParticleFilter<motion::OdometryModel> pf(cfg, motion::OdometryNoise{}, 32);
        pf.step({0.3, 0.0, 0.1});
        return pf.particles().yaw;
    };
    EXPECT_NE(velocity(1.0), velocity(25.0));
    EXPECT_EQ(odometry(1.0, 9.0), odometry(25.0, 9.0));
    EXPECT_NE(odometry(1.0, 9.0), odometry(1.0, 4.0));
}
