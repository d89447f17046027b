// The summary statistics every report of the apps uses (amm-experiment's
// summary.json, amm-sweep's sweep.csv/json): median and quartiles, the
// quartiles by linear interpolation (numpy's default), so the figures agree
// with the project's Python cross-checks.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace amm::app
{
/// Median; NaN for no values.
inline double median(std::vector<double> v)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Quantile q ∈ [0, 1] by linear interpolation between order statistics; NaN for no values.
inline double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const double pos = q * static_cast<double>(v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const double f = pos - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

/// {"median", "q25", "q75"} of v.
inline nlohmann::json stat(const std::vector<double>& v)
{
    return {{"median", median(v)}, {"q25", quantile(v, 0.25)}, {"q75", quantile(v, 0.75)}};
}
}  // namespace amm::app
