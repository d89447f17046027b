#include "amm/motion/VelocityModel.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <vector>

#include "amm/core/Random.h"

using namespace amm::motion;
using amm::Rng;
using amm::Stream;
using Control = VelocityControl;

namespace
{
constexpr double kPi = amm::kPi;

VelocityNoise noise(double sV, double sW, double sG)
{
    VelocityNoise p;
    p.a = {{{0, 0, sV}, {0, 0, sW}, {0, 0, sG}}};
    return p;
}

/// Independent reference: Euler integration of ẋ = V cos θ, ẏ = V sin θ, θ̇ = W.
Pose2 eulerIntegrate(Pose2 x, const Velocities& vel, double dt, int steps = 200000)
{
    const double h = dt / steps;
    for (int i = 0; i < steps; ++i)
    {
        const double th_mid = x.yaw + 0.5 * vel.W * h;
        x.x += vel.V * h * std::cos(th_mid);
        x.y += vel.V * h * std::sin(th_mid);
        x.yaw += vel.W * h;
    }
    x.yaw = wrapToPi(x.yaw + vel.G * dt);
    return x;
}

/// ∫ p(x'|x,u) dx' on a polar grid around x: (a, b) = c·(cos α, sin α), dA = c dc dα,
/// θ' over one full period. Midpoint rule (spectrally accurate in the periodic α, θ').
double integrateDensity(const Control& u, const VelocityNoise& p, bool forward_only = false)
{
    const Pose2 x{0.0, 0.0, 0.0};
    const double sV = p.variance(VelocityModel::V, VelocityModel::regressor(u));
    const double cmax = (std::abs(u.v) + 7.0 * std::sqrt(sV)) * u.dt;
    // Midpoint rule: spacing in θ' below σ_Γ keeps the periodic error ~exp(−2π²σ²/h²).
    const int nc = 300, na = 360, nt = 72;
    const double hc = cmax / nc, ha = 2 * kPi / na, ht = 2 * kPi / nt;
    double sum = 0;
    for (int i = 0; i < nc; ++i)
    {
        const double c = (i + 0.5) * hc;
        for (int j = 0; j < na; ++j)
        {
            const double al = -kPi + (j + 0.5) * ha;
            const Pose2 base{c * std::cos(al), c * std::sin(al), 0.0};
            for (int k = 0; k < nt; ++k)
            {
                Pose2 xn = base;
                xn.yaw = -kPi + (k + 0.5) * ht;
                double ld;
                if (forward_only)
                    ld = VelocityModel::branchLogDensity(VelocityModel::inverse(x, xn, u.dt).forward, u, p);
                else
                    ld = VelocityModel::logDensity(x, xn, u, p);
                sum += std::exp(ld) * c;
            }
        }
    }
    return sum * hc * ha * ht;
}
}  // namespace

TEST(VelocityModel, PropagateMatchesEulerIntegration)
{
    const Pose2 x{1.0, -2.0, 0.7};
    for (const Velocities vel : {Velocities{3, 0.1, 0.01}, Velocities{1, 1.5, 0}, Velocities{2, -0.8, -0.02},
                                 Velocities{-1.5, 0.4, 0}, Velocities{2, 0, 0}})
    {
        const Pose2 a = VelocityModel::propagate(x, vel, 1.3);
        const Pose2 b = eulerIntegrate(x, vel, 1.3);
        EXPECT_NEAR(a.x, b.x, 1e-8);
        EXPECT_NEAR(a.y, b.y, 1e-8);
        EXPECT_NEAR(wrapToPi(a.yaw - b.yaw), 0.0, 1e-9);
    }
}

