// The one in-memory form of a mission that every algorithm consumes: a
// sequence of steps, each a motion input followed by the observations made at
// the new pose. Built from a rawlog (loadRawlog) or directly by the simulator.
//
// Step k (k = 1..T) moves the vehicle from x_{k−1} to x_k with control u_k and
// then observes from x_k.
#pragma once

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

namespace mrpt::obs
{
class CObservation;
class CActionRobotMovement2D;
}

namespace amm::data
{
/// Range to a beacon of the map.
struct RangeMeasurement
{
    int beacon_id = 0;
    double range_m = 0;
};

/// Range and bearing to a landmark (CObservationBearingRange).
struct BearingRangeMeasurement
{
    int landmark_id = -1;  ///< -1 when the data association is unknown
    double range_m = 0;
    double yaw_rad = 0;  ///< bearing in the sensor frame
};

/// An observation as an MRPT object, with the rawlog record it came from (for
/// messages); what sensor models over MRPT's maps score (sensors::MetricMapSensor).
struct MrptObservation
{
    std::shared_ptr<const mrpt::obs::CObservation> obs;
    size_t record = 0;  ///< index of the rawlog object (sensory frame or observation) that held it
};

/// The motion input of a step: none (observations before the first action),
/// a velocity command (amm::CActionVelocity) or an odometry increment
/// (CActionRobotMovement2D, or successive CObservationOdometry readings).
using MotionInput = std::variant<std::monostate, motion::VelocityControl, motion::OdometryControl>;

/// "none", "velocity" or "odometry".
const char* motionInputName(const MotionInput& u);

struct Step
{
    double t = 0;  ///< time of the observations [s]
    MotionInput u;
    /// The rawlog's CActionRobotMovement2D of an odometry step (with the noise
    /// model it was recorded with), or null.
    std::shared_ptr<const mrpt::obs::CActionRobotMovement2D> odometry_action;

    std::vector<RangeMeasurement> ranges;
    double range_std_m = 0;  ///< sensor's stated std, 0 if unknown
    std::vector<BearingRangeMeasurement> bearings;
    /// Other observations (e.g. side-scan sonar blocks, laser scans), kept as MRPT objects.
    std::vector<std::shared_ptr<mrpt::obs::CObservation>> other;
    /// Every observation of the step as an MRPT object (the ranges and
    /// bearings above included; odometry readings are the motion input),
    /// in rawlog order. Laser scans are checked on load: every range finite
    /// and >= 0. Steps built in code fill it where they have MRPT objects
    /// (the laser world does; the thesis world does not).
    std::vector<MrptObservation> observations;
};

struct Dataset
{
    std::string source;  ///< file it came from, for messages
    std::vector<Step> steps;
};

/// The step's control for motion model `Control` (a step without motion input
/// gives Control{}: no motion); throws InputError naming the step and the
/// model when the step's input is of the other model.
template <class Control>
Control controlOf(const Step& s, size_t index, const std::string& source);

/// The controls of every step with an odometry increment.
std::vector<motion::OdometryControl> odometryControls(const Dataset& ds);
/// The controls of every step with a velocity command.
std::vector<motion::VelocityControl> velocityControls(const Dataset& ds);

/// Builds a dataset from an actions–observations or observations-only rawlog.
/// Throws InputError for unreadable data, NaN/inf values, or a rawlog with
/// no usable motion input or observations.
Dataset loadRawlog(const std::string& path);

}  // namespace amm::data
