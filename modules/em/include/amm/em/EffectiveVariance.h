// Effective per-step variance of each channel at an operating point
// (docs/em.md#identifiability: results report s_c at the operating point, the
// quantity the data determine even when the coefficients are not separately
// identifiable).
//
// Glossary
//   s_c(r) = r₁²·a_c0 + r₂²·a_c1 + a_c2     model variance of channel c at regressor r
//   ŝ_c = (1/n) Σ_t E[(d_t − b_c)²]          empirical, branch-weighted (the numpy
//                                            prototype's M-step for constant controls)
#pragma once

#include <array>
#include <string>

#include "amm/em/MStepData.h"
#include "amm/motion/NoiseTable.h"

namespace amm::em
{
struct EffectiveVariance
{
    /// (s_0, s_1, s_2) at r.
    static std::array<double, motion::kChannels> all(const motion::NoiseTable& t, const motion::Regressor& r);
    /// Branch-weighted mean squared error of one channel's rows about bias b (default 0).
    static double empirical(const ChannelRows& rows, double b = 0.0);
    /// One line "s_V(v=3, w=0.1) = 4.555  s_W(…) = …  s_G(…) = …" for summaries.
    static std::string describe(const motion::NoiseTable& t, const motion::NoiseNames& names, const motion::Regressor& r);
};

}  // namespace amm::em
