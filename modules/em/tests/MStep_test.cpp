// M-step: parameter recovery, constant controls, biases, the floor, options.
// Tolerances come from the estimator's spread: the standard errors of the report
// (inverse Fisher information), checked at 4 s.e.; seeds are fixed.
#include "amm/em/MStep.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <chrono>
#include <cstdio>

#include "Synthetic.h"
#include "amm/em/ChannelLikelihood.h"
#include "amm/config/IniReader.h"

using namespace amm;
using amm::motion::Regressor;
using amm::motion::VelocityControl;
using MotionParams = amm::motion::VelocityNoise;

namespace
{
constexpr int V = motion::VelocityModel::V, W = motion::VelocityModel::W;
const motion::NoiseNames& kNames = MotionParams::names();

MotionParams varyingTruth()
{
    MotionParams p;
    p.a[0] = {0.05, 0.2, 0.02};
    p.a[1] = {0.01, 0.1, 0.005};
    p.a[2] = {0.0, 0.0, 1e-4};
    return p;
}

void expectFinitePositive(const motion::NoiseTable& p, double a_min)
{
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k)
        {
            EXPECT_TRUE(std::isfinite(p.a[c][k]));
            if (c < 2) { EXPECT_GE(p.a[c][k], a_min); }
        }
}

/// |â − a| within `k` standard errors of the report, for V and W.
void expectWithinSe(const em::MStepResult& r, const MotionParams& truth, double k,
                    double rel_cap = 1.0)
{
    for (int c = 0; c < 2; ++c)
        for (int j = 0; j < 3; ++j)
        {
            const double se = r.channels[c].identifiability.a_std_error[j];
            ASSERT_TRUE(std::isfinite(se)) << "channel " << c << " coefficient " << j;
            EXPECT_LT(se, rel_cap * truth.a[c][j]);
            EXPECT_NEAR(r.params.a[c][j], truth.a[c][j], k * se) << "channel " << c << " coefficient " << j;
        }
}

double maxRelError(const motion::NoiseTable& est, const motion::NoiseTable& truth)
{
    double m = 0;
    for (int c = 0; c < 2; ++c)
        for (int j = 0; j < 3; ++j) m = std::max(m, std::abs(est.a[c][j] / truth.a[c][j] - 1));
    return m;
}
}  // namespace

TEST(MStep, RecoversCoefficientsWithVaryingControlsDirect)
{
    const MotionParams truth = varyingTruth();
    // 1e5 samples: each coefficient's relative s.e. is ≈ 0.8 % (three regions): check 4 s.e.
    {
        const auto d = em::test::directData(100000, truth, em::test::regionsDesign, 1);
        const auto r = em::MStep().run(d, MotionParams{});
        ASSERT_TRUE(r.converged());
        expectWithinSe(r, truth, 4.0, 0.01);
        for (int c = 0; c < 2; ++c) EXPECT_TRUE(r.channels[c].identifiability.allCoefficientsDetermined());
        std::printf("direct 1e5: max rel error %.4f, iterations V %d W %d\n", maxRelError(r.params, truth),
                    r.channels[0].iterations, r.channels[1].iterations);
    }
    // 3e5 samples (1e5 per region): s.e. ≈ 0.47 %, so 2 % is > 4 s.e.
    {
        const auto d = em::test::directData(300000, truth, em::test::regionsDesign, 2);
        const auto r = em::MStep().run(d, MotionParams{});
        ASSERT_TRUE(r.converged());
        EXPECT_LT(maxRelError(r.params, truth), 0.02);
        std::printf("direct 3e5: max rel error %.4f\n", maxRelError(r.params, truth));
    }
}

TEST(MStep, RecoversCoefficientsThroughTheFullChain)
{
    const MotionParams truth = varyingTruth();
    // Poses sampled by VelocityModel, inverse + branch posteriors under the truth.
    const auto d = em::test::chainData(100000, truth, em::test::regionsDesign, 3);
    const auto r = em::MStep().run(d.input(truth), MotionParams{}, kNames);
    ASSERT_TRUE(r.converged());
    expectWithinSe(r, truth, 4.0, 0.01);
    std::printf("chain 1e5: max rel error %.4f, backward mass %.4f\n", maxRelError(r.params, truth),
                1 - em::test::meanForwardProbability(d, truth));
}

