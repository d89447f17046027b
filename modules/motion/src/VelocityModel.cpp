#include "amm/motion/VelocityModel.h"

#include <mrpt/random/RandomGenerators.h>

#include <limits>

namespace amm::motion
{
namespace
{
constexpr double kSmallTurn = 1e-4;  // |φ| below which series expansions are used

/// g(α) = α / sin α and its derivative g'(α) = (sin α − α cos α) / sin² α.
void arcFactor(double alpha, double& g, double& dg)
{
    if (std::abs(alpha) < kSmallTurn)
    {
        const double a2 = alpha * alpha;
        g = 1.0 + a2 / 6.0;
        dg = alpha / 3.0;
        return;
    }
    const double s = std::sin(alpha), c = std::cos(alpha);
    g = alpha / s;
    dg = (s - alpha * c) / (s * s);
}

/// One preimage from the chord direction angle α (φ = 2α) and signed chord.
Branch makeBranch(double alpha, double chord, double sign, double dtheta, double dt)
{
    Branch br;
    const double phi = 2.0 * alpha;
    if (std::abs(std::sin(alpha)) < 1e-12 && std::abs(alpha) > 1.0)
    {
        // Half-turn (φ = ±2π): the arc length is unbounded; zero density.
        br.vel = {0.0, phi / dt, wrapToPi(dtheta - phi) / dt};
        br.log_det_jacobian = -std::numeric_limits<double>::infinity();
        return br;
    }
    double g, dg;
    arcFactor(alpha, g, dg);
    br.vel.V = sign * chord * g / dt;
    br.vel.W = phi / dt;
    br.vel.G = wrapToPi(dtheta - phi) / dt;
    const double c = std::max(chord, 1e-12);
    br.log_det_jacobian = std::log(2.0 * g / c) - 3.0 * std::log(dt);
    return br;
}
}  // namespace

TransitionDensity::TransitionDensity(const Control& u, const MotionParams& p)
    : dt_(u.dt), inv_dt_(1.0 / u.dt)
{
    const double sV = p.variance(Channel::V, u.v, u.w), sW = p.variance(Channel::W, u.v, u.w),
                 sG = p.variance(Channel::G, u.v, u.w);
    mV_ = u.v + p.bias(Channel::V);
    mW_ = u.w + p.bias(Channel::W);
    mG_ = p.bias(Channel::G);
    kV_ = 0.5 / sV;
    kW_ = 0.5 / sW;
    kG_ = 0.5 / sG;
    constexpr double kLog2Pi = 1.8378770664093454836;
    log_const_ = -0.5 * (3 * kLog2Pi + std::log(sV) + std::log(sW) + std::log(sG)) - 3.0 * std::log(u.dt);
}

double wrapToPi(double a)
{
    if (a > -M_PI && a <= M_PI) return a;
    a = std::fmod(a + M_PI, 2.0 * M_PI);
    if (a <= 0) a += 2.0 * M_PI;
    return a - M_PI;
}

Velocities VelocityModel::sampleVelocities(const Control& u, const MotionParams& p,
                                           mrpt::random::CRandomGenerator& rng)
{
    Velocities vel;
    vel.V = u.v + p.bias(Channel::V) +
            std::sqrt(p.variance(Channel::V, u.v, u.w)) * rng.drawGaussian1D_normalized();
    vel.W = u.w + p.bias(Channel::W) +
            std::sqrt(p.variance(Channel::W, u.v, u.w)) * rng.drawGaussian1D_normalized();
    vel.G = p.bias(Channel::G) +
            std::sqrt(p.variance(Channel::G, u.v, u.w)) * rng.drawGaussian1D_normalized();
    return vel;
}

Pose2 VelocityModel::sample(const Pose2& x, const Control& u, const MotionParams& p,
                            mrpt::random::CRandomGenerator& rng)
{
    return propagate(x, sampleVelocities(u, p, rng), u.dt);
}

InverseResult VelocityModel::inverse(const Pose2& x, const Pose2& xn, double dt)
{
    const double dx = xn.x - x.x, dy = xn.y - x.y;
    const double c0 = std::cos(x.yaw), s0 = std::sin(x.yaw);
    const double a = c0 * dx + s0 * dy, b = -s0 * dx + c0 * dy;
    const double chord = std::hypot(a, b);
    const double dtheta = xn.yaw - x.yaw;
    InverseResult r;
    r.forward = makeBranch(std::atan2(b, a), chord, +1.0, dtheta, dt);
    r.backward = makeBranch(std::atan2(-b, -a), chord, -1.0, dtheta, dt);
    return r;
}

std::array<std::array<double, 3>, 3> VelocityModel::inverseJacobian(const Pose2& x, const Pose2& xn,
                                                                    double dt)
{
    const double dx = xn.x - x.x, dy = xn.y - x.y;
    const double c0 = std::cos(x.yaw), s0 = std::sin(x.yaw);
    const double a = c0 * dx + s0 * dy, b = -s0 * dx + c0 * dy;
    const double c2 = a * a + b * b, c = std::sqrt(c2);
    double g, dg;
    arcFactor(std::atan2(b, a), g, dg);
    // ∂ℓ/∂(a,b) and ∂φ/∂(a,b), with ℓ = c·g(α), φ = 2α, α = atan2(b, a)
    const double dl_da = (g * a - dg * b) / c, dl_db = (g * b + dg * a) / c;
    const double dp_da = -2.0 * b / c2, dp_db = 2.0 * a / c2;
    // (a, b) = R(−θ)(x' − x, y' − y): ∂a/∂x' = c0, ∂a/∂y' = s0, ∂b/∂x' = −s0, ∂b/∂y' = c0
    const double dl_dx = dl_da * c0 - dl_db * s0, dl_dy = dl_da * s0 + dl_db * c0;
    const double dp_dx = dp_da * c0 - dp_db * s0, dp_dy = dp_da * s0 + dp_db * c0;
    return {{{dl_dx / dt, dl_dy / dt, 0.0},
             {dp_dx / dt, dp_dy / dt, 0.0},
             {-dp_dx / dt, -dp_dy / dt, 1.0 / dt}}};
}

double VelocityModel::branchLogDensity(const Branch& br, const Control& u, const MotionParams& p)
{
    if (br.log_det_jacobian == -std::numeric_limits<double>::infinity()) return br.log_det_jacobian;
    const double eV = br.vel.V - u.v - p.bias(Channel::V);
    const double eW = br.vel.W - u.w - p.bias(Channel::W);
    const double eG = br.vel.G - p.bias(Channel::G);
    return logNormal(eV, p.variance(Channel::V, u.v, u.w)) +
           logNormal(eW, p.variance(Channel::W, u.v, u.w)) +
           logNormal(eG, p.variance(Channel::G, u.v, u.w)) + br.log_det_jacobian;
}

double VelocityModel::logDensity(const Pose2& x, const Pose2& xn, const Control& u,
                                 const MotionParams& p)
{
    const InverseResult inv = inverse(x, xn, u.dt);
    const double lf = branchLogDensity(inv.forward, u, p);
    const double lb = branchLogDensity(inv.backward, u, p);
    const double m = std::max(lf, lb);
    if (m == -std::numeric_limits<double>::infinity()) return m;
    return m + std::log1p(std::exp(std::min(lf, lb) - m));
}

double VelocityModel::forwardBranchProbability(const InverseResult& inv, const Control& u,
                                               const MotionParams& p)
{
    const double lf = branchLogDensity(inv.forward, u, p);
    const double lb = branchLogDensity(inv.backward, u, p);
    if (lf == lb) return lf == -std::numeric_limits<double>::infinity() ? 1.0 : 0.5;
    return 1.0 / (1.0 + std::exp(std::clamp(lb - lf, -700.0, 700.0)));
}

}  // namespace amm::motion
