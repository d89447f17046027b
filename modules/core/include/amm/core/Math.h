// Numeric constants and small Gaussian helpers, defined once for the project.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace amm
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kLog2Pi = 1.8378770664093454836;  ///< log 2π
constexpr double kDegToRad = kPi / 180.0;
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

/// log N(e; 0, s) = −½ (log 2π + log s + e²/s), s the variance.
inline double logNormal(double e, double s) { return -0.5 * (kLog2Pi + std::log(s) + e * e / s); }

/// log(exp(a) + exp(b)) without overflow; −∞ if both are −∞.
inline double logAddExp(double a, double b)
{
    const double m = std::max(a, b);
    if (m == kNegInf) return m;
    return m + std::log1p(std::exp(std::min(a, b) - m));
}

}  // namespace amm