TEST(VelocityModel, AdvanceInPlaceEqualsPropagateAndKeepsItsTrigonometryOverLongRuns)
{
    // advance() rotates the stored cos/sin of the yaw by φ and Γ·Δt instead of
    // recomputing them: one step must equal propagate() (straight, small turn,
    // large turn, large final rotation), and 100 000 steps must not let the
    // stored cos/sin drift from those of the yaw.
    const std::vector<Velocities> vels = {{3, 0, 0}, {3, 2e-5, 1e-3}, {3, 0.7, -0.05}, {-1, -2.5, 0.4}, {0.5, 0.1, -3}};
    Rng rng = Rng::stream(31, Stream::Test);
    for (const Velocities& v : vels)
        for (int k = 0; k < 50; ++k)
        {
            const Pose2 x{rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-kPi, kPi)};
            PoseArray ps;
            ps.resize(1);
            ps.set(0, x);
            VelocityModel::advance(ps, 0, v, 0.7);
            const Pose2 e = VelocityModel::propagate(x, v, 0.7);
            ASSERT_NEAR(ps.x[0], e.x, 1e-12);
            ASSERT_NEAR(ps.y[0], e.y, 1e-12);
            ASSERT_EQ(ps.yaw[0], e.yaw);
            ASSERT_NEAR(ps.cos_yaw[0], std::cos(e.yaw), 1e-15);
            ASSERT_NEAR(ps.sin_yaw[0], std::sin(e.yaw), 1e-15);
        }
    PoseArray ps;
    ps.resize(1);
    ps.set(0, {0, 0, 0.3});
    double worst = 0;
    for (int t = 0; t < 100000; ++t)
    {
        VelocityModel::advance(ps, 0, {rng.gaussian(3, 1), rng.gaussian(0, 0.7), rng.gaussian(0, 0.05)}, 1.0);
        worst = std::max({worst, std::abs(ps.cos_yaw[0] - std::cos(ps.yaw[0])),
                          std::abs(ps.sin_yaw[0] - std::sin(ps.yaw[0]))});
    }
    EXPECT_LT(worst, 1e-12);
}

TEST(VelocityModel, QuarterCircleByHand)
{
    // v = 1, w = π/2 for 1 s from the origin, heading +x: a left quarter circle of
    // radius 2/π ending at (2/π, 2/π) heading +y.
    const Pose2 r = VelocityModel::propagate({0, 0, 0}, {1.0, kPi / 2, 0.0}, 1.0);
    EXPECT_NEAR(r.x, 2 / kPi, 1e-12);
    EXPECT_NEAR(r.y, 2 / kPi, 1e-12);
    EXPECT_NEAR(r.yaw, kPi / 2, 1e-12);
}

TEST(VelocityModel, ContinuousAcrossZeroTurnRate)
{
    const Pose2 x{0.5, 0.5, -1.0};
    const double dt = 2.0;
    // Across the series/closed-form switch at |W·dt| = 1e-4 and at W = 0.
    for (const double W0 : {0.5e-4, -0.5e-4, 0.0})
    {
        const Pose2 a = VelocityModel::propagate(x, {3.0, W0 - 1e-12, 0}, dt);
        const Pose2 b = VelocityModel::propagate(x, {3.0, W0 + 1e-12, 0}, dt);
        EXPECT_NEAR(a.x, b.x, 1e-10);
        EXPECT_NEAR(a.y, b.y, 1e-10);
    }
    // Straight-line limit.
    const Pose2 s = VelocityModel::propagate(x, {3.0, 0.0, 0}, dt);
    EXPECT_NEAR(s.x, x.x + 6.0 * std::cos(x.yaw), 1e-12);
    EXPECT_NEAR(s.y, x.y + 6.0 * std::sin(x.yaw), 1e-12);
    // The density is continuous too (series branch of the inverse at b → 0).
    const Control u{3.0, 0.0, dt};
    const VelocityNoise p = noise(0.5, 0.05, 0.01);
    const double l0 = VelocityModel::logDensity(x, s, u, p);
    Pose2 s2 = s;
    s2.x += 1e-9;
    EXPECT_NEAR(VelocityModel::logDensity(x, s2, u, p), l0, 1e-6);
    EXPECT_TRUE(std::isfinite(l0));
}

TEST(VelocityModel, InverseOfSampleReturnsTheSampledNoise)
{
    Rng rng = Rng::stream(42, Stream::Test);
    const Pose2 x{10.0, -3.0, 2.5};
    int backward = 0;
    for (const Control u : {Control{3, 0.1, 1}, Control{0.2, 0.0, 1}, Control{0.0, 0.3, 0.5}, Control{1, -0.5, 2}})
    {
        const VelocityNoise p = noise(0.05, 0.02, 0.01);
        for (int i = 0; i < 2000; ++i)
        {
            const Velocities vel = VelocityModel::sampleVelocities(u, p, rng);
            const Pose2 xn = VelocityModel::propagate(x, vel, u.dt);
            const InverseResult inv = VelocityModel::inverse(x, xn, u.dt);
            const Velocities& r = vel.V >= 0 ? inv.forward.vel : inv.backward.vel;
            backward += vel.V < 0;
            ASSERT_NEAR(r.V, vel.V, 1e-9);
            ASSERT_NEAR(r.W, vel.W, 1e-9);
            ASSERT_NEAR(r.G, vel.G, 1e-9);
        }
    }
    EXPECT_GT(backward, 100);  // the backward branch was exercised
}

