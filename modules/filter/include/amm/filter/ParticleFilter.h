// Particle filter over any motion model and any set of sensor models
// (docs/filter-and-smoothers.md), with log-domain weights, ESS-triggered
// resampling and the per-step history that backward smoothing needs.
//
// Glossary
//   x_t^i, w_t^i   particle i at step t and its normalised filtering weight
//                  (after the observation at t, before resampling at t)
//   a_t^i          ancestor: x_t^i = f(x_{t−1}^{a_t^i}, u_t, noise)
//   ESS            1 / Σ (w_t^i)²; resample when ESS/N < β
//   q              the proposal: the motion model's, with the defensive
//                  mixture of [filter] proposal_* (motion/Proposal.h)
//
// A motion model M (motion/VelocityModel.h, motion/OdometryModel.h) provides
// M::Control, M::Noise and
//   M::sample(ParticleSet&, const Control&, const Noise&, const Proposal&, Rng&, double* logw)
//   M::proposalInflation(main, aux) → per-channel κ
// A sensor model is a filter::SensorModel (SensorModel.h).
//
// Threads ([filter] threads, ChunkPool.h): the particles are cut into fixed
// chunks of ChunkPool::kChunk; chunk c draws its motion noise from its own
// stream (Stream::FilterMotion, index c; chunk 0's is the stream the whole set
// drew from before chunking, so N <= kChunk draws as it did), the chunks run
// on the filter's threads; every sum over the particles (the predictive
// weights', the normalisation's, the estimate's, the ESS's, the systematic
// resampling's CDF) is taken within each chunk and then over the chunks in
// chunk order (one chunk: the serial sum); multinomial, residual and stratified
// resampling run on the calling thread in particle order: the outputs do not
// depend on the number of threads. A motion
// model without M::kConcurrentSampling = true (e.g. one that draws from MRPT's
// global generator) samples on the calling thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "amm/core/Random.h"
#include "amm/filter/FilterConfig.h"
#include "amm/filter/SensorModel.h"
#include "amm/motion/Proposal.h"

namespace amm::filter
{
/// Whether M::sample of disjoint particle ranges may run at once (M::kConcurrentSampling).
template <class M, class = void>
struct ConcurrentSampling : std::false_type
{
};
template <class M>
struct ConcurrentSampling<M, std::void_t<decltype(M::kConcurrentSampling)>> : std::bool_constant<M::kConcurrentSampling>
{
};

/// What the smoother needs of one step t (t = 0 is the initial set).
template <class Particles, class Control>
struct StepRecord
{
    Particles particles;             ///< x_t^i
    std::vector<double> logw;        ///< normalised log filtering weights log w_t^i
    std::vector<uint32_t> ancestors; ///< a_t^i into step t−1 (empty at t = 0)
    Control u{};                     ///< u_t (unused at t = 0)
    bool observed = false;           ///< some sensor model weighed step t (StepStats::observed)
};

/// Per-step summary of the filter.
struct StepStats
{
    motion::Pose2 estimate;      ///< weighted mean (circular mean for yaw)
    double ess = 0;              ///< before resampling
    double max_minus_mean_w = 0; ///< max_i w_i − 1/N (thesis fig. 4.6)
    bool resampled = false;
    /// Every particle had zero likelihood: the observation was skipped.
    bool observation_rejected = false;
    /// Some sensor model weighed the particles at this step (not rejected).
    bool observed = false;
    /// log p̂(y_t | y_1:t−1) = log Σ_i w_{t−1}^i (p/q)(x_t^i) g(y_t | x_t^i), this
    /// step's term of logEvidence() (0 when the observation was skipped).
    double log_predictive = 0;
};

/// The part of the filter that does not depend on the motion model: the
/// particles and their weights, the initial draw, weighting by sensor models,
/// normalisation, statistics and resampling.
class FilterCore
{
   public:
    FilterCore(FilterConfig cfg, uint64_t seed);

    const StepStats& lastStats() const { return stats_; }
    const FilterConfig& config() const { return cfg_; }
    const ParticleSet& particles() const { return particles_; }
    const std::vector<double>& logWeights() const { return logw_; }
    /// Ancestors of the current particles in the previous step's set (the
    /// identity when that step did not resample).
    const std::vector<uint32_t>& ancestors() const { return ancestors_; }
    size_t stepCount() const { return t_; }
    /// Estimate of log p(y_1:t | θ): Σ_t log Σ_i w_{t−1}^i p(y_t | x_t^i).
    double logEvidence() const { return log_evidence_; }
    /// Steps whose combined likelihood was zero at every particle (skipped).
    size_t rejectedObservations() const { return rejected_; }

