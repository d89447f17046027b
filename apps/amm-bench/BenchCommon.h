// What the benchmarks of amm-bench share: MRPT's stock particle filter as both
// comparisons run it, and the per-particle-step counter.
#pragma once

#include <benchmark/benchmark.h>

#include <mrpt/bayes/CParticleFilter.h>

#include <cstdint>

namespace amm::bench
{
/// CParticleFilter with pfStandardProposal (the bootstrap), systematic
/// resampling at ESS/N < 0.5, no adaptive sample size, quiet.
inline mrpt::bayes::CParticleFilter mrptStandardFilter()
{
    mrpt::bayes::CParticleFilter pf;
    pf.m_options.PF_algorithm = mrpt::bayes::CParticleFilter::pfStandardProposal;
    pf.m_options.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
    pf.m_options.BETA = 0.5;
    pf.m_options.adaptiveSampleSize = false;
    pf.setMinLoggingLevel(mrpt::system::LVL_ERROR);
    return pf;
}

/// Counter ns_per_particle_step = time / (iterations · N · steps) (CPU time,
/// or wall-clock time for a benchmark with UseRealTime), printed with an SI
/// prefix ("150ns"); also N and steps.
inline void setParticleStepCounters(benchmark::State& st, int64_t N, int64_t steps)
{
    const double particle_steps = static_cast<double>(st.iterations()) * static_cast<double>(N * steps);
    st.counters["ns_per_particle_step"] =
        benchmark::Counter(particle_steps, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    st.counters["N"] = static_cast<double>(N);
    st.counters["steps"] = static_cast<double>(steps);
}
}  // namespace amm::bench
