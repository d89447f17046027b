#include "amm/motion/OdometryModel.h"

#include "amm/config/IniReader.h"

namespace amm::motion
{
namespace
{
void channelMoments(const OdometryControl& u, const OdometryNoise& n, std::array<double, kChannels>& m,
                    std::array<double, kChannels>& sd)
{
    const Regressor r = OdometryModel::regressor(u);
    m = {{u.dx + n.b[0], u.dy + n.b[1], u.dyaw + n.b[2]}};
    for (int c = 0; c < kChannels; ++c) sd[c] = std::sqrt(n.variance(c, r));
}
}  // namespace

OdometryNoise::OdometryNoise()
{
    // MRPT's default odometry noise (CActionRobotMovement2D mmGaussian:
    // σ_xy = 0.01 m + 0.01·d + 0.0573 m/rad·|Δφ|, σ_φ = 0.2° + 1°/m·d + 0.05·|Δφ|)
    // in variance form: the squares of its terms, cross terms dropped.
    const double a2 = 0.001 / kDegToRad;  // RAD2DEG(0.001), applied per radian by MRPT
    a = {{{0.01 * 0.01, a2 * a2, 0.01 * 0.01},
          {0.01 * 0.01, a2 * a2, 0.01 * 0.01},
          {kDegToRad * kDegToRad, 0.05 * 0.05, (0.2 * kDegToRad) * (0.2 * kDegToRad)}}};
    learn = {{true, true, true}};
}

const NoiseNames& OdometryNoise::names()
{
    static const NoiseNames n{"odometry", {{"X", "Y", "P"}}, {{"t", "r", "1"}}, {{"d", "dphi"}}};
    return n;
}

void OdometryNoise::fromIni(config::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    readNoiseTable(ini, section, names(), *this);
    if (ini.has(section, "learn_gamma"))
        ini.fail(section, "learn_gamma", ini.getString(section, "learn_gamma", ""),
                 "is a velocity-model key; with model = odometry every channel (X, Y, P) is learned");
}

void OdometryNoise::toIni(config::IniWriter& out, const std::string& section) const
{
    writeNoiseTable(out, section, names(), *this);
}

void OdometryNoise::validate(const std::string& where, const std::string& section) const
{
    validateNoiseTable(*this, names(), where, section);
}

Increment OdometryModel::sampleIncrement(const Control& u, const Noise& n, Rng& rng)
{
    std::array<double, kChannels> m, sd;
    channelMoments(u, n, m, sd);
    return {m[0] + sd[0] * rng.gaussian(), m[1] + sd[1] * rng.gaussian(), m[2] + sd[2] * rng.gaussian()};
}

Pose2 OdometryModel::sample(const Pose2& x, const Control& u, const Noise& n, Rng& rng)
{
    return compose(x, sampleIncrement(u, n, rng));
}

void OdometryModel::sample(PoseArray& ps, const Control& u, const Noise& n, const Proposal& q, Rng& rng,
                           double* logw, size_t begin, size_t end, double* ratio)
{
    std::array<double, kChannels> m, sd;
    channelMoments(u, n, m, sd);
    sampleChannels(ps, m, sd, q, rng, logw,
                   [](PoseArray& p, size_t i, const std::array<double, kChannels>& v) {
                       p.set(i, motion::compose(p.pose(i), p.cos_yaw[i], p.sin_yaw[i], v[0], v[1], v[2]));
                   },
                   begin, end, ratio);
}

double OdometryModel::logDensity(const Pose2& x, const Pose2& xn, const Control& u, const Noise& n)
{
    const Regressor r = regressor(u);
    const Increment e = errors(inverse(x, xn), u, n);
    return logNormal(e.x, n.variance(X, r)) + logNormal(e.y, n.variance(Y, r)) + logNormal(e.yaw, n.variance(P, r));
}

OdometryModel::Density::Density(const Control& u, const Noise& n)
{
    const Regressor r = regressor(u);
    const double sX = n.variance(X, r), sY = n.variance(Y, r), sP = n.variance(P, r);
    mX_ = u.dx + n.b[X];
    mY_ = u.dy + n.b[Y];
    mP_ = u.dyaw + n.b[P];
    kX_ = 0.5 / sX;
    kY_ = 0.5 / sY;
    kP_ = 0.5 / sP;
    log_const_ = -0.5 * (3.0 * kLog2Pi + std::log(sX) + std::log(sY) + std::log(sP));
}

}  // namespace amm::motion