TEST(MStep, SlowSpeedRegimeNeedsTheBackwardBranch)
{
    // Hovering vehicle: v ∈ [0.05, 0.6] m/s, s_V(0.2, 0) ≈ 0.045 → many backward steps.
    MotionParams truth;
    truth.a[0] = {0.3, 0.1, 0.03};
    truth.a[1] = {0.01, 0.05, 0.005};
    truth.a[2] = {0.0, 0.0, 1e-4};
    auto slow = [](Rng& rng) { return VelocityControl{rng.uniform(0.05, 0.6), rng.uniform(-1.0, 1.0), 1.0}; };
    // EM on fixed trajectories: branch weights from the current estimate, M-step, repeat.
    const auto d = em::test::chainData(100000, truth, slow, 4);
    const double backward = 1 - em::test::meanForwardProbability(d, truth);
    EXPECT_GT(backward, 0.05);
    MotionParams cur;  // thesis start: all 0.05
    em::MStepResult r;
    int it = 0;
    double change = 1;
    for (; it < 30 && change > 1e-6; ++it)
    {
        r = em::MStep().run(d, cur);  // branch posteriors under cur
        change = maxRelError(r.params, cur);
        cur = r.as(cur);
    }
    EXPECT_LT(change, 1e-6) << "EM on fixed trajectories did not converge";
    expectWithinSe(r, truth, 4.0, 0.15);
    std::printf("slow regime: backward mass %.4f, %d EM iterations, max rel error %.4f\n", backward, it,
                maxRelError(r.params, truth));

    // Forward branch alone (p_forward = 1): s_V is badly wrong.
    const auto fwd = em::test::forwardOnly(d);
    const auto rf = em::MStep().run(fwd, truth);
    const Regressor op{0.2, 0.0};
    const double s_true = truth.variance(V, op);
    const double s_fwd = rf.params.variance(V, op);
    const double s_two = r.params.variance(V, op);
    EXPECT_NEAR(s_two, s_true, 4 * r.channels[0].identifiability.varianceStdError(op));
    EXPECT_GT(std::abs(s_fwd / s_true - 1), 0.5);
    std::printf("slow regime s_V(0.2, 0): true %.4f, two branches %.4f, forward only %.4f\n", s_true,
                s_two, s_fwd);
}

TEST(MStep, ConstantControlsLearnOnlyTheTotalVariance)
{
    // Thesis: v = 3, w = 0.1 throughout; case 1 after the change, a_Vv = 0.5.
    MotionParams truth;
    truth.a[0] = {0.5, 0.05, 0.05};
    const MotionParams start;  // all 0.05
    auto constant = [](Rng&) { return VelocityControl{3.0, 0.1, 1.0}; };
    const auto d = em::test::chainData(1200, truth, constant, 5);  // branch posteriors under start
    const em::MStepOptions opt;
    const auto r = em::MStep(opt).run(d, start);
    ASSERT_TRUE(r.converged());
    expectFinitePositive(r.params, opt.a_min);

    const double s_true = truth.variance(V, {3.0, 0.1});
    const double s_hat = r.params.variance(V, {3.0, 0.1});
    EXPECT_NEAR(s_hat, s_true, 4 * s_true * std::sqrt(2.0 / d.size()));

    for (int c = 0; c < 2; ++c)
    {
        const auto& id = r.channels[c].identifiability;
        SCOPED_TRACE(id.summary());
        EXPECT_EQ(id.rank, 1);
        EXPECT_LT(id.smallest_eigenvalue, 1e-9 * id.eigenvalues(2));
        for (int k = 0; k < 3; ++k)
        {
            EXPECT_FALSE(id.a_determined[k]);
            EXPECT_TRUE(std::isinf(id.a_std_error[k]));
        }
        EXPECT_TRUE(id.op_variance_determined);
        EXPECT_NEAR(id.op.r1, 3.0, 1e-12);
        EXPECT_NEAR(id.op.r2, 0.1, 1e-12);
        EXPECT_NEAR(id.op_variance_std_error / id.op_variance, std::sqrt(2.0 / d.size()), 0.01);
        EXPECT_NE(id.summary().find("only the total variance"), std::string::npos);
        // Stays in the prior's direction: the optimum of data + prior on the ridge
        // r·a = ŝ satisfies (log a_k − log a_prev,k) ∝ a_k r_k.
        const double rk[3] = {9.0, 0.01, 1.0};
        const double ratio0 = std::log(r.params.a[c][0] / start.a[c][0]) / (r.params.a[c][0] * rk[0]);
        for (int k = 1; k < 3; ++k)
            EXPECT_NEAR(std::log(r.params.a[c][k] / start.a[c][k]) / (r.params.a[c][k] * rk[k]), ratio0,
                        1e-6 * std::abs(ratio0));
    }
    // V's variance went up tenfold: every coefficient moved up, none diverged.
    for (int k = 0; k < 3; ++k) EXPECT_GT(r.params.a[0][k], start.a[0][k]);
    EXPECT_LT(r.params.a[0][1], 1.0);
    std::printf("%s\n", r.summary().c_str());
}

