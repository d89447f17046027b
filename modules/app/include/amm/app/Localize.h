// Running a particle filter over a dataset and turning the run into the
// outputs every app writes: trajectory.tum, steps.csv and the error figures of
// summary.json.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "amm/app/Progress.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/RawlogRun.h"
#include "amm/data/Dataset.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/io/Tum.h"
#include "amm/motion/NoiseTable.h"
#include "amm/sonar/AssociationAudit.h"

namespace amm::io
{
class OutputDir;
}

namespace amm::app
{
/// One filter run: rows k = 1..T, one per dataset step.
struct RunTrace
{
    std::vector<double> t;                     ///< time of step k [s]
    std::vector<filter::StepStats> stats;      ///< after step k
    /// The noise the filter used at step k (empty for a model without a noise
    /// table: MRPT's sampler) and the model's names for it.
    std::vector<motion::NoiseTable> params;
    motion::NoiseNames names{"?", {{"?", "?", "?"}}, {{"?", "?", "?"}}, {{"?", "?"}}};
    std::vector<std::string> param_names;      ///< the parameters in use: columns of steps.csv
    double wall_seconds = 0;
    double log_evidence = 0;
    size_t em_updates = 0, em_failed_updates = 0;
    size_t em_uninformed_updates = 0;  ///< skipped by [em] min_observed_steps
    /// Steps at which [em] change_detection raised an alarm.
    std::vector<size_t> em_change_alarms;
    /// For each alarm, what it blamed: a motion channel ("V", "W", "G"; "X", "Y",
    /// "P") or a learned sensor std ("range", "bearing").
    std::vector<std::string> em_change_alarm_channels;
    size_t rejected_observations = 0, unknown_beacon_measurements = 0;
    /// With [sonar_landmarks]: keypoints seen, keypoints associated with a
    /// stored landmark, landmarks in the map at the end.
    size_t sonar_keypoints = 0, sonar_matched = 0, sonar_landmarks = 0;
    size_t sonar_pairs_same_side = 0, sonar_pairs_opposite_side = 0;  ///< keypoint-landmark pairs in the gate
    size_t sonar_revisit_windows = 0, sonar_revisit_fits = 0;  ///< [sonar_landmarks] revisit_fits
    size_t sonar_revisit_attempts = 0, sonar_revisit_rejected_side = 0;
    /// The revisit fits that weighed: (step, earlier step, inliers).
    std::vector<std::array<size_t, 3>> sonar_revisit_log;
    /// The landmark map at the end (weighted means over the particles).
    std::vector<sonar::Landmark> sonar_map;
    /// With a true track (runFilter's `truth`): the association audit per
    /// step, element k − 1 for step k (empty otherwise), and its tolerance [m].
    std::vector<sonar::AuditCounts> sonar_audit;
    double sonar_audit_tolerance_m = 0;
    /// With [MetricMap]: observations MRPT's maps weighed with.
    size_t map_observations = 0;
    /// With [em] learn_range_noise (adaptive mode): the range std [m] the filter
    /// weighed step k with (empty otherwise).
    std::vector<double> range_std;
    /// With [em] learn_bearing_noise: the same for the bearing std [deg].
    std::vector<double> bearing_std;
};

enum class Mode
{
    Static,    ///< the initial parameters ([motion]) forever
    Adaptive,  ///< online EM ([em], [smoother], [em_mstep]) feeds the filter
    Oracle     ///< the simulator's true, changing parameters
};
const char* modeName(Mode m);
Mode parseMode(const std::string& s);  ///< throws InputError

/// Runs the filter with motion model `Motion` over `ds` in `mode`, starting
/// from `noise`. Oracle mode needs `true_params` (one per step). The sensors
/// are those of StepSensors (beacons and MRPT's maps of `maps`; with [sonar_landmarks] the
/// side-scan landmark map, `features` shared by the runs over one dataset so
/// SIFT runs once per block). Instantiated for motion::VelocityModel,
/// motion::OdometryModel and app::MrptOdometryModel (static mode only).
/// `progress` (optional) advances by one per step. With `truth` (optional, the
/// true track) and [sonar_landmarks] the run audits the map's associations
/// (sonar::AssociationAudit, RunTrace::sonar_audit).
template <class Motion>
RunTrace runFilter(const ProjectConfig& cfg, const data::Dataset& ds, const RunMaps& maps, uint64_t seed,
                   Mode mode, const typename Motion::Noise& noise,
                   const std::vector<typename Motion::Noise>* true_params = nullptr,
                   std::shared_ptr<sonar::FeatureCache> features = {}, Progress* progress = nullptr,
                   const sonar::TrueTrack* truth = nullptr);

/// Calls f(noise) with the configured model's noise ([motion] model): the
/// one place an app turns the configuration into a motion-model type, via
/// motion::ModelOf<decltype(noise)>.
template <class F>
decltype(auto) withMotionModel(const motion::MotionConfig& m, F&& f)
{
    return std::visit(std::forward<F>(f), m.noise);
}

/// amm-localize's work: the filter in `mode` over the run's rawlog with the
/// configured motion model; stages trajectory.tum, steps.csv, config.ini and
/// summary.json in `out` (the caller commits) and returns the summary. Oracle
/// mode reads `true_params_file` (default: true_params.csv beside the rawlog).
/// With `plots`, also trajectory.png (truth, estimate, dead reckoning, beacons)
/// and, with ground truth, error.png.
nlohmann::json localize(const RawlogRun& in, Mode mode, const std::string& true_params_file, io::OutputDir& out,
                        bool plots = true);

/// The dataset's motion inputs integrated without noise, from `start` at step 0
/// (velocity commands along their arcs, odometry increments composed; a step
/// without motion input stays): rows k = 0..T−1, for figures.
RunTrace deadReckoning(const data::Dataset& ds, const motion::Pose2& start);

/// trajectory.png (and error.png when the run has truth) of a run whose steps.csv
/// is staged in `out`; `dead_reckoning` from deadReckoning().
void plotRun(const RawlogRun& in, const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth,
             const std::string& title, io::OutputDir& out);

/// Reads true_params.csv as amm-simulate writes it (one row per step); the
/// simulated drift becomes the biases b_V, b_W at each step's control.
std::vector<motion::VelocityNoise> readTrueParams(const std::string& path, const data::Dataset& ds);
/// Reads the laser world's true_params.csv (columns a_Xt … b_P, one row per step).
std::vector<motion::OdometryNoise> readTrueOdometryParams(const std::string& path);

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
/// With `weights`, a last column max_minus_mean_w (thesis fig. 4.6) is added.
std::string formatStepsCsv(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth,
                           bool weights = false);
/// trajectory.tum of the estimates.
std::string formatTrajectory(const RunTrace& run);

/// {"mrpt": "2.5.8", "amm": "0.1.0"}
nlohmann::json versionsJson();

/// summary.json of amm-simulate for the laser world: sim::summaryJson plus
/// "laser" {scans, rays, valid_rays, laps, off_free_steps, map, recorded_noise}.
nlohmann::json laserSimSummary(const ProjectConfig& project, const sim::SimConfig& cfg, const sim::SimResult& r,
                               const sim::LaserSimStats& st, const maps::MetricMap& map, double wall_seconds);

/// landmarks.csv: x,y,var,created_step,observations of a run's side-scan landmark map.
std::string formatLandmarksCsv(const RunTrace& run);
/// revisits.csv: step,earlier_step,inliers of the revisit fits that weighed the particles.
std::string formatRevisitsCsv(const RunTrace& run);
/// associations.csv: step,keypoints,right,wrong,soft_right,soft_wrong,missed_descriptor,
/// missed_gate,unseen,missed_gate_sigma_only: the association audit of a run with a true
/// track (sonar::AssociationAudit), one row per step.
std::string formatAssociationsCsv(const RunTrace& run);
/// summary.json's "sonar" of a run with [sonar_landmarks]: {keypoints, matched, landmarks,
/// pairs {same_side, opposite_side}, revisit {…}}, and with a true track
/// associations {tolerance_m, keypoints, right, wrong, soft_right, soft_wrong,
/// missed_descriptor, missed_gate, missed_gate_sigma_only, unseen}.
nlohmann::json sonarJson(const RunTrace& run);
/// summary.json's "sonar" of a simulated mission: {blocks, pings, noise_lines, seabed_features}.
nlohmann::json sonarJson(const sonar::SonarSimStats& st);

}  // namespace amm::app
