// Expectation–Maximisation of the motion-noise parameters (docs/em.md).
//
//   E-step: backward simulation of M trajectories from the particle filter's
//           history (filter::backwardSmooth, density under the current θ)
//   M-step: em::MStep on the branch-weighted motion errors of those trajectories
//
// Two ways to run it:
//   OnlineEm — during a run, every `every` steps: backward-simulate M
//              trajectories over the last `lag` steps (fixed-lag smoothing);
//              the transitions that have become `lag` steps old are committed
//              to a sliding window holding the last `window` steps; then
//              `iterations` M-steps over the window plus the newest, not yet
//              committed steps (branch weights recomputed under the current θ;
//              with iterations > 1 the lag is re-smoothed under the new θ),
//              warm-started from the current θ. The filter
//              continues with the new θ. History, lag and window are bounded,
//              so the cost per step does not grow with the mission's length.
//              Statistics committed earlier were smoothed under the θ of their
//              time, as in online EM by stochastic approximation; every
//              `resmooth_every` steps the whole window is re-smoothed under the
//              current θ (a full EM iteration on the window).
//   batchEm  — over a whole dataset: filter with θ, smooth the whole history,
//              M-step, repeat until the filter's log-evidence stops improving.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "amm/em/MStep.h"
#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/ParticleFilter.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::em
{
/// [em]
struct EmConfig
{
    static constexpr const char* kSection = "em";

    /// Online: run an update every `every` filter steps (thesis: every step).
    size_t every = 1;
    /// Online: length L of the sliding window of committed steps the M-step uses.
    size_t window = 60;
    /// Online: smoothing lag [steps]: a transition is committed once `lag`
    /// later observations have been smoothed into it.
    size_t lag = 10;
    /// Online: EM iterations per update (each re-smooths the lag under the new θ).
    size_t iterations = 1;
    /// Online: every this many steps the whole window is re-smoothed under the
    /// current θ and replaces the committed statistics (a full EM iteration on
    /// the window; 0 = never). Between these, statistics committed under older
    /// θ slow the approach to a new noise level down.
    size_t resmooth_every = 3;
    /// Batch: over-relaxation ω of each EM iteration in log space,
    /// log a ← log a + ω·(log M(a) − log a) (ω = 1: plain EM). EM is slow here
    /// (docs/em.md#why-em-is-slow-here: much of the information on the motion noise is missing);
    /// ω > 1 extrapolates along the EM direction.
    double overrelax = 1.0;
    /// Online: first step whose transitions are committed (lets the filter
    /// converge from a uniform start before its history is trusted).
    size_t start_step = 20;
    /// Online: committed steps needed before the first M-step.
    size_t min_steps = 10;

    /// Batch: maximum EM iterations and the stopping rule on the per-step
    /// log-evidence change.
    size_t batch_iterations = 15;
    double batch_tolerance = 1e-3;
    /// Batch: steps at the start of the mission left out of the M-step.
    size_t batch_burn_in = 20;

    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
};

/// One online update, for traces and reports.
struct UpdateReport
{
    size_t step = 0;                   ///< filter step after which it ran
    size_t lag_t0 = 0, lag_t1 = 0;     ///< smoothed steps
    size_t window_first = 0;           ///< oldest committed step in the window
    size_t transitions = 0;            ///< samples the M-step used
    MStepResult mstep;
};

class OnlineEm
{
   public:
    OnlineEm(EmConfig cfg, filter::BackwardSmootherConfig smoother, MStepOptions mstep, uint64_t seed);

    /// Call after every ParticleFilter::step; may change pf's parameters.
    /// Returns true if an update ran.
    bool afterStep(filter::ParticleFilter& pf);

    const EmConfig& config() const { return cfg_; }
    const std::vector<UpdateReport>& reports() const { return reports_; }
    size_t updates() const { return updates_; }
    /// Updates skipped because the smoother found no trajectory (counted warnings).
    size_t failedUpdates() const { return failed_; }

   private:
    /// Committed transitions of one step (one per trajectory).
    struct StepSamples
    {
        size_t step = 0;  ///< the move into x_step
        std::vector<TransitionSample> samples;
    };
    /// Smooths [t0, t1] under θ; false (counted warning) if the smoother fails.
    bool smoothLag(const filter::ParticleFilter& pf, size_t t0, size_t t1, const motion::MotionParams& theta,
                   filter::SmootherResult& out);
    /// Commits the transitions of steps (committed_upto_, upto] from `sm`.
    void commit(const filter::SmootherResult& sm, size_t upto, motion::MotionModel model);
    MStepData windowData(const motion::MotionParams& theta, const filter::SmootherResult* lag) const;

    EmConfig cfg_;
    filter::BackwardSmootherConfig smoother_;
    MStep mstep_;
    mrpt::random::CRandomGenerator rng_;
    std::deque<StepSamples> window_;
    size_t committed_upto_ = 0;  ///< last committed step
    std::vector<UpdateReport> reports_;  ///< last few only
    size_t updates_ = 0, failed_ = 0;
};

/// Over-relaxed EM update from `prev` toward the M-step result `next` (see EmConfig::overrelax).
motion::MotionParams overRelax(const motion::MotionParams& prev, const motion::MotionParams& next, double omega,
                               double a_min);

/// Adds the smoothed trajectories of `sm` (skipping the first `skip`
/// transitions) to `data` under parameters `p`.
void addSmoothed(const filter::SmootherResult& sm, const motion::MotionParams& p, size_t skip, MStepData& data);

/// Per-iteration record of batch EM.
struct BatchIteration
{
    motion::MotionParams params;  ///< θ used in this iteration's E-step
    double log_evidence = 0;      ///< filter's log p̂(y_1:T | θ)
    double mstep_objective = 0;   ///< complete-data log-likelihood at the new θ
    double rmse_xy = -1;          ///< of the filter with θ, when truth is known
};

struct BatchResult
{
    motion::MotionParams params;  ///< final estimate
    MStepResult last_mstep;
    std::vector<BatchIteration> trace;
    bool converged = false;
};

/// Batch EM over a dataset. `onIteration` (optional) is called after each
/// filter pass with the pass's stats, e.g. to compute errors against truth.
BatchResult batchEm(const data::Dataset& ds, const io::BeaconMap& map, const filter::FilterConfig& fcfg,
                    const motion::MotionParams& initial, const EmConfig& cfg,
                    const filter::BackwardSmootherConfig& smoother, const MStepOptions& mstep, uint64_t seed,
                    const std::function<double(const std::vector<filter::StepStats>&)>& rmseOfRun = {});

}  // namespace amm::em