TEST(MStep, ConstantControlsWithoutPriorStayFinite)
{
    MotionParams truth;
    truth.a[0] = {0.5, 0.05, 0.05};
    auto constant = [](Rng&) { return VelocityControl{3.0, 0.1, 1.0}; };
    const auto d = em::test::directData(1200, truth, constant, 6);
    em::MStepOptions opt;
    opt.prior_weight = 0.0;
    const auto r = em::MStep(opt).run(d, MotionParams{});
    expectFinitePositive(r.params, opt.a_min);
    EXPECT_NEAR(r.params.variance(V, {3, 0.1}),
                em::ChannelLikelihood(d.input(MotionParams{}).rows[V]).meanSquaredError(0), 1e-8);
}

TEST(MStep, RecoversBiasesAtTheJointOptimum)
{
    MotionParams truth = varyingTruth();
    truth.b = {0.3, -0.05, 0.0};
    const auto d = em::test::directData(100000, truth, em::test::regionsDesign, 8);
    MotionParams start;
    start.learn_bias = true;
    const em::MStep mstep;
    const auto r = mstep.run(d, start);
    ASSERT_TRUE(r.converged());
    expectWithinSe(r, truth, 4.0, 0.01);
    for (int c = 0; c < 2; ++c)
    {
        const auto& id = r.channels[c].identifiability;
        ASSERT_TRUE(id.has_bias);
        EXPECT_NEAR(r.params.b[c], truth.b[c], 4 * id.b_std_error);
        EXPECT_TRUE(id.b_determined);
        EXPECT_EQ(id.rank, 4);
    }
    EXPECT_EQ(r.params.b[2], 0.0);  // Γ not learned
    std::printf("bias 1e5: b_V %.5f +- %.5f (true 0.3), b_W %.5f +- %.5f (true -0.05), iterations V %d W %d\n",
                r.params.b[0], r.channels[0].identifiability.b_std_error, r.params.b[1],
                r.channels[1].identifiability.b_std_error, r.channels[0].iterations, r.channels[1].iterations);

    // Joint optimum: b is the closed-form WLS optimum given â, and the exact
    // coordinate-ascent alternation (a | b, then b | a) converges to the same point.
    const em::MStepInput in = d.input(start);
    for (int c : {V, W})
    {
        const int ci = c;
        const em::ChannelLikelihood L(in.rows[c]);
        const Eigen::Vector3d a(r.params.a[ci][0], r.params.a[ci][1], r.params.a[ci][2]);
        EXPECT_NEAR(r.params.b[ci], L.optimalBias(a), 1e-10);

        MotionParams alt = start;
        alt.learn_bias = false;
        double b = start.b[ci];
        em::ChannelReport rep;
        for (int k = 0; k < 25; ++k)
        {
            alt.b[ci] = b;
            rep = mstep.runChannel(in.rows[c], c, alt, false, {1, 0}, kNames);  // prior centre stays `start`
            b = L.optimalBias(Eigen::Vector3d(rep.a[0], rep.a[1], rep.a[2]));
        }
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(rep.a[k], r.params.a[ci][k], 1e-6 * r.params.a[ci][k]);
        EXPECT_NEAR(b, r.params.b[ci], 1e-8);
        EXPECT_GE(r.channels[ci].objective, rep.objective - 1e-9 * std::abs(rep.objective));
    }
}

