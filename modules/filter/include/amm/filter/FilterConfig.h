// Options of the particle filter: INI section [filter].
#pragma once

#include <string>

#include "amm/filter/Resampling.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::filter
{
struct FilterConfig
{
    static constexpr const char* kSection = "filter";

    /// Number of particles N (thesis: 500).
    size_t particles = 500;
    /// Resample when ESS/N < beta, beta ∈ (0, 1] (1 = every step).
    double resample_beta = 0.5;
    Resampling resampling = Resampling::Systematic;

    /// Initial distribution: uniform over a box (thesis) or Gaussian around a pose.
    enum class Init
    {
        Uniform,
        Gaussian
    } init = Init::Uniform;
    double init_x_min_m = 0, init_x_max_m = 400, init_y_min_m = 0, init_y_max_m = 400;
    double init_x_m = 200, init_y_m = 170, init_yaw_deg = 0;
    double init_std_xy_m = 2, init_std_yaw_deg = 3;

    /// Proposal: particles move with the model's variances multiplied by these
    /// factors (≥ 1) and are importance-weighted back to the model, so the
    /// particle system also covers motion errors larger than the current model
    /// believes (what EM needs to learn a larger noise quickly). 1 = bootstrap.
    /// _vw: the model's main channels (velocity: V and W; odometry: X, Y, P),
    /// _g: its auxiliary channel (velocity: Γ; the motion model says which).
    double proposal_inflation_vw = 9.0;
    double proposal_inflation_g = 1.0;
    /// Fraction α ∈ [0, 1] of particles moved with the inflated variances; the
    /// others use the model's (a defensive mixture: importance weights ≤ 1/(1−α)).
    double proposal_mixture = 0.5;

    /// Keep per-step particles, weights and ancestors for the smoother.
    bool keep_history = true;

    /// Threads for the per-particle work (motion sampling, and the likelihood
    /// of the sensor models that allow it), in chunks of ChunkPool::kChunk
    /// particles with one random stream per chunk: the outputs are the same
    /// for every value. 1 = the calling thread only.
    size_t threads = 1;

    /// Reads [section] and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [section] key = value: must be …"; with
    /// `ini`, values are quoted as written there.
    void validate(const std::string& where = "FilterConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

}  // namespace amm::filter
