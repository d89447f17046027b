// Analytic gradient and Hessian of the M-step objective vs central finite differences.
#include "amm/em/ChannelLikelihood.h"

#include <gtest/gtest.h>

#include "Synthetic.h"

using namespace amm;

namespace
{
constexpr int V = motion::VelocityModel::V, W = motion::VelocityModel::W;

/// Rows with varying controls, non-trivial branch weights and non-zero biases:
/// two independent draws per transition (forward, backward) mixed with a
/// posterior p ~ U(0, 1), as MStepData::input computes them for two branches.
em::MStepInput mixedData()
{
    motion::VelocityNoise truth;
    truth.a[0] = {0.05, 0.2, 0.02};
    truth.a[1] = {0.01, 0.1, 0.005};
    truth.b = {0.3, -0.05, 0.0};
    Rng rng = Rng::stream(11, Stream::Test);
    em::MStepInput in;
    for (int i = 0; i < 500; ++i)
    {
        const motion::VelocityControl u = em::test::regionsDesign(rng);
        const auto f = motion::VelocityModel::sampleVelocities(u, truth, rng);
        const auto b = motion::VelocityModel::sampleVelocities(u, truth, rng);
        const double p = rng.uniform(), q = 1 - p;
        const double df[3] = {f.V - u.v, f.W - u.w, f.G}, db[3] = {b.V - u.v, b.W - u.w, b.G};
        for (int c = 0; c < 3; ++c)
            in.rows[c].push_back({u.v * u.v, u.w * u.w, p * df[c] + q * db[c], p * df[c] * df[c] + q * db[c] * db[c]});
    }
    return in;
}

/// f(x) for x = (θ1, θ2, θ3, b) in either coordinate system.
template <class F>
void checkDerivatives(const F& f, const em::ChannelLikelihood::Eval& ev, const Eigen::Vector4d& x,
                      double h)
{
    for (int i = 0; i < 4; ++i)
    {
        Eigen::Vector4d xp = x, xm = x;
        xp(i) += h, xm(i) -= h;
        const double g_fd = (f(xp).value - f(xm).value) / (2 * h);
        EXPECT_NEAR(ev.grad(i), g_fd, 1e-6 * (1 + std::abs(g_fd))) << "gradient " << i;
        for (int j = 0; j < 4; ++j)
        {
            const double h_fd = (f(xp).grad(j) - f(xm).grad(j)) / (2 * h);
            EXPECT_NEAR(ev.hess(i, j), h_fd, 1e-6 * (1 + std::abs(h_fd))) << "Hessian " << i << j;
        }
        // Second derivative from values only (independent of the gradient code).
        const double hii_fd = (f(xp).value - 2 * ev.value + f(xm).value) / (h * h);
        EXPECT_NEAR(ev.hess(i, i), hii_fd, 1e-3 * (1 + std::abs(hii_fd))) << "Hessian diag " << i;
    }
    EXPECT_TRUE(ev.hess.isApprox(ev.hess.transpose(), 1e-14));
}
}  // namespace

TEST(ChannelLikelihood, GradientAndHessianMatchFiniteDifferences)
{
    const em::MStepInput d = mixedData();
    for (int c : {V, W})
    {
        SCOPED_TRACE(motion::VelocityNoise::names().channel[c]);
        const em::ChannelLikelihood L(d.rows[c]);
        // Away from the optimum, with a bias, in (a, b) and in (log a, b).
        const Eigen::Vector3d a(0.07, 0.15, 0.03);
        const double b = 0.1;
        auto fa = [&](const Eigen::Vector4d& x) { return L.evaluate(x.head<3>(), x(3)); };
        auto fe = [&](const Eigen::Vector4d& x) { return L.evaluateLog(x.head<3>(), x(3)); };
        Eigen::Vector4d xa, xe;
        xa << a, b;
        xe << a.array().log().matrix(), b;
        checkDerivatives(fa, fa(xa), xa, 1e-6);
        checkDerivatives(fe, fe(xe), xe, 1e-5);
        EXPECT_DOUBLE_EQ(fa(xa).value, L.value(a, b));
    }
}

