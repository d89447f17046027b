#include "amm/em/MStepData.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace amm::em
{
namespace
{
bool finite(const motion::Velocities& v)
{
    return std::isfinite(v.V) && std::isfinite(v.W) && std::isfinite(v.G);
}
}  // namespace

void MStepData::add(const motion::Control& u, const motion::InverseResult& inv, double p_forward)
{
    const std::string where = "MStepData::add (sample " + std::to_string(samples_.size()) + "): ";
    if (!(u.dt > 0) || !std::isfinite(u.v) || !std::isfinite(u.w))
        throw std::invalid_argument(where + "control not finite or dt <= 0");
    if (!finite(inv.forward.vel) || !finite(inv.backward.vel))
        throw std::invalid_argument(where + "branch velocity not finite");
    if (!(p_forward >= 0.0 && p_forward <= 1.0))
        throw std::invalid_argument(where + "p_forward = " + std::to_string(p_forward) +
                                    " not in [0, 1]");
    samples_.push_back({u, inv, p_forward, motion::MotionModel::Velocity});
}

TransitionSample MStepData::transition(const motion::Control& u, const motion::Pose2& x, const motion::Pose2& xn,
                                       motion::MotionModel model)
{
    if (model == motion::MotionModel::Odometry)
    {
        MStepData one;
        one.addOdometry(u, motion::OdometryModel::inverse(x, xn));
        return one.samples_.front();
    }
    return {u, motion::VelocityModel::inverse(x, xn, u.dt), 1.0, model};
}

void MStepData::addOdometry(const motion::Control& u, const motion::Increment& d)
{
    if (!std::isfinite(u.odo_x) || !std::isfinite(u.odo_y) || !std::isfinite(u.odo_yaw) ||
        !std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.yaw))
        throw std::invalid_argument("MStepData::addOdometry (sample " + std::to_string(samples_.size()) +
                                    "): increment not finite");
    // One branch: the inverse x' ⊖ x is unique.
    motion::InverseResult inv;
    inv.forward.vel = {d.x, d.y, d.yaw};
    inv.backward = inv.forward;
    inv.backward.log_det_jacobian = -std::numeric_limits<double>::infinity();
    samples_.push_back({u, inv, 1.0, motion::MotionModel::Odometry});
}

void MStepData::addTrajectory(const std::vector<motion::Pose2>& poses,
                              const std::vector<motion::Control>& controls,
                              const motion::MotionParams& p, size_t first_step)
{
    if (poses.size() != controls.size() + 1)
        throw std::invalid_argument("MStepData::addTrajectory: " + std::to_string(poses.size()) +
                                    " poses for " + std::to_string(controls.size()) +
                                    " controls (expected controls + 1)");
    for (size_t t = first_step; t < controls.size(); ++t)
    {
        if (p.model == motion::MotionModel::Odometry)
        {
            addOdometry(controls[t], motion::OdometryModel::inverse(poses[t], poses[t + 1]));
            continue;
        }
        const auto inv = motion::VelocityModel::inverse(poses[t], poses[t + 1], controls[t].dt);
        add(controls[t], inv, motion::VelocityModel::forwardBranchProbability(inv, controls[t], p));
    }
}

void MStepData::reweight(const motion::MotionParams& p)
{
    for (auto& s : samples_)
        if (s.model == motion::MotionModel::Velocity)
            s.p_forward = motion::VelocityModel::forwardBranchProbability(s.inv, s.u, p);
}

ChannelMoments MStepData::moments(motion::Channel c, size_t i) const
{
    const auto& s = samples_[i];
    const double df = deviation(c, s.inv.forward.vel, s.u, s.model);
    const double db = deviation(c, s.inv.backward.vel, s.u, s.model);
    const double p = s.p_forward, q = 1.0 - p;
    // Skip a branch with zero weight exactly (its velocity may be huge).
    ChannelMoments m;
    if (p > 0) m.m1 += p * df, m.m2 += p * df * df;
    if (q > 0) m.m1 += q * db, m.m2 += q * db * db;
    return m;
}

motion::Control MStepData::meanControl() const
{
    motion::Control m{0.0, 0.0, 0.0};
    if (samples_.empty()) return m;
    for (const auto& s : samples_)
    {
        const motion::Regressor r = regressor(s);
        m.v += std::sqrt(r.v2), m.w += std::sqrt(r.w2), m.dt += s.u.dt;
    }
    const double n = static_cast<double>(samples_.size());
    m.v /= n, m.w /= n, m.dt /= n;
    return m;
}

double MStepData::meanForwardProbability() const
{
    if (samples_.empty()) return 1.0;
    double s = 0;
    for (const auto& x : samples_) s += x.p_forward;
    return s / static_cast<double>(samples_.size());
}

}  // namespace amm::em