TEST(MStep, VarianceDrivenToTheFloorStaysThereFinite)
{
    // Perfect W channel (zero errors): all of W's coefficients go to a_min.
    const MotionParams truth = varyingTruth();
    const auto d0 = em::test::directData(5000, truth, em::test::regionsDesign, 9);
    em::test::VelocityData d;
    for (const auto& s : d0.samples())
    {
        motion::InverseResult inv = s.transition;
        inv.forward.vel.W = inv.backward.vel.W = s.u.w;
        d.add({s.u, inv});
    }
    em::MStepOptions opt;
    const auto r = em::MStep(opt).run(d, MotionParams{});
    ASSERT_TRUE(r.converged());
    for (int k = 0; k < 3; ++k)
    {
        EXPECT_EQ(r.params.a[1][k], opt.a_min);
        EXPECT_TRUE(r.channels[1].identifiability.a_at_floor[k]);
        EXPECT_FALSE(r.channels[1].identifiability.a_determined[k]);
    }
    EXPECT_TRUE(std::isfinite(r.channels[1].log_likelihood));
    EXPECT_LT(r.channels[1].iterations, 10);

    // A term with zero contribution (a_Vw = 0): â_Vw stays within a few s.e. of 0, at
    // or above the floor, the others are recovered; no NaN anywhere.
    MotionParams t2 = truth;
    t2.a[0][1] = 0.0;
    const auto d2 = em::test::directData(100000, t2, em::test::regionsDesign, 10);
    const auto r2 = em::MStep(opt).run(d2, MotionParams{});
    ASSERT_TRUE(r2.converged());
    expectFinitePositive(r2.params, opt.a_min);
    const em::ChannelLikelihood L(d2.input(MotionParams{}).rows[V]);
    const Eigen::Vector3d a_true(t2.a[0][0], opt.a_min, t2.a[0][2]);
    const Eigen::Matrix3d cov = L.expectedFisher(a_true).topLeftCorner<3, 3>().inverse();
    EXPECT_LT(r2.params.a[0][1], opt.a_min + 4 * std::sqrt(cov(1, 1)));
    EXPECT_NEAR(r2.params.a[0][0], t2.a[0][0], 4 * std::sqrt(cov(0, 0)));
    EXPECT_NEAR(r2.params.a[0][2], t2.a[0][2], 4 * std::sqrt(cov(2, 2)));
    std::printf("a_Vw = 0 truth: estimate %.3g (floor %g, s.e. %.3g)\n", r2.params.a[0][1], opt.a_min,
                std::sqrt(cov(1, 1)));

    // Γ learned from a previous estimate below the floor (a_Gv = a_Gw = 0).
    MotionParams g;
    g.setLearnGamma(true);
    const auto r3 = em::MStep(opt).run(d, g);
    expectFinitePositive(r3.params, opt.a_min);
    for (int k = 0; k < 3; ++k) EXPECT_GE(r3.params.a[2][k], opt.a_min);
    EXPECT_NEAR(r3.params.a[2][2], truth.a[2][2], 4 * r3.channels[2].identifiability.a_std_error[2]);
}

TEST(MStep, ThesisSizedStepIsFast)
{
    // 3 trajectories × 400 steps, constant controls, two channels.
    MotionParams truth;
    truth.a[0] = {0.5, 0.05, 0.05};
    auto constant = [](Rng&) { return VelocityControl{3.0, 0.1, 1.0}; };
    const auto d = em::test::chainData(1200, truth, constant, 12);
    const em::MStep mstep;
    const int reps = 50;
    em::MStepResult r;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) r = mstep.run(d, MotionParams{});
    const double ms =
        1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
    std::printf("M-step 3x400: %.3f ms, iterations V %d W %d\n", ms, r.channels[0].iterations,
                r.channels[1].iterations);
    EXPECT_LT(ms, 50.0);
    EXPECT_LT(r.channels[0].iterations, 20);
}