TEST(VelocityModel, MonteCarloMomentsMatchLinearisedModel)
{
    Rng rng = Rng::stream(7, Stream::Test);
    const Pose2 x{1.0, 2.0, 0.3};
    const Control u{3.0, 0.1, 1.0};
    const VelocityNoise p = noise(0.01, 1e-4, 1e-4);
    const int n = 200000;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d m2 = Eigen::Matrix3d::Zero();
    for (int i = 0; i < n; ++i)
    {
        const Pose2 s = VelocityModel::sample(x, u, p, rng);
        const Eigen::Vector3d d(s.x, s.y, s.yaw);
        mean += d;
        m2 += d * d.transpose();
    }
    mean /= n;
    const Eigen::Matrix3d cov = m2 / n - mean * mean.transpose();

    // Linearised model: x' ≈ f(v, w, 0) + G·ε, Σ = G·diag(s)·Gᵀ, G = ∂f/∂(V, W, Γ).
    const Pose2 f0 = VelocityModel::propagate(x, {u.v, u.w, 0}, u.dt);
    Eigen::Matrix3d G;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k)
    {
        Velocities vp{u.v, u.w, 0}, vm{u.v, u.w, 0};
        double* pp = k == 0 ? &vp.V : k == 1 ? &vp.W : &vp.G;
        double* pm = k == 0 ? &vm.V : k == 1 ? &vm.W : &vm.G;
        *pp += h;
        *pm -= h;
        const Pose2 a = VelocityModel::propagate(x, vp, u.dt), b = VelocityModel::propagate(x, vm, u.dt);
        G.col(k) << (a.x - b.x) / (2 * h), (a.y - b.y) / (2 * h), wrapToPi(a.yaw - b.yaw) / (2 * h);
    }
    const Eigen::Matrix3d S = G * Eigen::Vector3d(0.01, 1e-4, 1e-4).asDiagonal() * G.transpose();
    for (int r = 0; r < 3; ++r)
    {
        const double se = std::sqrt(S(r, r) / n);
        EXPECT_NEAR(mean(r), (r == 0 ? f0.x : r == 1 ? f0.y : f0.yaw), 5 * se + 1e-3 * std::sqrt(S(r, r)));
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(cov(r, c), S(r, c), 0.03 * std::sqrt(S(r, r) * S(c, c))) << r << "," << c;
    }
}

TEST(VelocityModel, AnalyticJacobianMatchesFiniteDifferences)
{
    const Pose2 x{0.3, -0.2, 0.9};
    for (const Pose2 xn : {Pose2{3.0, 1.5, 1.1}, Pose2{-1.0, 2.0, -2.0}, Pose2{0.31, -0.1, 0.9}, Pose2{2.0, 2.5, 2.0}})
    {
        const double dt = 1.5;
        const auto J = VelocityModel::inverseJacobian(x, xn, dt);
        const double h = 1e-6;
        for (int k = 0; k < 3; ++k)
        {
            Pose2 p = xn, m = xn;
            (k == 0 ? p.x : k == 1 ? p.y : p.yaw) += h;
            (k == 0 ? m.x : k == 1 ? m.y : m.yaw) -= h;
            const Velocities a = VelocityModel::inverse(x, p, dt).forward.vel;
            const Velocities b = VelocityModel::inverse(x, m, dt).forward.vel;
            EXPECT_NEAR(J[0][k], (a.V - b.V) / (2 * h), 1e-6);
            EXPECT_NEAR(J[1][k], (a.W - b.W) / (2 * h), 1e-6);
            EXPECT_NEAR(J[2][k], (a.G - b.G) / (2 * h), 1e-6);
        }
        Eigen::Matrix3d Jm;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) Jm(r, c) = J[r][c];
        EXPECT_NEAR(VelocityModel::inverse(x, xn, dt).forward.log_det_jacobian, std::log(std::abs(Jm.determinant())),
                    1e-9);
    }
}

TEST(VelocityModel, BackwardJacobianIsForwardJacobianAtMirroredDisplacement)
{
    const Pose2 x{0, 0, 0};
    const Pose2 xn{1.2, 0.4, 0.5}, mirrored{-1.2, -0.4, 0.5};
    EXPECT_NEAR(VelocityModel::inverse(x, xn, 1.0).backward.log_det_jacobian,
                VelocityModel::inverse(x, mirrored, 1.0).forward.log_det_jacobian, 1e-12);
}

