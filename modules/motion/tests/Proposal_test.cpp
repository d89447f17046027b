// The batch sampler of both motion models under the filter's proposal
// q = (1 − α)·p + α·p_κ (Proposal.h): the bootstrap q = p draws what the
// single-pose sampler draws and leaves the weights alone; otherwise each
// particle's log p/q is added to its log-weight, and the weighted sample has
// the model's moments again.
#include "amm/motion/Proposal.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

using namespace amm::motion;
using amm::Rng;
using amm::Stream;

namespace
{
using Errors = std::array<double, kChannels>;

/// Per model: a control, a noise with distinct channels and biases, and the
/// channel errors e_c (value − mean) recovered exactly from a move x → x'.
template <class Model>
struct Setup;

template <>
struct Setup<VelocityModel>
{
    // v = 4 m/s with V's std 0.23 (0.69 inflated ×9): V > 0 by ≥ 5.8σ, so the
    // forward branch of the inverse recovers the drawn (V, W, Γ).
    static VelocityControl control() { return {4.0, 0.3, 1.0}; }
    static VelocityNoise noise()
    {
        VelocityNoise n;
        n.a = {{{0.002, 0.01, 0.02}, {0.0, 0.05, 0.008}, {0.0, 0.0, 0.0025}}};
        n.b = {0.1, -0.02, 0.01};
        return n;
    }
    static Errors errors(const Pose2& x, const Pose2& xn, const VelocityControl& u, const VelocityNoise& n)
    {
        const Velocities v = VelocityModel::inverse(x, xn, u.dt).forward.vel;
        return {{v.V - u.v - n.b[0], v.W - u.w - n.b[1], v.G - n.b[2]}};
    }
};

template <>
struct Setup<OdometryModel>
{
    static OdometryControl control() { return {0.3, 0.05, -0.2}; }
    static OdometryNoise noise()
    {
        OdometryNoise n;
        n.a = {{{0.004, 0.0009, 1e-4}, {0.0004, 0.0025, 4e-4}, {0.0016, 0.01, 2.5e-5}}};
        n.b = {0.01, -0.02, 0.003};
        return n;
    }
    static Errors errors(const Pose2& x, const Pose2& xn, const OdometryControl& u, const OdometryNoise& n)
    {
        const Increment e = OdometryModel::errors(OdometryModel::inverse(x, xn), u, n);
        return {{e.x, e.y, e.yaw}};
    }
};

PoseArray randomPoses(size_t n, Rng& rng)
{
    PoseArray ps;
    ps.resize(n);
    for (size_t i = 0; i < n; ++i) ps.set(i, {rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-amm::kPi, amm::kPi)});
    return ps;
}

template <class Model>
class ProposalTest : public ::testing::Test
{
};
using Models = ::testing::Types<VelocityModel, OdometryModel>;
TYPED_TEST_SUITE(ProposalTest, Models);
}  // namespace

TYPED_TEST(ProposalTest, BootstrapDrawsTheSingleSamplesAndLeavesTheWeights)
{
    using M = TypeParam;
    const auto u = Setup<M>::control();
    const auto n = Setup<M>::noise();
    Rng init = Rng::stream(1, Stream::Test), r1 = Rng::stream(2, Stream::Test), r2 = Rng::stream(2, Stream::Test);
    const PoseArray before = randomPoses(1000, init);
    PoseArray ps = before;
    std::vector<double> logw(ps.size(), -0.75), ratio(ps.size(), -1.0);
    M::sample(ps, u, n, Proposal{}, r1, logw.data(), 0, ps.size(), ratio.data());
    EXPECT_EQ(ratio, std::vector<double>(ps.size(), 1.0));  // p/q = 1: the proposal is the model
    for (size_t i = 0; i < ps.size(); ++i)
    {
        const Pose2 e = M::sample(before.pose(i), u, n, r2);
        ASSERT_NEAR(ps.x[i], e.x, 1e-9) << i;
        ASSERT_NEAR(ps.y[i], e.y, 1e-9) << i;
        ASSERT_NEAR(wrapToPi(ps.yaw[i] - e.yaw), 0.0, 1e-12) << i;
        ASSERT_NEAR(ps.cos_yaw[i], std::cos(ps.yaw[i]), 1e-15) << i;
        ASSERT_NEAR(ps.sin_yaw[i], std::sin(ps.yaw[i]), 1e-15) << i;
        ASSERT_EQ(logw[i], -0.75) << i;
    }
}

