// The particle filter's proposal for a three-channel Gaussian motion model,
// shared by the velocity and the odometry model (docs/filter-and-smoothers.md).
//
// Defensive mixture: q = (1 − α)·p + α·p_κ in the noise channels, p_κ with the
// variance of channel c multiplied by κ_c. The importance weight p/q is
// 1 / ((1 − α) + α·p_κ/p) with log(p_κ/p) = Σ_c [½ (1 − 1/κ_c) z_c² − ½ log κ_c],
// z_c = e_c/√s_c. α = 0 (or every κ_c = 1) is the bootstrap proposal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "amm/core/Random.h"
#include "amm/motion/NoiseTable.h"
#include "amm/motion/Pose2.h"

namespace amm::motion
{
struct Proposal
{
    std::array<double, kChannels> inflation{{1.0, 1.0, 1.0}};  ///< κ_c ≥ 1
    double mixture = 0.0;                                      ///< α ∈ [0, 1]
};

/// Moves the poses [begin, end) of `ps` (end = npos: to the last) with channel
/// values m_c + sd_c·z_c, z drawn from the proposal, through
/// move(ps, i, {values}), which moves pose i in place; adds log p/q to logw[i]
/// (when the proposal is not the model itself) and, when `ratio` is given, writes
/// p/q itself to ratio[i] (1 for the model itself: the filter's predictive sum
/// Σ w_i·(p/q)_i then needs no exponential); move() keeps the poses' cos/sin
/// current. Disjoint ranges may run at once, each with its own `rng`.
template <class Move>
void sampleChannels(PoseArray& ps, const std::array<double, kChannels>& m, const std::array<double, kChannels>& sd,
                    const Proposal& q, Rng& rng, double* logw, Move&& move, size_t begin = 0,
                    size_t end = static_cast<size_t>(-1), double* ratio = nullptr)
{
    const bool inflated = q.inflation[0] != 1.0 || q.inflation[1] != 1.0 || q.inflation[2] != 1.0;
    const double alpha = inflated ? q.mixture : 0.0;
    double f[kChannels], h[kChannels], logk = 0;
    for (int c = 0; c < kChannels; ++c)
    {
        f[c] = std::sqrt(q.inflation[c]);
        h[c] = 0.5 * (1.0 - 1.0 / q.inflation[c]);
        logk -= 0.5 * std::log(q.inflation[c]);
    }
    const size_t N = std::min(end, ps.size());
    for (size_t i = begin; i < N; ++i)
    {
        double z0 = rng.gaussian(), z1 = rng.gaussian(), z2 = rng.gaussian();
        if (alpha > 0.0)
        {
            // Drawn from p_κ with probability α (in units of the model's std).
            // A select, not a branch: with α = 0.5 a branch mispredicts half the time.
            const bool from_kappa = alpha >= 1.0 || rng.uniform() < alpha;
            z0 *= from_kappa ? f[0] : 1.0;
            z1 *= from_kappa ? f[1] : 1.0;
            z2 *= from_kappa ? f[2] : 1.0;
            const double logRatio = h[0] * z0 * z0 + h[1] * z1 * z1 + h[2] * z2 * z2 + logk;  // log p_κ/p
            const double q_over_p = (1.0 - alpha) + alpha * std::exp(logRatio);
            logw[i] -= std::log(q_over_p);
            if (ratio) ratio[i] = 1.0 / q_over_p;
        }
        else if (ratio)
            ratio[i] = 1.0;
        const std::array<double, kChannels> v{{m[0] + sd[0] * z0, m[1] + sd[1] * z1, m[2] + sd[2] * z2}};
        move(ps, i, v);
    }
}

}  // namespace amm::motion
