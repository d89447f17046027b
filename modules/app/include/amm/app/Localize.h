// Running a particle filter over a dataset and turning the run into the
// outputs every app writes: trajectory.tum, steps.csv and the error figures of
// summary.json.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "amm/app/ProjectConfig.h"
#include "amm/data/Dataset.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/io/Tum.h"

namespace amm::app
{
/// One filter run: rows k = 1..T, one per dataset step.
struct RunTrace
{
    std::vector<double> t;                     ///< time of step k [s]
    std::vector<filter::StepStats> stats;      ///< after step k
    std::vector<motion::MotionParams> params;  ///< parameters the filter used at step k
    std::vector<std::string> param_names;      ///< columns of steps.csv
    double wall_seconds = 0;
    size_t rejected_observations = 0, unknown_beacon_measurements = 0;
};

/// The filter with fixed parameters `params` ("static" mode) — or, when
/// `per_step_params` is given, with parameters switched at every step
/// ("oracle" mode, the simulator's true parameters).
RunTrace runFilter(const ProjectConfig& cfg, const data::Dataset& ds, const io::BeaconMap& map, uint64_t seed,
                   const motion::MotionParams& params,
                   const std::vector<motion::MotionParams>* per_step_params = nullptr);

/// Truth at each step's time by linear interpolation of a trajectory (yaw along
/// the shorter arc); std::nullopt outside its time span (1 ms tolerance).
std::vector<std::optional<motion::Pose2>> alignTruth(const std::vector<io::TimedPose2>& truth,
                                                     const std::vector<double>& t);

struct ErrorFigures
{
    size_t steps_with_truth = 0;
    double rmse_xy = 0, mean_err_xy = 0, rmse_yaw = 0;
};
/// Errors over rows [from, to) that have truth.
ErrorFigures errorFigures(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth,
                          size_t from = 0, size_t to = SIZE_MAX);

/// steps.csv: step,true_x,true_y,true_yaw,est_x,est_y,est_yaw,err_xy,ess,<params…>
/// (truth fields empty where there is no truth).
std::string formatStepsCsv(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth);
/// trajectory.tum of the estimates.
std::string formatTrajectory(const RunTrace& run);

/// {"mrpt": "2.5.8", "amm": "0.1.0"}
nlohmann::json versionsJson();

}  // namespace amm::app