TEST(MStepOptions, IniRoundTripAndStrictErrors)
{
    em::MStepOptions o;
    o.a_min = 1e-5;
    o.prior_weight = 0.5;
    o.max_iterations = 17;
    config::IniWriter w;
    o.toIni(w);
    auto ini = config::IniReader::fromText(w.str(), "mem.ini");
    em::MStepOptions q;
    q.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(q.a_min, 1e-5);
    EXPECT_EQ(q.prior_weight, 0.5);
    EXPECT_EQ(q.max_iterations, 17);
    EXPECT_EQ(q.tolerance, o.tolerance);

    auto bad = config::IniReader::fromText("[em_mstep]\na_min = -1\n", "ini/em.ini");
    try
    {
        q.fromIni(bad);
        FAIL() << "no error";
    }
    catch (const InputError& e)
    {
        EXPECT_STREQ(e.what(), "ini/em.ini: [em_mstep] a_min = -1: must be > 0");
    }
    // (A fresh object: a failed fromIni leaves q holding a_min = -1, see
    // FailedFromIniLeavesTheOptionsAsTheyWere.)
    auto typo = config::IniReader::fromText("[em_mstep]\nprior_wieght = 1\n", "ini/em.ini");
    em::MStepOptions t;
    t.fromIni(typo);
    EXPECT_THROW(typo.checkUnknown(), InputError);

    em::MStepOptions v;
    v.tolerance = 0;
    EXPECT_THROW(v.validate("test"), InputError);
    EXPECT_THROW(em::MStep{v}, InputError);
}

// information_band_steps is "auto" or an integer; both survive the round trip,
// anything else names the key and what it may be.
TEST(MStepOptions, InformationBandIsAutoOrAnInteger)
{
    for (int band : {em::MStepOptions::kAutoBand, 0, 7})
    {
        em::MStepOptions o;
        o.information_band_steps = band;
        config::IniWriter w;
        o.toIni(w);
        EXPECT_EQ(w.str().find("information_band_steps = auto") != std::string::npos, band < 0) << w.str();
        auto ini = config::IniReader::fromText(w.str(), "mem.ini");
        em::MStepOptions q;
        q.fromIni(ini);
        EXPECT_EQ(q.information_band_steps, band);
    }
    for (const char* bad : {"abc", "-3", "2.5"})
    {
        auto ini = config::IniReader::fromText(std::string("[em_mstep]\ninformation_band_steps = ") + bad + "\n",
                                               "ini/em.ini");
        em::MStepOptions q;
        try
        {
            q.fromIni(ini);
            ADD_FAILURE() << bad << " accepted";
        }
        catch (const InputError& e)
        {
            const std::string m = e.what();
            EXPECT_NE(m.find("ini/em.ini"), std::string::npos) << m;
            EXPECT_NE(m.find("information_band_steps"), std::string::npos) << m;
            EXPECT_NE(m.find("auto"), std::string::npos) << m;
        }
        EXPECT_EQ(q.information_band_steps, em::MStepOptions::kAutoBand);
    }
}

// A fromIni that throws leaves the options as they were (found while porting
// the tests: it used to keep the rejected a_min = -1).
TEST(MStepOptions, FailedFromIniLeavesTheOptionsAsTheyWere)
{
    em::MStepOptions q;
    auto bad = config::IniReader::fromText("[em_mstep]\na_min = -1\n", "ini/em.ini");
    EXPECT_THROW(q.fromIni(bad), InputError);
    EXPECT_EQ(q.a_min, em::MStepOptions{}.a_min);
    EXPECT_NO_THROW(q.validate("after a failed fromIni"));
    auto ok = config::IniReader::fromText("[em_mstep]\nprior_weight = 2\n", "ini/ok.ini");
    EXPECT_NO_THROW(q.fromIni(ok));
}

TEST(MStep, EmptyDataIsAProgrammingError)
{
    EXPECT_THROW(em::MStep().run(em::test::VelocityData{}, MotionParams{}), std::invalid_argument);
    EXPECT_THROW(em::MStep().run(em::test::OdometryData{}, motion::OdometryNoise{}), std::invalid_argument);
    EXPECT_THROW(em::MStep().run(em::MStepInput{}, motion::OdometryNoise{}, motion::OdometryNoise::names()),
                 std::invalid_argument);
}

