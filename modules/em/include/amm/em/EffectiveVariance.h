// Effective per-step variance of each channel at an operating point (docs/em.md
// "Identifiability": results report s_c at the operating point, the quantity the
// data determine even when the coefficients are not separately identifiable).
//
// Glossary
//   s_c(v, w) = v²·a_cv + w²·a_cw + a_c1      model variance of channel c
//   ŝ_c = (1/n) Σ_t E[(d_t − b_c)²]           empirical, branch-weighted (the numpy
//                                             prototype's M-step for constant controls)
#pragma once

#include <array>
#include <string>

#include "amm/em/MStepData.h"
#include "amm/motion/MotionParams.h"

namespace amm::em
{
struct EffectiveVariance
{
    /// s_c(v, w) under p.
    static double of(const motion::MotionParams& p, motion::Channel c, double v, double w);
    /// (s_V, s_W, s_Γ) at (v, w).
    static std::array<double, motion::kNumChannels> all(const motion::MotionParams& p, double v,
                                                        double w);
    /// Branch-weighted mean squared error of channel c about bias b (default 0).
    static double empirical(const MStepData& data, motion::Channel c, double b = 0.0);
    /// One line "s_V(v=3, w=0.1) = 4.555  s_W(…) = …  s_G(…) = …" for summaries.
    static std::string describe(const motion::MotionParams& p, double v, double w);
};

}  // namespace amm::em
