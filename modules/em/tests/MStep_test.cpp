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
using amm::motion::Channel;
using amm::motion::Control;
using amm::motion::MotionParams;

namespace
{
MotionParams varyingTruth()
{
    MotionParams p;
    p.a[0] = {0.05, 0.2, 0.02};
    p.a[1] = {0.01, 0.1, 0.005};
    p.a[2] = {0.0, 0.0, 1e-4};
    return p;
}

void expectFinitePositive(const MotionParams& p, double a_min)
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

double maxRelError(const MotionParams& est, const MotionParams& truth)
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
        const em::MStepData d = em::test::directData(100000, truth, em::test::regionsDesign, 1);
        const auto r = em::MStep().run(d, MotionParams{});
        ASSERT_TRUE(r.converged());
        expectWithinSe(r, truth, 4.0, 0.01);
        for (int c = 0; c < 2; ++c) EXPECT_TRUE(r.channels[c].identifiability.allCoefficientsDetermined());
        std::printf("direct 1e5: max rel error %.4f, iterations V %d W %d\n", maxRelError(r.params, truth),
                    r.channels[0].iterations, r.channels[1].iterations);
    }
    // 3e5 samples (1e5 per region): s.e. ≈ 0.47 %, so 2 % is > 4 s.e.
    {
        const em::MStepData d = em::test::directData(300000, truth, em::test::regionsDesign, 2);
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
    const em::MStepData d = em::test::chainData(100000, truth, truth, em::test::regionsDesign, 3);
    const auto r = em::MStep().run(d, MotionParams{});
    ASSERT_TRUE(r.converged());
    expectWithinSe(r, truth, 4.0, 0.01);
    std::printf("chain 1e5: max rel error %.4f, backward mass %.4f\n", maxRelError(r.params, truth),
                1 - d.meanForwardProbability());
}

TEST(MStep, SlowSpeedRegimeNeedsTheBackwardBranch)
{
    // Hovering vehicle: v ∈ [0.05, 0.6] m/s, s_V(0.2, 0) ≈ 0.045 → many backward steps.
    MotionParams truth;
    truth.a[0] = {0.3, 0.1, 0.03};
    truth.a[1] = {0.01, 0.05, 0.005};
    truth.a[2] = {0.0, 0.0, 1e-4};
    auto slow = [](mrpt::random::CRandomGenerator& rng) {
        return Control{rng.drawUniform(0.05, 0.6), rng.drawUniform(-1.0, 1.0), 1.0};
    };
    // EM on fixed trajectories: branch weights from the current estimate, M-step, repeat.
    em::MStepData d = em::test::chainData(100000, truth, MotionParams{}, slow, 4);
    const double backward = 1 - [&] {
        em::MStepData t = d;
        t.reweight(truth);
        return t.meanForwardProbability();
    }();
    EXPECT_GT(backward, 0.05);
    MotionParams cur;  // thesis start: all 0.05
    em::MStepResult r;
    int it = 0;
    double change = 1;
    for (; it < 30 && change > 1e-6; ++it)
    {
        d.reweight(cur);
        r = em::MStep().run(d, cur);
        change = maxRelError(r.params, cur);
        cur = r.params;
    }
    EXPECT_LT(change, 1e-6) << "EM on fixed trajectories did not converge";
    expectWithinSe(r, truth, 4.0, 0.15);
    std::printf("slow regime: backward mass %.4f, %d EM iterations, max rel error %.4f\n", backward, it,
                maxRelError(r.params, truth));

    // Forward branch alone (p_forward = 1): s_V is badly wrong.
    em::MStepData fwd;
    for (const auto& s : d.samples()) fwd.add(s.u, s.inv, 1.0);
    const auto rf = em::MStep().run(fwd, truth);
    const double s_true = truth.variance(Channel::V, 0.2, 0.0);
    const double s_fwd = rf.params.variance(Channel::V, 0.2, 0.0);
    const double s_two = r.params.variance(Channel::V, 0.2, 0.0);
    EXPECT_NEAR(s_two, s_true, 4 * r.channels[0].identifiability.varianceStdError(0.2, 0.0));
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
    auto constant = [](mrpt::random::CRandomGenerator&) { return Control{3.0, 0.1, 1.0}; };
    const em::MStepData d = em::test::chainData(1200, truth, start, constant, 5);
    const em::MStepOptions opt;
    const auto r = em::MStep(opt).run(d, start);
    ASSERT_TRUE(r.converged());
    expectFinitePositive(r.params, opt.a_min);

    const double s_true = truth.variance(Channel::V, 3.0, 0.1);
    const double s_hat = r.params.variance(Channel::V, 3.0, 0.1);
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
        EXPECT_NEAR(id.op_v, 3.0, 1e-12);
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
    auto constant = [](mrpt::random::CRandomGenerator&) { return Control{3.0, 0.1, 1.0}; };
    const em::MStepData d = em::test::directData(1200, truth, constant, 6);
    em::MStepOptions opt;
    opt.prior_weight = 0.0;
    const auto r = em::MStep(opt).run(d, MotionParams{});
    expectFinitePositive(r.params, opt.a_min);
    EXPECT_NEAR(r.params.variance(Channel::V, 3, 0.1), em::ChannelLikelihood(d, Channel::V).meanSquaredError(0),
                1e-8);
}