// The M-step is written once over the three-channel NoiseTable: the odometry
// model's data go through the same code, and every report speaks the model's names.
TEST(MStep, RecoversOdometryCoefficientsAndSpeaksTheirNames)
{
    motion::OdometryNoise truth;
    truth.a = {{{0.01, 1e-3, 1e-4}, {0.0025, 1e-3, 1e-4}, {3e-4, 0.01, 7.6e-5}}};
    // 1e5 samples in three regions (Synthetic.h): each coefficient's relative
    // s.e. is ≤ 1.2 % (printed): check 4 s.e. of the report, as for the velocity model.
    const auto d = em::test::odometryDirectData(100000, truth, 31);
    const auto r = em::MStep().run(d, motion::OdometryNoise{});
    ASSERT_TRUE(r.converged());
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_TRUE(r.channels[c].learned) << c;  // every odometry channel is learned
        for (int k = 0; k < 3; ++k)
        {
            const double se = r.channels[c].identifiability.a_std_error[k];
            ASSERT_TRUE(std::isfinite(se)) << c << k;
            EXPECT_LT(se, 0.02 * truth.a[c][k]) << c << k;
            EXPECT_NEAR(r.params.a[c][k], truth.a[c][k], 4 * se) << "channel " << c << " coefficient " << k;
        }
    }
    double max_rel_se = 0;
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k)
            max_rel_se = std::max(max_rel_se, r.channels[c].identifiability.a_std_error[k] / truth.a[c][k]);
    std::printf("odometry direct 1e5: max rel error %.4f, max rel s.e. %.4f\n", maxRelError(r.params, truth), max_rel_se);
    EXPECT_EQ(r.params.learn, truth.learn);
    const motion::OdometryNoise learned = r.as(motion::OdometryNoise{});
    EXPECT_EQ(learned.a, r.params.a);

    EXPECT_STREQ(r.names.model, "odometry");
    const std::string s = r.summary();
    for (const char* want : {"channel X:", "channel Y:", "channel P:", "a_Xt = ", "a_Xr = ", "a_X1 = ", "a_Pt = ",
                             "a_Pr = ", "a_P1 = ", "s_X(d=", ", dphi="})
        EXPECT_NE(s.find(want), std::string::npos) << want << " in\n" << s;
    for (const char* not_there : {"a_Vv", "a_Ww", "channel V", "channel G", "s_V("})
        EXPECT_EQ(s.find(not_there), std::string::npos) << not_there << " in\n" << s;
    EXPECT_EQ(r.channels[2].identifiability.names.channel[2], std::string("P"));
}

TEST(MStep, VelocitySummarySpeaksVelocityNames)
{
    const auto d = em::test::directData(2000, varyingTruth(), em::test::regionsDesign, 32);
    const auto r = em::MStep().run(d, MotionParams{});
    EXPECT_STREQ(r.names.model, "velocity");
    const std::string s = r.summary();
    for (const char* want : {"channel V:", "channel W:", "a_Vv = ", "a_Vw = ", "a_V1 = ", "a_Wv = ", "s_V(v=", ", w="})
        EXPECT_NE(s.find(want), std::string::npos) << want << " in\n" << s;
    // Γ is not learned by default: not reported; no odometry names.
    for (const char* not_there : {"channel G", "a_G1", "a_Xt", "channel X", "dphi"})
        EXPECT_EQ(s.find(not_there), std::string::npos) << not_there << " in\n" << s;
    EXPECT_FALSE(r.channels[2].learned);
    EXPECT_EQ(r.params.a[2], MotionParams{}.a[2]);  // copied
    // With learn_bias the biases are named too.
    MotionParams b;
    b.learn_bias = true;
    EXPECT_NE(em::MStep().run(d, b).summary().find("b_V = "), std::string::npos);
}

TEST(MStep, GenericRunEqualsTheInputRun)
{
    // run(data, prev) is run(data.input(prev), prev, prev.names()).
    const auto d = em::test::chainData(3000, varyingTruth(), em::test::regionsDesign, 33);
    const MotionParams start;
    const auto a = em::MStep().run(d, start);
    const auto b = em::MStep().run(d.input(start), start, kNames);
    EXPECT_EQ(a.params, b.params);
    EXPECT_EQ(a.objective(), b.objective());
    // The operating point of the report: the mean regressor unless given.
    const auto in = d.input(start);
    EXPECT_EQ(a.channels[0].identifiability.op.r1, in.mean_regressor.r1);
    const auto c = em::MStep().run(d, start, Regressor{1.0, 0.5});
    EXPECT_EQ(c.channels[0].identifiability.op.r1, 1.0);
    EXPECT_EQ(c.channels[0].identifiability.op.r2, 0.5);
    EXPECT_NEAR(c.channels[0].identifiability.op_variance, c.params.variance(V, {1.0, 0.5}), 1e-12);
}