   protected:
    /// Draws the initial particles (step 0).
    void drawInitial();
    /// Adds the sensors' log-likelihoods to the weights and normalises; the
    /// log-sum is this step's log predictive likelihood (added to the evidence).
    /// Needs pred_part_: the chunks' shares of Σ_i w_i·(p/q)_i, w_ the
    /// normalised weights before the motion step, p/q each particle's from it
    /// (Motion::sample's `ratio`; summed in the sampling pass).
    void weigh(const std::vector<SensorModel*>& sensors);
    /// Chunk c's share Σ_{i in [b, e)} w_i·(p/q)_i of the predictive weights' sum.
    void predictivePart(size_t c, size_t b, size_t e)
    {
        double s = 0;
        for (size_t i = b; i < e; ++i) s += w_[i] * ratio_[i];
        pred_part_[c] = s;
    }
    /// Statistics of the current weights, then resampling if ESS/N < β.
    void summariseAndResample();
    motion::Proposal proposal(const std::array<double, motion::kChannels>& inflation) const;

    FilterConfig cfg_;
    Rng init_rng_, resample_rng_;
    /// A generator alone on its cache line: chunks on different threads draw
    /// at once, and generators packed side by side would share lines and
    /// bounce them between the cores at every draw (measured: 2 threads no
    /// faster than 1 at N = 50 000 before this padding).
    struct alignas(64) PaddedRng
    {
        Rng rng;
    };
    /// Chunk c's motion stream (Stream::FilterMotion, index c).
    std::vector<PaddedRng> motion_rngs_;
    /// The threads; shared by copies of the filter (one forChunks at a time).
    std::shared_ptr<ChunkPool> pool_;
    ParticleSet particles_, scratch_;
    /// logw_: log weights; w_: the same normalised, linear (1/N after resampling);
    /// ratio_: p/q of this step's proposal per particle.
    std::vector<double> logw_, loglik_, w_, ratio_, pred_part_;
    std::vector<uint32_t> ancestors_;
    size_t t_ = 0;
    StepStats stats_;
    size_t rejected_ = 0;
    double log_evidence_ = 0;
};

template <class Motion>
class ParticleFilter : public FilterCore
{
   public:
    using Model = Motion;
    using Control = typename Motion::Control;
    using Noise = typename Motion::Noise;
    using Record = StepRecord<ParticleSet, Control>;

    /// Random streams (core/Random.h) of `seed`: FilterInit, FilterMotion, FilterResampling.
    ParticleFilter(FilterConfig cfg, Noise noise, uint64_t seed)
        : FilterCore(std::move(cfg), seed), noise_(std::move(noise))
    {
    }

    /// Draws the initial particles (step 0) and starts the history.
    void initialize()
    {
        drawInitial();
        history_.clear();
        history_offset_ = 0;
        if (cfg_.keep_history) history_.push_back({particles_, logw_, {}, {}});
    }

    /// One step: propagate with the current noise under the proposal, weight
    /// by the sensors' observations, record, resample if ESS/N < β.
    const StepStats& step(const Control& u, const std::vector<SensorModel*>& sensors = {})
    {
        if (particles_.size() == 0) initialize();
        ++t_;
        const auto q = proposal(Motion::proposalInflation(cfg_.proposal_inflation_vw, cfg_.proposal_inflation_g));
        const size_t N = particles_.size();
        ratio_.resize(N);
        pred_part_.assign(ChunkPool::chunks(N), 0.0);
        if constexpr (ConcurrentSampling<Motion>::value)
            pool_->forChunks(N, [&](size_t c, size_t b, size_t e) {
                Motion::sample(particles_, u, noise_, q, motion_rngs_[c].rng, logw_.data(), b, e, ratio_.data());
                predictivePart(c, b, e);
            });
        else
        {
            Motion::sample(particles_, u, noise_, q, motion_rngs_[0].rng, logw_.data(), 0, static_cast<size_t>(-1),
                           ratio_.data());
            pool_->forChunks(N, [&](size_t c, size_t b, size_t e) { predictivePart(c, b, e); });
        }
        weigh(sensors);
        if (cfg_.keep_history) history_.push_back({particles_, logw_, ancestors_, u, stats_.observed});
        summariseAndResample();
        return stats_;
    }

    void setNoise(const Noise& n) { noise_ = n; }
    const Noise& noise() const { return noise_; }

    /// History records 0..t (empty when keep_history is off).
    const std::vector<Record>& history() const { return history_; }
    /// Drops history records older than `keep_last` steps (sliding windows);
    /// indices of history() then start at firstHistoryStep().
    void trimHistory(size_t keep_last)
    {
        if (history_.size() <= keep_last) return;
        const size_t drop = history_.size() - keep_last;
        history_.erase(history_.begin(), history_.begin() + static_cast<long>(drop));
        history_offset_ += drop;
    }
    size_t firstHistoryStep() const { return history_offset_; }

   private:
    Noise noise_;
    std::vector<Record> history_;
    size_t history_offset_ = 0;
};

}  // namespace amm::filter
