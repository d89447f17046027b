#include "amm/app/OdometryBaseline.h"

#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/random/RandomGenerators.h>

#include <memory>

#include "amm/config/InputError.h"

namespace amm::app
{
namespace
{
void moveAll(const mrpt::obs::CActionRobotMovement2D& act, filter::ParticleSet& ps)
{
    act.prepareFastDrawSingleSamples();
    mrpt::poses::CPose2D d;
    for (size_t i = 0; i < ps.size(); ++i)
    {
        act.fastDrawSingleSample(d);
        const double c = std::cos(ps.yaw[i]), s = std::sin(ps.yaw[i]);
        ps.x[i] += c * d.x() - s * d.y();
        ps.y[i] += s * d.x() + c * d.y();
        ps.yaw[i] = motion::wrapToPi(ps.yaw[i] + d.phi());
    }
}
}  // namespace

filter::ParticleFilter::Propagator mrptPropagator(const motion::MrptMotionOptions& o, uint64_t seed)
{
    mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(seed ^ (seed >> 32)));
    return [o](const data::Step& s, filter::ParticleSet& ps) {
        mrpt::obs::CActionRobotMovement2D act;
        act.computeFromOdometry(mrpt::poses::CPose2D(s.u.odo_x, s.u.odo_y, s.u.odo_yaw), o);
        moveAll(act, ps);
    };
}

filter::ParticleFilter::Propagator rawlogPropagator(uint64_t seed)
{
    mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(seed ^ (seed >> 32)));
    return [](const data::Step& s, filter::ParticleSet& ps) {
        if (!s.odometry_action)
            throw InputError("step at t = " + std::to_string(s.t) +
                                 ": no CActionRobotMovement2D in the rawlog to take the recorded noise from");
        moveAll(*s.odometry_action, ps);
    };
}

std::vector<motion::Control> odometryControls(const data::Dataset& ds)
{
    std::vector<motion::Control> us;
    for (const auto& s : ds.steps)
        if (s.motion_kind == data::Step::Motion::Odometry) us.push_back(s.u);
    return us;
}

}  // namespace amm::app
