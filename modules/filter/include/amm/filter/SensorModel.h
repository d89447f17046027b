// The filter's contract with a sensor model (docs/filter-and-smoothers.md#sensor-models):
// the log-likelihood of this step's observation for every particle, added into
// a per-particle array. The filter knows nothing of observation types: the
// caller hands each sensor model its observation before the step, and passes
// the models to ParticleFilter::step.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "amm/filter/ChunkPool.h"
#include "amm/motion/Pose2.h"

namespace amm::filter
{
using ParticleSet = motion::PoseArray;

/// What a sensor model sees of the particle system at step t.
struct ParticleView
{
    const ParticleSet& particles;             ///< the predicted particles x_t^i
    const std::vector<double>& logw;          ///< their normalised log-weights before this observation
    const std::vector<uint32_t>& ancestors;   ///< x_t^i came from particle ancestors[i] of step t−1's set
    size_t step;                              ///< t
    /// The filter's threads ([filter] threads); null: one thread.
    ChunkPool* pool = nullptr;

    /// Calls fn(chunk, begin, end) for every chunk of the particles
    /// (ChunkPool's fixed partition), on the filter's threads. A sensor model
    /// whose per-particle work is safe to run at once on disjoint ranges may
    /// use it; a reduction over particles (e.g. the best term) is then kept
    /// per chunk and combined in chunk order, so results never depend on the
    /// number of threads.
    template <class F>
    void forChunks(F&& fn) const
    {
        if (pool)
            pool->forChunks(particles.size(), fn);
        else
            for (size_t c = 0, n = particles.size(); c < ChunkPool::chunks(n); ++c)
                fn(c, c * ChunkPool::kChunk, std::min(n, (c + 1) * ChunkPool::kChunk));
    }
};

class SensorModel
{
   public:
    virtual ~SensorModel() = default;
    /// Adds log p(y_t | x_t^i) of the observation this model holds for step t
    /// to loglik[i], i < N. Returns false if it had nothing to weigh with
    /// (no observation, or none it could use). A term may be −∞ (the particle
    /// cannot explain the observation) but never NaN.
    virtual bool addLogLikelihood(const ParticleView& view, double* loglik) = 0;
};

}  // namespace amm::filter