TEST(VelocityModel, DensityIntegratesToOne)
{
    struct Case
    {
        Control u;
        double sV, sW, sG;
    };
    for (const Case& c : {Case{{3, 0.1, 1}, 0.5, 0.05, 0.01}, Case{{3, 0.0, 1}, 0.5, 0.05, 0.01},
                          Case{{1, 0.5, 1}, 0.1, 0.02, 0.005}, Case{{0.0, 0.3, 1}, 0.01, 0.01, 0.01},
                          Case{{0.2, 0.0, 1}, 0.05, 0.02, 0.01}, Case{{2.0, -0.3, 0.5}, 0.3, 0.05, 0.02}})
    {
        const double I = integrateDensity(c.u, noise(c.sV, c.sW, c.sG));
        EXPECT_NEAR(I, 1.0, 0.01) << "v=" << c.u.v << " w=" << c.u.w << " dt=" << c.u.dt;
        std::printf("v=%g w=%g dt=%g: integral %.5f\n", c.u.v, c.u.w, c.u.dt, I);
    }
}

TEST(VelocityModel, ForwardBranchAloneLosesMassWhenTheVehicleCanMoveBackwards)
{
    // docs/motion-models.md: at v = 0.2, s_V = 0.05 the backward branch holds ~18 % of the mass.
    const Control u{0.2, 0.0, 1};
    const VelocityNoise p = noise(0.05, 0.02, 0.01);
    const double fwd = integrateDensity(u, p, true);
    EXPECT_NEAR(1.0 - fwd, 0.186, 0.01);  // P(V < 0) = Φ(−0.2/√0.05)
}

TEST(VelocityModel, WrapToPi)
{
    EXPECT_DOUBLE_EQ(wrapToPi(kPi), kPi);
    EXPECT_NEAR(wrapToPi(-kPi), kPi, 1e-15);
    EXPECT_NEAR(wrapToPi(3 * kPi / 2), -kPi / 2, 1e-15);
    EXPECT_NEAR(wrapToPi(-7.0), -7.0 + 2 * kPi, 1e-15);
}

TEST(VelocityModel, PreparedTransitionDensityEqualsLogDensity)
{
    Rng rng = Rng::stream(3, Stream::Test);
    for (const Control u : {Control{3, 0.1, 1}, Control{0.2, 0.0, 1}, Control{0.0, 0.3, 0.5}, Control{1, -0.5, 2}})
    {
        VelocityNoise p = noise(0.05, 0.02, 0.01);
        p.b = {0.1, -0.02, 0.003};
        const VelocityModel::Density f(u, p);
        for (int i = 0; i < 3000; ++i)
        {
            const Pose2 x{rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi)};
            // near the model's mass and far from it (including backward moves)
            const Pose2 xn = i % 2 ? VelocityModel::sample(x, u, p, rng)
                                   : Pose2{x.x + rng.uniform(-3, 3), x.y + rng.uniform(-3, 3),
                                           rng.uniform(-kPi, kPi)};
            const double ref = VelocityModel::logDensity(x, xn, u, p);
            const double got = f(x, xn);
            if (std::isinf(ref))
                EXPECT_EQ(got, ref);
            else
                ASSERT_NEAR(got, ref, 1e-9 * std::max(1.0, std::abs(ref))) << i;
        }
    }
}

TEST(VelocityModel, ThesisDefaultsAndTheGammaChannel)
{
    const VelocityNoise n;
    for (int c : {VelocityModel::V, VelocityModel::W})
        for (int k = 0; k < 3; ++k) EXPECT_EQ(n.a[c][k], 0.05) << c << k;
    EXPECT_EQ(n.a[VelocityModel::G][0], 0.0);
    EXPECT_EQ(n.a[VelocityModel::G][1], 0.0);
    EXPECT_EQ(n.a[VelocityModel::G][2], 1e-4);
    for (double b : n.b) EXPECT_EQ(b, 0.0);
    EXPECT_FALSE(n.learnGamma());
    EXPECT_TRUE(n.learn[VelocityModel::V] && n.learn[VelocityModel::W]);
    EXPECT_FALSE(n.learn_bias);
    VelocityNoise g = n;
    g.setLearnGamma(true);
    EXPECT_TRUE(g.learn[VelocityModel::G]);
    // Channels are plain ints indexing the table; the regressor is (v, w).
    const Regressor r = VelocityModel::regressor({3.0, -0.1, 2.0});
    EXPECT_EQ(r.r1, 3.0);
    EXPECT_EQ(r.r2, -0.1);
    EXPECT_DOUBLE_EQ(n.variance(VelocityModel::W, r), 9 * 0.05 + 0.01 * 0.05 + 0.05);
    const auto k = VelocityModel::proposalInflation(9.0, 25.0);
    EXPECT_EQ(k[VelocityModel::V], 9.0);
    EXPECT_EQ(k[VelocityModel::W], 9.0);
    EXPECT_EQ(k[VelocityModel::G], 25.0);
}

