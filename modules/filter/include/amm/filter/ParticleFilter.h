// Bootstrap particle filter over the velocity or odometry motion model (docs/filter-and-smoothers.md),
// with log-domain weights, ESS-triggered resampling and the per-step history
// that backward smoothing needs.
//
// Glossary
//   x_t^i, w_t^i   particle i at step t and its normalised filtering weight
//                  (after the observation at t, before resampling at t)
//   a_t^i          ancestor: x_t^i = f(x_{t−1}^{a_t^i}, u_t, noise)
//   ESS            1 / Σ (w_t^i)²; resample when ESS/N < β
#pragma once

#include <mrpt/random/RandomGenerators.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/filter/FastRandom.h"
#include "amm/filter/FilterConfig.h"
#include "amm/io/BeaconMap.h"
#include "amm/motion/MotionParams.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

namespace amm::filter
{
/// Particles as structure of arrays.
struct ParticleSet
{
    std::vector<double> x, y, yaw;
    size_t size() const { return x.size(); }
    void resize(size_t n)
    {
        x.resize(n);
        y.resize(n);
        yaw.resize(n);
    }
    motion::Pose2 pose(size_t i) const { return {x[i], y[i], yaw[i]}; }
};

/// What the smoother needs of one step t (t = 0 is the initial set).
struct StepRecord
{
    ParticleSet particles;           ///< x_t^i
    std::vector<double> logw;        ///< normalised log filtering weights log w_t^i
    std::vector<uint32_t> ancestors; ///< a_t^i into step t−1 (empty at t = 0)
    motion::Control u;               ///< u_t (unused at t = 0)
};

/// Per-step summary of the filter.
struct StepStats
{
    motion::Pose2 estimate;     ///< weighted mean (circular mean for yaw)
    double ess = 0;             ///< before resampling
    double max_minus_mean_w = 0;///< max_i w_i − 1/N (thesis fig. 4.6)
    bool resampled = false;
    /// A measurement was skipped: every particle had zero likelihood, or a
    /// measurement was > 1000 σ from every particle (an outlier)
    bool observation_rejected = false;
};

class ParticleFilter
{
   public:
    ParticleFilter(FilterConfig cfg, io::BeaconMap map, motion::MotionParams params, uint64_t seed);

    /// Draws the initial particles (step 0).
    void initialize();
    /// One step: propagate with the current parameters, weight by the
    /// observations, record, resample if ESS/N < β.
    const StepStats& step(const data::Step& s);

    void setParams(const motion::MotionParams& p) { params_ = p; }

    /// Extra observation model (e.g. sonar dynamic landmarks): called after the
    /// prediction of every step with the step, the predicted particles and the
    /// log-likelihood vector to add to; returns true if it applied anything.
    using ExtraLikelihood =
        std::function<bool(const data::Step&, const ParticleSet&, std::vector<double>& loglik)>;
    void setExtraLikelihood(ExtraLikelihood f) { extra_ = std::move(f); }
    /// Replaces the motion model's propagation (e.g. MRPT's own odometry
    /// sampler for a baseline): called with the step and the particles to move
    /// in place. Weights are left as they are (a bootstrap proposal).
    using Propagator = std::function<void(const data::Step&, ParticleSet&)>;
    void setPropagator(Propagator f) { propagator_ = std::move(f); }
    /// The current weighted-mean estimate (what the last step reported).
    const StepStats& lastStats() const { return stats_; }
    const motion::MotionParams& params() const { return params_; }
    const FilterConfig& config() const { return cfg_; }

    const ParticleSet& particles() const { return particles_; }
    const std::vector<double>& logWeights() const { return logw_; }
    /// Ancestors of the current particles in the previous step's set (the
    /// identity when that step did not resample). Inside a step's extra
    /// likelihood: those of the predicted particles (sonar landmarks keep a
    /// map per particle and re-index it with them).
    const std::vector<uint32_t>& ancestors() const { return ancestors_; }
    /// History records 0..t (empty when keep_history is off).
    const std::vector<StepRecord>& history() const { return history_; }
    /// Drops history records older than `keep_last` steps (sliding windows);
    /// indices of history() then start at firstHistoryStep().
    void trimHistory(size_t keep_last);
    size_t firstHistoryStep() const { return history_offset_; }
    size_t stepCount() const { return t_; }

    /// Estimate of log p(y_1:t | θ): Σ_t log Σ_i w_{t−1}^i p(y_t | x_t^i).
    double logEvidence() const { return log_evidence_; }
    /// Observations skipped because no particle could explain them: outlier
    /// measurements (each counts) and steps whose combined likelihood was zero
    /// at every particle.
    size_t rejectedObservations() const { return rejected_; }
    /// Range measurements to beacons missing from the map.
    size_t unknownBeaconMeasurements() const { return unknown_beacons_; }

    mrpt::random::CRandomGenerator& rng() { return rng_; }

   private:
    /// Moves every particle with the motion model of params_ (velocity or odometry).
    void propagate(const motion::Control& u);
    /// The shared loop: noise (mean m_c, std sd_c) in three channels through
    /// the defensive mixture proposal, then move(x, cos θ, sin θ, n0, n1, n2).
    template <class Move>
    void propagateWith(const double (&m)[3], const double (&sd)[3], double kvw, double kg, Move move);
    /// Adds the observations' log-likelihoods to loglik_; false if none applied.
    bool observationLogLik(const data::Step& s);
    void computeStats();

    FilterConfig cfg_;
    io::BeaconMap map_;
    motion::MotionParams params_;
    mrpt::random::CRandomGenerator rng_;  ///< initial draws and resampling
    FastRandom noise_;                    ///< motion noise of the propagation

    ParticleSet particles_, scratch_;
    std::vector<double> cyaw_, syaw_, scratch_c_, scratch_s_;  ///< cos/sin of particles_.yaw
    void updateTrig();
    std::vector<double> logw_, loglik_, w_, term_;
    std::vector<uint32_t> ancestors_;  // of the current particles, into the previous record
    std::vector<StepRecord> history_;
    size_t history_offset_ = 0;
    size_t t_ = 0;
    StepStats stats_;
    ExtraLikelihood extra_;
    Propagator propagator_;
    size_t rejected_ = 0, unknown_beacons_ = 0;
    double log_evidence_ = 0;
};

}  // namespace amm::filter
