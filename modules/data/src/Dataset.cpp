#include "amm/data/Dataset.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationBearingRange.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>

#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>

#include <cmath>
#include <optional>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"
#include "amm/motion/CActionVelocity.h"

namespace amm::data
{
namespace
{
class Builder
{
   public:
    explicit Builder(std::string path) : path_(std::move(path)) {}

    void action(const mrpt::obs::CAction& a, size_t record)
    {
        Step s;
        if (const auto* vel = dynamic_cast<const amm::CActionVelocity*>(&a))
        {
            if (!std::isfinite(vel->v) || !std::isfinite(vel->w) || !std::isfinite(vel->dt))
                fail(record, "CActionVelocity has a non-finite value (v, w, dt)");
            if (!(vel->dt > 0)) fail(record, "CActionVelocity dt = " + std::to_string(vel->dt) + ": must be > 0");
            s.u = motion::VelocityControl{vel->v, vel->w, vel->dt};
        }
        else if (const auto* odo = dynamic_cast<const mrpt::obs::CActionRobotMovement2D*>(&a))
        {
            const mrpt::poses::CPose2D d = odo->rawOdometryIncrementReading;
            if (!std::isfinite(d.x()) || !std::isfinite(d.y()) || !std::isfinite(d.phi()))
                fail(record, "CActionRobotMovement2D has a non-finite odometry increment");
            s.u = motion::OdometryControl{d.x(), d.y(), d.phi(), 1.0};
            s.odometry_action = std::make_shared<mrpt::obs::CActionRobotMovement2D>(*odo);
        }
        else
        {
            ++ignored_;
            return;
        }
        s.t = stampOf(a.timestamp);
        newStep(std::move(s));
    }

    void observation(const std::shared_ptr<mrpt::obs::CObservation>& o, size_t record)
    {
        if (auto odo = std::dynamic_pointer_cast<mrpt::obs::CObservationOdometry>(o))
        {
            // Observations-only rawlogs: successive absolute odometry readings.
            const mrpt::poses::CPose2D p = odo->odometry;
            if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.phi()))
                fail(record, "CObservationOdometry has a non-finite pose");
            const double t = stampOf(odo->timestamp);
            if (lastOdo_)
            {
                const mrpt::poses::CPose2D d = p - *lastOdo_;
                Step s;
                s.t = t;
                s.u = motion::OdometryControl{d.x(), d.y(), d.phi(), lastOdoT_ > 0 && t > lastOdoT_ ? t - lastOdoT_ : 1.0};
                newStep(std::move(s));
            }
            lastOdo_ = p;
            lastOdoT_ = t;
            return;
        }
        Step& s = current(stampOf(o->timestamp));
        if (s.t == 0) s.t = stampOf(o->timestamp);  // an action without a timestamp: the observations' time
        s.observations.push_back({o, record});
        if (auto br = std::dynamic_pointer_cast<mrpt::obs::CObservationBeaconRanges>(o))
        {
            for (const auto& m : br->sensedData)
            {
                // Finite only: a simulated noisy range near a beacon may be negative.
                if (!std::isfinite(m.sensedDistance))
                    fail(record, "CObservationBeaconRanges beacon " + std::to_string(m.beaconID) +
                                     ": range = " + std::to_string(m.sensedDistance) + ": must be finite");
                s.ranges.push_back({m.beaconID, m.sensedDistance});
            }
            if (std::isfinite(br->stdError) && br->stdError > 0) s.range_std_m = br->stdError;
            ++usable_;
        }
        else if (auto bro = std::dynamic_pointer_cast<mrpt::obs::CObservationBearingRange>(o))
        {
            for (const auto& m : bro->sensedData)
            {
                if (!std::isfinite(m.range) || !std::isfinite(m.yaw))
                    fail(record, "CObservationBearingRange has a non-finite range or yaw");
                s.bearings.push_back({m.landmarkID, m.range, m.yaw});
            }
            ++usable_;
        }
        else
        {
            if (const auto* scan = dynamic_cast<const mrpt::obs::CObservation2DRangeScan*>(o.get()))
                checkScan(*scan, record);
            s.other.push_back(o);
            ++usable_;
        }
    }

