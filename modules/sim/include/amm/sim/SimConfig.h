// Configuration of the simulated world (thesis §4.1) and of its scheduled
// changes (thesis §4.2), one struct per INI section:
//   [simulation]   world, landmarks, initial pose, sensor, steps, Δt, seed
//   [true_motion]  the true motion noise: model = velocity (motion::VelocityNoise,
//                  the thesis world) or odometry (motion::OdometryNoise, the
//                  laser world of LaserWorld.h)
//   [changes]      change_N = STEP ACTION ARGS…   (grammar: ini/thesis.ini)
//   [controls]     the commanded (v, w) profile
//
// Step k (k = 1..steps) moves x_{k−1} → x_k with u_k, then observes at x_k
// (data::Dataset). A change at step k is in effect for that move and that
// observation and every later one.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"
#include "amm/sim/SurveyPlan.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::sim
{
enum class InitialPose
{
    Fixed,   ///< initial_x, initial_y, initial_yaw_deg
    Uniform  ///< x, y uniform over the world, yaw uniform in [−π, π) (as the thesis)
};

/// One scheduled change, `change_N = STEP ACTION ARGS…`.
struct Change
{
    enum class Kind
    {
        Set,                 ///< STEP set PARAM VALUE: a true motion coefficient (of the [true_motion] model)
        RangeStd,            ///< STEP range_std VALUE
        BearingStd,          ///< STEP bearing_std VALUE [deg] (sensor = range_bearing)
        DriftAdditive,       ///< STEP drift_additive A B:      V ~ N(v − A, s_V), W ~ N(w − B, s_W)
        DriftMultiplicative  ///< STEP drift_multiplicative A B: V ~ N(v·A, s_V),   W ~ N(w·B, s_W)
    };
    std::string key;    ///< "change_3", for messages and outputs
    int index = 0;      ///< N of change_N (order of application within a step)
    int step = 1;       ///< first step k it applies to, 1..steps
    Kind kind = Kind::Set;
    std::string param;  ///< for Set: a name of the true model's parameters (SimConfig::trueNames())
    double a = 0, b = 0;  ///< VALUE (a) or A, B

    /// The right-hand side as written in INI ("60 set a_Vv 0.5").
    std::string text() const;
};

/// Drift terms in effect at one step (thesis §4.2). With both kinds active,
/// the means are E[V] = v·mul_V − add_V and E[W] = w·mul_W − add_W (plus the
/// true biases b_V, b_W); the variances stay s_V(v, w), s_W(v, w) of the
/// commanded control.
struct Drift
{
    double add_V = 0, add_W = 0;  ///< drift_additive A, B [m/s, rad/s]
    double mul_V = 1, mul_W = 1;  ///< drift_multiplicative A, B [1]
};

enum class ControlProfile
{
    Constant,    ///< v, w at every step
    Piecewise,   ///< segments = STEP v w STEP v w …: (v, w) from STEP on
    Sinusoidal,  ///< v_k = v + amp_v·sin(2πk/period_v), w_k = w + amp_w·sin(2πk/period_w)
    Survey       ///< a line plan (survey_* keys, amm/sim/SurveyPlan.h) from the initial pose
};

/// [controls]: the commanded velocities u_k.
struct ControlsConfig
{
    ControlProfile profile = ControlProfile::Constant;
    double v = 3.0;    ///< constant / mean translational velocity [m/s] (thesis: 3 units/step)
    double w = 0.1;    ///< constant / mean rotational velocity [rad/s] (thesis: 0.1)
    struct Segment
    {
        int step = 1;
        double v = 0, w = 0;
    };
    std::vector<Segment> segments;  ///< piecewise only; first step must be 1, steps increasing
    double amp_v = 0, amp_w = 0;         ///< sinusoidal amplitudes [m/s, rad/s]
    double period_v = 100, period_w = 100;  ///< sinusoidal periods [steps], > 0
    SurveyPlan survey;                      ///< survey only (its v is `v`)
    /// survey only: the plan flown from the initial pose (set by readControls / setSurvey).
    std::shared_ptr<const SurveyPath> survey_path;

    /// Commanded (v, w) at step k (1-based); dt from the caller.
    motion::VelocityControl at(int k, double dt) const;
};

struct SimConfig
{
    /// Name of the INI the configuration came from, for messages.
    std::string source;

    // [simulation]
    int steps = 400;            ///< T, number of steps (moves + observations)
    double dt = 1.0;            ///< Δt [s] per step
    double world_size_x = 400;  ///< world extent [0, world_size_x] [m]
    double world_size_y = 400;  ///< world extent [0, world_size_y] [m]
    /// Landmark (beacon) positions x1 y1 x2 y2 … [m]; beacon IDs are 1, 2, …
    std::vector<double> landmarks{100, 100, 300, 100, 100, 300, 300, 300};
    InitialPose initial_pose = InitialPose::Fixed;
    double initial_x = 200, initial_y = 170;  ///< [m], fixed initial pose (reference prototype)
    /// Fixed initial heading [deg], kept as written so config.ini reproduces the
    /// run exactly; the simulator uses initial_yaw_deg·π/180 [rad].
    double initial_yaw_deg = 0;
    double range_std = 2.0;  ///< std of the range noise [m] (reference prototype: 2)
    /// What the robot observes of each landmark at every step: its range
    /// (CObservationBeaconRanges, the thesis) or its range and bearing
    /// (CObservationBearingRange, as MRPT's kf-slam demo).
    enum class Sensor
    {
        Ranges,
        RangeBearing
    } sensor = Sensor::Ranges;
    double bearing_std_deg = 2.0;  ///< std of the bearing noise [deg] (sensor = range_bearing)
    double max_range = 1e4;  ///< CObservationBeaconRanges::maxSensorDistance [m]
    uint64_t seed = 1;       ///< default seed; the command line may override it

    // [true_motion]
    /// model = velocity (the thesis world: true_motion) or odometry (the laser
    /// world: true_odometry).
    enum class TrueModel
    {
        Velocity,
        Odometry
    } true_model = TrueModel::Velocity;
    motion::VelocityNoise true_motion = defaultTrueMotion();
    motion::OdometryNoise true_odometry = defaultTrueOdometry();

    // [changes], sorted by (step, index)
    std::vector<Change> changes;

    // [controls]
    ControlsConfig controls;

    /// True motion defaults: every a_V*, a_W* = 0.05, a_G1 = 1e-4, no bias.
    static motion::VelocityNoise defaultTrueMotion();
    /// True odometry defaults (the laser world): σ_X = 5 % of the distance
    /// and 1 cm, σ_Y = 2 % and 1 cm, σ_P = 2°/m, 5 % of the turn and 0.5°
    /// (in variance form, no bias).
    static motion::OdometryNoise defaultTrueOdometry();
    /// The names of the true model's parameters (what `set` changes name).
    const motion::NoiseNames& trueNames() const;
    bool odometryTruth() const { return true_model == TrueModel::Odometry; }

    /// Reads [simulation], [true_motion], [changes], [controls] strictly
    /// (claims the sections; unknown keys are reported by ini.checkUnknown()).
    /// Throws InputError naming the file, section, key, value and expectation.
    void fromIni(config::IniReader& ini);
    void toIni(config::IniWriter& out) const;
    /// The parts of fromIni: [simulation], [changes] (needs steps), [controls] (needs steps).
    void readSimulation(config::IniReader& ini);
    void readChanges(config::IniReader& ini);
    void readControls(config::IniReader& ini);
    /// [controls] profile = survey: the survey_* keys (needs steps, dt and the initial pose).
    void readSurvey(config::IniReader& ini);
    /// Builds controls.survey_path from controls.survey and the initial pose.
    void setSurvey();
    /// Checks a configuration built in code (fromIni already checks everything
    /// it reads): steps, dt, landmarks, noise, change steps and names, segments.
    /// Throws InputError naming `source` and the offending field.
    void validate() const;

    /// Beacon positions as pairs.
    size_t numLandmarks() const { return landmarks.size() / 2; }
};

}  // namespace amm::sim
