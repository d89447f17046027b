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
    /// _vw: channels V and W; _g: Γ. Odometry model: _vw for all of X, Y, P.
    double proposal_inflation_vw = 9.0;
    double proposal_inflation_g = 1.0;
    /// Fraction α ∈ [0, 1] of particles moved with the inflated variances; the
    /// others use the model's (a defensive mixture: importance weights ≤ 1/(1−α)).
    double proposal_mixture = 0.5;

    /// Range likelihood std [m]; used unless range_std_from_observation.
    double range_std_m = 2.0;
    /// Robust range likelihood (p_rand of Thrun et al. 2005, §6.3): with
    /// probability ε ∈ [0, 1) a range is an outlier, uniform over a span of
    /// range_outlier_span_m; p(r | x) = (1 − ε)·N(r; r̂(x), σ²) + ε/span.
    /// 0 = pure Gaussian (the thesis). Non-line-of-sight UWB ranges need it.
    double range_outlier_probability = 0.0;
    double range_outlier_span_m = 20.0;
    /// Use the std stated in each CObservationBeaconRanges instead.
    bool range_std_from_observation = false;
    /// Bearing std for CObservationBearingRange [deg].
    double bearing_std_deg = 2.0;

    /// Keep per-step particles, weights and ancestors for the smoother.
    bool keep_history = true;

    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
};

}  // namespace amm::filter
