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

/// Effective sample size 1 / Σ w_i² of normalised weights.
double effectiveSampleSize(const std::vector<double>& w);

/// Normalises log-weights in place into weights (max-shifted); returns
/// log Σ exp(logw) (−inf when every weight is −inf; then `w` is uniform).
double normaliseLogWeights(const std::vector<double>& logw, std::vector<double>& w);

}  // namespace amm::filter
