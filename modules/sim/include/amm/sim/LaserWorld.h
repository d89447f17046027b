// The laser world (docs/laser.md): a wheeled robot on a known occupancy grid,
// driven along a loop of waypoints by its odometry, scanned with MRPT's own
// COccupancyGridMap2D::laserScanSimulator; the odometry noise is known and
// changes mid-mission as in the thesis cases ([true_motion] model = odometry,
// [changes]).
//
// Step k (k = 1..T), from the true pose x_{k−1}:
//   1. the controller, which steers from the true pose (the simulator's
//      business, not the estimator's), heads for the current waypoint:
//        e = wrap(atan2(w − x) − θ),  Δφ = clamp(e, ±ω_max·Δt),
//        d = v·Δt·max(0, cos e)
//      and the odometry reads the chord of that arc, δ_k = (d·cos(Δφ/2), d·sin(Δφ/2), Δφ);
//   2. the robot moves by the true increment δ'_k = δ_k + b + ε, ε_c ~ N(0, s_c(δ_k))
//      (motion::OdometryModel::sampleIncrement, the Simulation stream): x_k = x_{k−1} ⊕ δ'_k;
//   3. the scanner (its pose on the robot from [laser]) measures the grid from
//      x_k by ray tracing, plus N(0, σ_r²) range noise on every valid ray
//      from the LaserSimulation stream, clipped to [0, max_range]. MRPT's own
//      noise options are left at 0: every random number is ours.
// The next waypoint is taken when the truth comes within waypoint_radius_m.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amm/maps/MetricMap.h"
#include "amm/sim/SimConfig.h"
#include "amm/sim/Simulator.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config
namespace amm::io
{
class OutputDir;
}

namespace amm::sim
{
/// [laser]: the laser world.
struct LaserWorldConfig
{
    static constexpr const char* kSection = "laser";
    /// The grid the scans are drawn on, loaded with the configuration's
    /// [MetricMap] and [metric_map] (e.g. an image: image_resolution_m,
    /// image_origin_px); relative to the configuration's folder. Required.
    std::string map_file;
    /// The route: x1 y1 x2 y2 … [m] in the map frame, driven in a loop from
    /// the first point (the start, heading for the second). At least 2 points.
    std::vector<double> waypoints;
    double speed_mps = 0.5;             ///< v, forward speed [m/s]
    double max_turn_rate_deg_s = 45;    ///< ω_max [deg/s]
    double waypoint_radius_m = 0.5;     ///< next waypoint within this distance [m]
    // The scanner.
    std::string sensor_label = "LASER";  ///< CObservation2DRangeScan::sensorLabel
    int rays = 271;                      ///< rays per scan
    double aperture_deg = 270;           ///< field of view [deg], centred ahead
    double max_range_m = 30;             ///< rays beyond it are invalid [m]
    double range_std_m = 0.02;           ///< σ_r, Gaussian range noise [m] (a [changes] range_std changes it)
    double sensor_x_m = 0.2, sensor_y_m = 0, sensor_z_m = 0.3;  ///< scanner on the robot [m]
    double sensor_yaw_deg = 0;                                 ///< [deg]
    int decimation = 1;                  ///< laserScanSimulator: only rays 0, D, 2D, … are traced
    /// laserScanSimulator threshold: a cell whose occupancy (1 − its free
    /// probability) exceeds it stops a ray (0.6: walls do, unknown cells do not).
    double occupancy_threshold = 0.6;
    /// The noise recorded in each CActionRobotMovement2D of the rawlog (what
    /// pf-localization samples): mrpt_default (TMotionModelOptions{}) or
    /// true_initial (MRPT's mmGaussian fitted to the initial true noise).
    enum class Recorded
    {
        MrptDefault,
        TrueInitial
    } recorded_noise = Recorded::MrptDefault;

    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where = "LaserWorldConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// What the laser world did, for summaries.
struct LaserSimStats
{
    size_t scans = 0, rays = 0, valid_rays = 0;
    size_t laps = 0;          ///< completed loops of the route
    size_t off_free = 0;      ///< steps whose true pose is not on a free cell (a warning)
};

/// Simulates the laser world on `map` (its first grid). Uses [simulation]
/// steps, dt and seed, [true_motion] (model = odometry), [changes] (set on
/// the odometry names, range_std). The result holds the dataset (odometry
/// actions and scans, as loadRawlog reads them back), the truth x_0..x_T,
/// the true odometry noise and range std per step. Throws InputError.
SimResult simulateLaser(const SimConfig& sim, const LaserWorldConfig& laser, std::shared_ptr<const maps::MetricMap> map,
                        uint64_t seed, LaserSimStats* stats = nullptr);

/// Writes into `out` (staged): simulation.rawlog (per step a
/// CActionCollection{CActionRobotMovement2D} then a
/// CSensoryFrame{CObservation2DRangeScan}), ground_truth.tum (x_0..x_T),
/// map.gridmap.gz (the grid, MRPT's format) and true_params.csv (row k: the
/// odometry noise a_Xt … b_P and range_std in effect for step k).
void writeLaserOutputs(const SimConfig& sim, const SimResult& result, const maps::MetricMap& map, io::OutputDir& out);

/// "step,a_Xt,…,b_P,range_std"
std::string laserTrueParamsCsvHeader();
std::string formatLaserTrueParamsCsv(const SimResult& result);

}  // namespace amm::sim
