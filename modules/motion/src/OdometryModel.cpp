#include "amm/motion/OdometryModel.h"

#include <mrpt/random/RandomGenerators.h>

namespace amm::motion
{
Increment OdometryModel::sampleIncrement(const Control& u, const MotionParams& p,
                                         mrpt::random::CRandomGenerator& rng)
{
    const double d = translation(u), r = rotation(u);
    auto draw = [&](Channel c) { return p.bias(c) + std::sqrt(p.variance(c, d, r)) * rng.drawGaussian1D_normalized(); };
    Increment inc;
    inc.x = u.odo_x + draw(Channel::V);
    inc.y = u.odo_y + draw(Channel::W);
    inc.yaw = u.odo_yaw + draw(Channel::G);
    return inc;
}

Pose2 OdometryModel::sample(const Pose2& x, const Control& u, const MotionParams& p,
                            mrpt::random::CRandomGenerator& rng)
{
    return compose(x, sampleIncrement(u, p, rng));
}

double OdometryModel::logDensity(const Pose2& x, const Pose2& xn, const Control& u, const MotionParams& p)
{
    const double d = translation(u), r = rotation(u);
    const Increment e = errors(inverse(x, xn), u, p);
    return logNormal(e.x, p.variance(Channel::V, d, r)) + logNormal(e.y, p.variance(Channel::W, d, r)) +
           logNormal(e.yaw, p.variance(Channel::G, d, r));
}

OdometryDensity::OdometryDensity(const Control& u, const MotionParams& p)
{
    constexpr double kLog2Pi = 1.8378770664093454836;
    const double d = OdometryModel::translation(u), r = OdometryModel::rotation(u);
    const double sX = p.variance(Channel::V, d, r), sY = p.variance(Channel::W, d, r),
                 sP = p.variance(Channel::G, d, r);
    mX_ = u.odo_x + p.b[0];
    mY_ = u.odo_y + p.b[1];
    mP_ = u.odo_yaw + p.b[2];
    kX_ = 0.5 / sX;
    kY_ = 0.5 / sY;
    kP_ = 0.5 / sP;
    log_const_ = -0.5 * (3.0 * kLog2Pi + std::log(sX) + std::log(sY) + std::log(sP));
}

}  // namespace amm::motion
