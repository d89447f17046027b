// The thesis's simulated world (§4.1): a robot driven by velocity commands,
// moving with the true motion model (motion::VelocityModel::sampleVelocities),
// observing the range (and with [simulation] sensor = range_bearing, the
// bearing) to every beacon at every step with Gaussian noise, under
// a schedule of changes of the motion noise, drift and sensor noise (§4.2).
//
// Determinism: everything is drawn from the Simulation stream of `seed`
// (core/Random.h: independent of the filter's streams of the same seed), in a
// fixed order (initial pose, then per step: motion, then per beacon its range
// and, with bearings, its bearing) — the same seed
// gives the same SimResult and byte-identical files.
//
// Timestamps: step k is at t = k·Δt [s], written as mrpt::Clock::fromDouble(k·Δt).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/io/BeaconMap.h"
#include "amm/motion/VelocityModel.h"
#include "amm/sim/SimConfig.h"

namespace amm::io
{
class OutputDir;
}

namespace amm::sim
{
struct SimResult
{
    uint64_t seed = 0;
    /// Dataset with steps k = 1..T (index k−1): u_k and the ranges at x_k.
    data::Dataset dataset;
    /// True poses x_0..x_T (index k).
    std::vector<motion::Pose2> truth;
    /// True motion parameters in effect for step k = 1..T (index k−1).
    std::vector<motion::VelocityNoise> true_params;
    /// Drift in effect for step k (index k−1).
    std::vector<Drift> true_drift;
    /// Range noise std in effect for step k (index k−1) [m].
    std::vector<double> true_range_std;
    /// Bearing noise std in effect for step k (index k−1) [deg] (sensor = range_bearing).
    std::vector<double> true_bearing_std;
    /// The actual (V, W, Γ) the robot moved with at step k (index k−1).
    std::vector<motion::Velocities> true_velocities;
    /// The laser world: the true odometry noise in effect for step k (index k−1).
    std::vector<motion::OdometryNoise> true_odometry;
    /// The beacons (IDs 1..n, z = 0).
    io::BeaconMap map;
};

/// Runs the simulation. Throws InputError if the config is invalid.
SimResult simulate(const SimConfig& cfg, uint64_t seed);

/// Writes into `out` (staged, committed by the caller):
///   simulation.rawlog  per step a CActionCollection{CActionVelocity} then a
///                      CSensoryFrame{the step's other observations (side-scan
///                      blocks), CObservationBeaconRanges "BEACON_RANGES"}; the
///                      range observation is left out of a step that has other
///                      observations and no ranges; with sensor =
///                      range_bearing a CObservationBearingRange "LANDMARKS"
///                      (sensor at the robot's origin, stated stds) instead
///   ground_truth.tum   x_0..x_T, t = k·Δt
///   map.ini            the beacons, [MetricMap_landmarksMap_00_creationOpts]
///   true_params.csv    row k: parameters in effect for the move into x_k and
///                      the observation at x_k (header: trueParamsCsvHeader())
void writeOutputs(const SimConfig& cfg, const SimResult& result, io::OutputDir& out);

/// "step,a_Vv,…,b_G,drift_add_V,drift_add_W,drift_mul_V,drift_mul_W,range_std,bearing_std"
/// (bearing_std [deg] only with sensor = range_bearing)
std::string trueParamsCsvHeader(bool bearings = false);
/// The text of true_params.csv.
std::string formatTrueParamsCsv(const SimResult& result);

}  // namespace amm::sim
