#include "amm/motion/VelocityModel.h"

#include <limits>

#include "amm/config/IniReader.h"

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
        br.log_det_jacobian = kNegInf;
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

/// Means (command + bias) and standard deviations of the three channels at u.
void channelMoments(const VelocityControl& u, const VelocityNoise& n, std::array<double, kChannels>& m,
                    std::array<double, kChannels>& sd)
{
    const Regressor r = VelocityModel::regressor(u);
    m = {{u.v + n.b[0], u.w + n.b[1], n.b[2]}};
    for (int c = 0; c < kChannels; ++c) sd[c] = std::sqrt(n.variance(c, r));
}
}  // namespace

VelocityNoise::VelocityNoise()
{
    a = {{{0.05, 0.05, 0.05}, {0.05, 0.05, 0.05}, {0.0, 0.0, 1e-4}}};
    learn = {{true, true, false}};
}

const NoiseNames& VelocityNoise::names()
{
    static const NoiseNames n{"velocity", {{"V", "W", "G"}}, {{"v", "w", "1"}}, {{"v", "w"}}};
    return n;
}

void VelocityNoise::fromIni(config::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    readNoiseTable(ini, section, names(), *this);
    setLearnGamma(ini.getBool(section, "learn_gamma", learnGamma()));
}

void VelocityNoise::toIni(config::IniWriter& out, const std::string& section) const
{
    writeNoiseTable(out, section, names(), *this);
    out.set(section, "learn_gamma", learnGamma());
}

void VelocityNoise::validate(const std::string& where, const std::string& section) const
{
    validateNoiseTable(*this, names(), where, section);
}

Velocities VelocityModel::sampleVelocities(const Control& u, const Noise& n, Rng& rng)
{
    std::array<double, kChannels> m, sd;
    channelMoments(u, n, m, sd);
    Velocities vel;
    vel.V = m[0] + sd[0] * rng.gaussian();
    vel.W = m[1] + sd[1] * rng.gaussian();
    vel.G = m[2] + sd[2] * rng.gaussian();
    return vel;
}

Pose2 VelocityModel::sample(const Pose2& x, const Control& u, const Noise& n, Rng& rng)
{
    return propagate(x, sampleVelocities(u, n, rng), u.dt);
}

void VelocityModel::sample(PoseArray& ps, const Control& u, const Noise& n, const Proposal& q, Rng& rng,
                           double* logw, size_t begin, size_t end, double* ratio)
{
    std::array<double, kChannels> m, sd;
    channelMoments(u, n, m, sd);
    const double dt = u.dt;
    sampleChannels(ps, m, sd, q, rng, logw,
                   [dt](PoseArray& p, size_t i, const std::array<double, kChannels>& v) {
                       advance(p, i, {v[0], v[1], v[2]}, dt);
                   },
                   begin, end, ratio);
}

std::vector<Pose2> VelocityModel::deadReckoning(const Pose2& x0, const std::vector<Control>& us)
{
    std::vector<Pose2> out{x0};
    out.reserve(us.size() + 1);
    for (const auto& u : us) out.push_back(propagate(out.back(), {u.v, u.w, 0.0}, u.dt));
    return out;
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

std::array<std::array<double, 3>, 3> VelocityModel::inverseJacobian(const Pose2& x, const Pose2& xn, double dt)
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
    return {{{dl_dx / dt, dl_dy / dt, 0.0}, {dp_dx / dt, dp_dy / dt, 0.0}, {-dp_dx / dt, -dp_dy / dt, 1.0 / dt}}};
}

double VelocityModel::branchLogDensity(const Branch& br, const Control& u, const Noise& n)
{
    if (br.log_det_jacobian == kNegInf) return br.log_det_jacobian;
    const Regressor r = regressor(u);
    const double eV = br.vel.V - u.v - n.b[V];
    const double eW = br.vel.W - u.w - n.b[W];
    const double eG = br.vel.G - n.b[G];
    return logNormal(eV, n.variance(V, r)) + logNormal(eW, n.variance(W, r)) + logNormal(eG, n.variance(G, r)) +
           br.log_det_jacobian;
}

double VelocityModel::logDensity(const Pose2& x, const Pose2& xn, const Control& u, const Noise& n)
{
    const InverseResult inv = inverse(x, xn, u.dt);
    return logAddExp(branchLogDensity(inv.forward, u, n), branchLogDensity(inv.backward, u, n));
}

double VelocityModel::forwardBranchProbability(const InverseResult& inv, const Control& u, const Noise& n)
{
    const double lf = branchLogDensity(inv.forward, u, n);
    const double lb = branchLogDensity(inv.backward, u, n);
    if (lf == lb) return lf == kNegInf ? 1.0 : 0.5;
    return 1.0 / (1.0 + std::exp(std::clamp(lb - lf, -700.0, 700.0)));
}

bool VelocityModel::finite(const Transition& t)
{
    for (const Branch* br : {&t.forward, &t.backward})
        if (!std::isfinite(br->vel.V) || !std::isfinite(br->vel.W) || !std::isfinite(br->vel.G)) return false;
    return true;
}

std::array<ChannelMoments, kChannels> VelocityModel::moments(const Transition& t, const Control& u,
                                                             const Noise& theta)
{
    const double p = forwardBranchProbability(t, u, theta), q = 1.0 - p;
    const double df[kChannels] = {t.forward.vel.V - u.v, t.forward.vel.W - u.w, t.forward.vel.G};
    const double db[kChannels] = {t.backward.vel.V - u.v, t.backward.vel.W - u.w, t.backward.vel.G};
    std::array<ChannelMoments, kChannels> m{};
    for (int c = 0; c < kChannels; ++c)
    {
        // Skip a branch with zero weight exactly (its velocity may be huge).
        if (p > 0) m[c].m1 += p * df[c], m[c].m2 += p * df[c] * df[c];
        if (q > 0) m[c].m1 += q * db[c], m[c].m2 += q * db[c] * db[c];
    }
    return m;
}

VelocityModel::Density::Density(const Control& u, const Noise& n) : inv_dt_(1.0 / u.dt)
{
    const Regressor r = regressor(u);
    const double sV = n.variance(V, r), sW = n.variance(W, r), sG = n.variance(G, r);
    mV_ = u.v + n.b[V];
    mW_ = u.w + n.b[W];
    mG_ = n.b[G];
    kV_ = 0.5 / sV;
    kW_ = 0.5 / sW;
    kG_ = 0.5 / sG;
    log_const_ = -0.5 * (3 * kLog2Pi + std::log(sV) + std::log(sW) + std::log(sG)) - 3.0 * std::log(u.dt);
}

}  // namespace amm::motion
