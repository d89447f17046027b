#include "amm/app/OdometryBaseline.h"

#include <algorithm>

#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/random/RandomGenerators.h>

#include "amm/config/InputError.h"

namespace amm::app
{
void MrptOdometryModel::sample(motion::PoseArray& ps, const Control& u, const Noise& n, const motion::Proposal&,
                               Rng&, double*, size_t, size_t, double* ratio)
{
    if (ratio) std::fill(ratio, ratio + ps.size(), 1.0);
    mrpt::obs::CActionRobotMovement2D computed;
    const mrpt::obs::CActionRobotMovement2D* act = u.recorded.get();
    if (n.use_recorded && !act)
        throw InputError("no CActionRobotMovement2D in the rawlog to take the recorded noise from at this step");
    if (!n.use_recorded)
    {
        computed.computeFromOdometry(mrpt::poses::CPose2D(u.odometry.dx, u.odometry.dy, u.odometry.dyaw), n.options);
        act = &computed;
    }
    act->prepareFastDrawSingleSamples();
    mrpt::poses::CPose2D d;
    for (size_t i = 0; i < ps.size(); ++i)
    {
        act->fastDrawSingleSample(d);
        ps.set(i, motion::compose(ps.pose(i), ps.cos_yaw[i], ps.sin_yaw[i], d.x(), d.y(), d.phi()));
    }
}

MrptOdometryModel::Control MrptOdometryModel::controlOf(const data::Step& s, size_t k, const std::string& source)
{
    Control c{data::controlOf<motion::OdometryControl>(s, k, source), s.odometry_action};
    // Observations before the first action: no motion, and nothing recorded to sample.
    if (!c.recorded && std::holds_alternative<std::monostate>(s.u))
        c.recorded = std::make_shared<mrpt::obs::CActionRobotMovement2D>();
    return c;
}

void MrptOdometryModel::seed(uint64_t seed)
{
    mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(seed ^ (seed >> 32)));
}

}  // namespace amm::app