    Dataset finish()
    {
        if (ds_.steps.empty() || !sawMotion_)
            throw InputError(path_ + ": no usable motion input (expected amm::CActionVelocity, "
                                         "mrpt::obs::CActionRobotMovement2D or CObservationOdometry)");
        if (usable_ == 0)
            throw InputError(path_ + ": no usable observations (expected CObservationBeaconRanges, "
                                         "CObservationBearingRange, laser scans or side-scan sonar blocks)");
        ds_.source = path_;
        return std::move(ds_);
    }

   private:
    /// A laser scan's ranges must be finite and >= 0 (MRPT's likelihoods and
    /// ray tracing take them as distances; a NaN would poison every particle).
    void checkScan(const mrpt::obs::CObservation2DRangeScan& scan, size_t record) const
    {
        for (size_t i = 0; i < scan.getScanSize(); ++i)
        {
            const float r = scan.getScanRange(i);
            if (!std::isfinite(r) || r < 0)
                fail(record, "CObservation2DRangeScan '" + scan.sensorLabel + "' ray " + std::to_string(i) +
                                 ": range = " + config::formatDouble(r) + ": must be finite and >= 0");
        }
    }
    [[noreturn]] void fail(size_t record, const std::string& what) const
    {
        throw InputError(path_ + ": record " + std::to_string(record) + ": " + what);
    }
    double stampOf(mrpt::system::TTimeStamp ts) const
    {
        return ts == INVALID_TIMESTAMP ? 0.0 : mrpt::Clock::toDouble(ts);
    }
    void newStep(Step s)
    {
        sawMotion_ = true;
        ds_.steps.push_back(std::move(s));
    }
    /// The step that observations attach to; observations before any motion
    /// input get a step of their own with no motion.
    Step& current(double t)
    {
        if (ds_.steps.empty())
        {
            Step s;
            s.t = t;
            ds_.steps.push_back(s);
        }
        return ds_.steps.back();
    }

    std::string path_;
    Dataset ds_;
    size_t usable_ = 0, ignored_ = 0;
    bool sawMotion_ = false;
    std::optional<mrpt::poses::CPose2D> lastOdo_;
    double lastOdoT_ = 0;
};
}  // namespace

const char* motionInputName(const MotionInput& u)
{
    if (std::holds_alternative<motion::VelocityControl>(u)) return "velocity";
    if (std::holds_alternative<motion::OdometryControl>(u)) return "odometry";
    return "none";
}

template <class Control>
Control controlOf(const Step& s, size_t index, const std::string& source)
{
    if (const auto* c = std::get_if<Control>(&s.u)) return *c;
    if (std::holds_alternative<std::monostate>(s.u)) return Control{};
    const bool wantOdometry = std::is_same_v<Control, motion::OdometryControl>;
    throw InputError(source + ": step " + std::to_string(index) + ": " + motionInputName(s.u) +
                     " motion input needs [motion] model = " + motionInputName(s.u) + " (the configuration has " +
                     (wantOdometry ? "odometry" : "velocity") + ")");
}
template motion::VelocityControl controlOf<motion::VelocityControl>(const Step&, size_t, const std::string&);
template motion::OdometryControl controlOf<motion::OdometryControl>(const Step&, size_t, const std::string&);

namespace
{
template <class Control>
std::vector<Control> controlsOf(const Dataset& ds)
{
    std::vector<Control> us;
    for (const auto& s : ds.steps)
        if (const auto* c = std::get_if<Control>(&s.u)) us.push_back(*c);
    return us;
}
}  // namespace

std::vector<motion::OdometryControl> odometryControls(const Dataset& ds)
{
    return controlsOf<motion::OdometryControl>(ds);
}
std::vector<motion::VelocityControl> velocityControls(const Dataset& ds)
{
    return controlsOf<motion::VelocityControl>(ds);
}

Dataset loadRawlog(const std::string& path)
{
    const auto objs = io::readRawlog(path);
    Builder b(path);
    for (size_t i = 0; i < objs.size(); ++i)
    {
        const auto& o = objs[i];
        if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(o))
        {
            for (const auto& a : *ac)
                if (a) b.action(*a, i);
        }
        else if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(o))
        {
            for (const auto& ob : *sf)
                if (ob) b.observation(ob, i);
        }
        else if (auto ob = std::dynamic_pointer_cast<mrpt::obs::CObservation>(o))
            b.observation(ob, i);
        else
            throw InputError(path + ": record " + std::to_string(i) + ": unexpected object of class " +
                                 o->GetRuntimeClass()->className + " (expected actions, sensory frames or observations)");
    }
    return b.finish();
}

}  // namespace amm::data