TEST(ChannelLikelihood, ClosedFormBiasMaximisesOverB)
{
    const em::MStepInput d = mixedData();
    const em::ChannelLikelihood L(d.rows[V]);
    const Eigen::Vector3d a(0.05, 0.2, 0.02);
    const double bs = L.optimalBias(a);
    EXPECT_NEAR(L.evaluate(a, bs).grad(3), 0.0, 1e-9 * d.size());
    EXPECT_GT(L.value(a, bs), L.value(a, bs + 1e-3));
    EXPECT_GT(L.value(a, bs), L.value(a, bs - 1e-3));
}

TEST(ChannelLikelihood, OutsideTheDomainIsMinusInfinity)
{
    const em::MStepInput d = mixedData();
    const em::ChannelLikelihood L(d.rows[V]);
    EXPECT_EQ(L.value(Eigen::Vector3d(0, 0, -1), 0), -std::numeric_limits<double>::infinity());
}

// [em] memory's aggregated rows: a row of weight w counts as w copies. Two rows
// with the same regressor merged into one of weight 2 with the mean moments
// (what OnlineEm::remember does), and a row of weight 1.5, give exactly the
// value, gradient, Hessian, Fisher information, bias and mean squared error of
// the copies written out (a weight applied to the value only, or the mean
// moments not weighted, would fail).
TEST(ChannelLikelihood, AWeightedRowCountsAsThatManyCopies)
{
    const em::MStepInput d = mixedData();
    em::ChannelRows copies, merged;
    for (size_t i = 0; i + 1 < 40; i += 2)
    {
        const em::ChannelRow a = d.rows[V][i];
        em::ChannelRow b = d.rows[V][i + 1];
        b.r1sq = a.r1sq, b.r2sq = a.r2sq;  // same regressor, other moments
        copies.insert(copies.end(), {a, b, a, a, a});  // weights 2 (a and b) and 3 (a), as copies
        em::ChannelRow m = a;
        m.w = 2;
        m.m1 = 0.5 * (a.m1 + b.m1);
        m.m2 = 0.5 * (a.m2 + b.m2);
        em::ChannelRow a3 = a;
        a3.w = 3;
        merged.insert(merged.end(), {m, a3});
    }
    const em::ChannelLikelihood Lc(copies), Lm(merged);
    EXPECT_EQ(Lm.weight(), static_cast<double>(copies.size()));
    const Eigen::Vector3d a(0.04, 0.3, 0.03);
    const double b = 0.2;
    const auto ec = Lc.evaluate(a, b), em_ = Lm.evaluate(a, b);
    EXPECT_NEAR(em_.value, ec.value, 1e-9 * std::abs(ec.value));
    EXPECT_NEAR(Lm.value(a, b), Lc.value(a, b), 1e-9 * std::abs(ec.value));
    EXPECT_TRUE(em_.grad.isApprox(ec.grad, 1e-10)) << em_.grad.transpose() << " vs " << ec.grad.transpose();
    EXPECT_TRUE(em_.hess.isApprox(ec.hess, 1e-10));
    EXPECT_TRUE(Lm.expectedFisher(a).isApprox(Lc.expectedFisher(a), 1e-12));
    EXPECT_NEAR(Lm.optimalBias(a), Lc.optimalBias(a), 1e-12);
    EXPECT_NEAR(Lm.meanSquaredError(b), Lc.meanSquaredError(b), 1e-12);
    EXPECT_TRUE(Lm.meanRegressor().isApprox(Lc.meanRegressor(), 1e-12));
    em::ChannelRows bad{merged[0]};
    bad[0].w = 0;
    EXPECT_THROW(em::ChannelLikelihood{bad}, std::invalid_argument);
}