TEST(MStep, RecoversBiasesAtTheJointOptimum)
{
    MotionParams truth = varyingTruth();
    truth.b = {0.3, -0.05, 0.0};
    const em::MStepData d = em::test::directData(100000, truth, em::test::regionsDesign, 8);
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
    for (Channel c : {Channel::V, Channel::W})
    {
        const int ci = static_cast<int>(c);
        const em::ChannelLikelihood L(d, c);
        const Eigen::Vector3d a(r.params.a[ci][0], r.params.a[ci][1], r.params.a[ci][2]);
        EXPECT_NEAR(r.params.b[ci], L.optimalBias(a), 1e-10);

        MotionParams alt = start;
        alt.learn_bias = false;
        double b = start.b[ci];
        em::ChannelReport rep;
        for (int k = 0; k < 25; ++k)
        {
            alt.b[ci] = b;
            rep = mstep.runChannel(d, c, alt, false, 1, 0);  // prior centre stays `start`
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
    em::MStepData d0 = em::test::directData(5000, truth, em::test::regionsDesign, 9);
    em::MStepData d;
    for (const auto& s : d0.samples())
    {
        motion::InverseResult inv = s.inv;
        inv.forward.vel.W = inv.backward.vel.W = s.u.w;
        d.add(s.u, inv, 1.0);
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
    const em::MStepData d2 = em::test::directData(100000, t2, em::test::regionsDesign, 10);
    const auto r2 = em::MStep(opt).run(d2, MotionParams{});
    ASSERT_TRUE(r2.converged());
    expectFinitePositive(r2.params, opt.a_min);
    const em::ChannelLikelihood L(d2, Channel::V);
    const Eigen::Vector3d a_true(t2.a[0][0], opt.a_min, t2.a[0][2]);
    const Eigen::Matrix3d cov = L.expectedFisher(a_true).topLeftCorner<3, 3>().inverse();
    EXPECT_LT(r2.params.a[0][1], opt.a_min + 4 * std::sqrt(cov(1, 1)));
    EXPECT_NEAR(r2.params.a[0][0], t2.a[0][0], 4 * std::sqrt(cov(0, 0)));
    EXPECT_NEAR(r2.params.a[0][2], t2.a[0][2], 4 * std::sqrt(cov(2, 2)));
    std::printf("a_Vw = 0 truth: estimate %.3g (floor %g, s.e. %.3g)\n", r2.params.a[0][1], opt.a_min,
                std::sqrt(cov(1, 1)));

    // Γ learned from a previous estimate below the floor (a_Gv = a_Gw = 0).
    MotionParams g;
    g.learn_gamma = true;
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
    auto constant = [](mrpt::random::CRandomGenerator&) { return Control{3.0, 0.1, 1.0}; };
    const em::MStepData d = em::test::chainData(1200, truth, MotionParams{}, constant, 12);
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
    auto typo = config::IniReader::fromText("[em_mstep]\nprior_wieght = 1\n", "ini/em.ini");
    q.fromIni(typo);
    EXPECT_THROW(typo.checkUnknown(), InputError);

    em::MStepOptions v;
    v.tolerance = 0;
    EXPECT_THROW(v.validate("test"), InputError);
    EXPECT_THROW(em::MStep{v}, InputError);
}

TEST(MStep, EmptyDataIsAProgrammingError)
{
    EXPECT_THROW(em::MStep().run(em::MStepData{}, MotionParams{}), std::invalid_argument);
}