TEST(VelocityModel, DeadReckoningIntegratesTheControlsWithoutNoise)
{
    const Pose2 x0{200, 170, 0};
    const std::vector<Control> us{{3, 0.1, 1}, {2, -0.2, 0.5}, {0, 0.3, 2}, {-1, 0, 1}};
    const auto xs = VelocityModel::deadReckoning(x0, us);
    ASSERT_EQ(xs.size(), us.size() + 1);
    EXPECT_EQ(xs[0].x, x0.x);
    for (size_t k = 0; k < us.size(); ++k)
    {
        const Pose2 e = VelocityModel::propagate(xs[k], {us[k].v, us[k].w, 0.0}, us[k].dt);
        EXPECT_EQ(xs[k + 1].x, e.x);
        EXPECT_EQ(xs[k + 1].y, e.y);
        EXPECT_EQ(xs[k + 1].yaw, e.yaw);
    }
    EXPECT_NEAR(xs[4].x, xs[3].x - std::cos(xs[3].yaw), 1e-12);  // 1 m backwards
}

TEST(VelocityModel, KernelOverParticlesEqualsLogDensity)
{
    Rng rng = Rng::stream(4, Stream::Test);
    const Control u{2.0, 0.2, 1.0};
    VelocityNoise p = noise(0.05, 0.02, 0.01);
    p.b = {0.05, -0.01, 0.002};
    PoseArray ps;
    ps.resize(200);
    for (size_t i = 0; i < ps.size(); ++i)
        ps.set(i, {rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi)});
    const VelocityModel::Kernel kernel(ps, u, p);
    for (size_t i = 0; i < ps.size(); ++i)
    {
        const Pose2 x = VelocityModel::state(ps, i);
        EXPECT_EQ(x.x, ps.x[i]);
        const Pose2 xn = i % 2 ? VelocityModel::sample(x, u, p, rng) : Pose2{x.x + 1, x.y - 0.5, x.yaw + 0.2};
        const double ref = VelocityModel::logDensity(x, xn, u, p);
        ASSERT_NEAR(kernel(i, xn), ref, 1e-9 * std::max(1.0, std::abs(ref))) << i;
    }
}

TEST(VelocityModel, BranchMomentsForTheMStep)
{
    // A move that both branches explain (wide V and W noise, so that the
    // backward branch's near-full circle is plausible too): the moments are the
    // branch-weighted deviations from the command; the Γ deviation is Γ.
    const Control u{0.2, 0.05, 1.0};
    const VelocityNoise p = noise(10.0, 10.0, 0.01);
    const Pose2 x{1, 2, 0.3};
    const Pose2 xn = VelocityModel::propagate(x, {0.05, 0.1, 0.02}, u.dt);
    const auto t = VelocityModel::transition(x, xn, u);
    ASSERT_TRUE(VelocityModel::finite(t));
    const double pf = VelocityModel::forwardBranchProbability(t, u, p);
    EXPECT_GT(pf, 0.01);
    EXPECT_LT(pf, 0.99);
    const auto m = VelocityModel::moments(t, u, p);
    const double df[3] = {t.forward.vel.V - u.v, t.forward.vel.W - u.w, t.forward.vel.G};
    const double db[3] = {t.backward.vel.V - u.v, t.backward.vel.W - u.w, t.backward.vel.G};
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_NEAR(m[c].m1, pf * df[c] + (1 - pf) * db[c], 1e-12) << c;
        EXPECT_NEAR(m[c].m2, pf * df[c] * df[c] + (1 - pf) * db[c] * db[c], 1e-12) << c;
    }
    EXPECT_NEAR(t.forward.vel.V, 0.05, 1e-9);
    EXPECT_NEAR(t.forward.vel.G, 0.02, 1e-9);
    // The forward branch's posterior is its share of the two-branch density.
    const double lf = VelocityModel::branchLogDensity(t.forward, u, p);
    EXPECT_NEAR(std::log(pf), lf - VelocityModel::logDensity(x, xn, u, p), 1e-9);
}