TYPED_TEST(ProposalTest, ImportanceWeightIsOneOverTheMixtureRatio)
{
    // log p/q per particle, from the recovered errors, against the formula
    // q/p = (1 − α) + α·Π_c N(e_c; κ_c s_c)/N(e_c; s_c) written independently.
    using M = TypeParam;
    const auto u = Setup<M>::control();
    const auto n = Setup<M>::noise();
    const Regressor r = M::regressor(u);
    Rng init = Rng::stream(3, Stream::Test), rng = Rng::stream(4, Stream::Test);
    for (const Proposal q : {Proposal{{{9, 9, 25}}, 0.5}, Proposal{{{4, 2, 1}}, 1.0}, Proposal{{{9, 9, 9}}, 0.3}})
    {
        const PoseArray before = randomPoses(2000, init);
        PoseArray ps = before;
        std::vector<double> logw(ps.size(), 0.0), ratio(ps.size(), -1.0);
        M::sample(ps, u, n, q, rng, logw.data(), 0, ps.size(), ratio.data());
        size_t inflated = 0;
        for (size_t i = 0; i < ps.size(); ++i)
        {
            const Errors e = Setup<M>::errors(before.pose(i), ps.pose(i), u, n);
            double log_ratio = 0, z2 = 0;  // log p_κ/p
            for (int c = 0; c < kChannels; ++c)
            {
                const double s = n.variance(c, r);
                log_ratio += amm::logNormal(e[c], q.inflation[c] * s) - amm::logNormal(e[c], s);
                z2 += e[c] * e[c] / s;
            }
            inflated += z2 > 3 * 7.8;  // far beyond p's χ²₃ 95 % point: most likely from p_κ
            const double expect = -std::log((1 - q.mixture) + q.mixture * std::exp(log_ratio));
            ASSERT_NEAR(logw[i], expect, 1e-6 * std::max(1.0, std::abs(expect))) << i;
            // The linear ratio the filter sums its predictive weights with: p/q = e^{log p/q}.
            ASSERT_NEAR(ratio[i], std::exp(logw[i]), 1e-14 * std::exp(logw[i])) << i;
        }
        EXPECT_GT(inflated, 0u) << "no particle from the inflated component";
    }
}

TYPED_TEST(ProposalTest, WeightedSampleHasTheModelsMoments)
{
    // Under q the raw sample is wider than p; reweighted by exp(logw) its
    // channel errors have mean 0 and variance s_c, within 5 standard errors of
    // the self-normalised importance-sampling estimator (from the sample itself).
    using M = TypeParam;
    const auto u = Setup<M>::control();
    const auto n = Setup<M>::noise();
    const Regressor r = M::regressor(u);
    const size_t N = 200000;
    Rng init = Rng::stream(5, Stream::Test), rng = Rng::stream(6, Stream::Test);
    const PoseArray before = randomPoses(N, init);
    for (const auto& [main, aux, alpha] : {std::array<double, 3>{9, 25, 0.5}, std::array<double, 3>{4, 1, 1.0},
                                          std::array<double, 3>{9, 9, 0.3}})
    {
        const Proposal q{M::proposalInflation(main, aux), alpha};
        PoseArray ps = before;
        std::vector<double> logw(N, 0.0);
        M::sample(ps, u, n, q, rng, logw.data());
        std::vector<Errors> e(N);
        double wsum = 0, mx = -INFINITY;
        for (double l : logw) mx = std::max(mx, l);
        std::vector<double> w(N);
        for (size_t i = 0; i < N; ++i)
        {
            e[i] = Setup<M>::errors(before.pose(i), ps.pose(i), u, n);
            wsum += (w[i] = std::exp(logw[i] - mx));
        }
        for (auto& x : w) x /= wsum;
        for (int c = 0; c < kChannels; ++c)
        {
            const double s = n.variance(c, r);
            double m1 = 0, m2 = 0, raw2 = 0;
            for (size_t i = 0; i < N; ++i)
            {
                m1 += w[i] * e[i][c];
                m2 += w[i] * e[i][c] * e[i][c];
                raw2 += e[i][c] * e[i][c] / double(N);
            }
            double v1 = 0, v2 = 0;  // Σ w̄² (f − μ̂)²: variance of the estimates
            for (size_t i = 0; i < N; ++i)
            {
                v1 += w[i] * w[i] * std::pow(e[i][c] - m1, 2);
                v2 += w[i] * w[i] * std::pow(e[i][c] * e[i][c] - m2, 2);
            }
            SCOPED_TRACE("kappa " + std::to_string(q.inflation[c]) + " alpha " + std::to_string(alpha) +
                         " channel " + std::to_string(c));
            EXPECT_NEAR(m1, 0.0, 5 * std::sqrt(v1));
            EXPECT_NEAR(m2, s, 5 * std::sqrt(v2));
            // Unweighted, the cloud has variance ((1 − α) + α·κ_c)·s_c: the check can fail.
            const double wide = (1 - alpha) + alpha * q.inflation[c];
            if (wide > 1.5)
            {
                EXPECT_GT(raw2, 0.5 * (1 + wide) * s);
            }
        }
    }
}
