// Resampling schemes as pure functions from normalised weights to ancestor
// indices (as in the `particles` library's resampling.py). Every scheme is
// unbiased: E[number of copies of i] = M·w_i.
//
// References: Douc, Cappé & Moulines (2005) "Comparison of resampling schemes
// for particle filtering"; Kitagawa (1996) for systematic resampling.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "amm/core/Random.h"

namespace amm::filter
{
enum class Resampling
{
    Multinomial,
    Residual,
    Stratified,
    Systematic
};

/// INI / output name of a scheme ("systematic", …) and its inverse.
const char* resamplingName(Resampling r);

/// Draws M ancestors (sorted ascending) from normalised weights `w` (Σw = 1).
std::vector<uint32_t> resample(Resampling scheme, const std::vector<double>& w, size_t M,
                               Rng& rng);

class ChunkPool;

/// Systematic resampling of M = w.size() ancestors with offset u0 ∈ [0, 1)
/// (uniforms (m + u0)/M), chunk by chunk of ChunkPool's fixed partition of the
/// particles, on the pool's threads: chunk c inverts the uniforms that fall in
/// its share of the CDF, from the sum of the chunks before it (summed in chunk
/// order). One chunk: resample(Systematic) with that u0 exactly. More chunks:
/// the same ancestors up to the rounding of the cumulative sums, identical for
/// every thread count. `a` is resized to M.
void systematicInChunks(const std::vector<double>& w, double u0, ChunkPool& pool, std::vector<uint32_t>& a);

/// Effective sample size 1 / Σ w_i² of normalised weights.
double effectiveSampleSize(const std::vector<double>& w);

/// Normalises log-weights in place into weights (max-shifted); returns
/// log Σ exp(logw) (−inf when every weight is −inf; then `w` is uniform).
double normaliseLogWeights(const std::vector<double>& logw, std::vector<double>& w);

}  // namespace amm::filter
