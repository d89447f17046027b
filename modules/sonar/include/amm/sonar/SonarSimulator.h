// Side-scan sonar simulator and simulated DVL (issue 4, docs/sonar.md).
//
// Takes a run of the motion simulator (sim::SimResult: true poses x_0..x_T and
// true velocities) and adds, per step k = 1..T:
//   - one block of K = pings_per_step side-scan pings (one CObservationSideScan
//     in Step::other). Ping i = 0..K−1 of step k is at time (k − 1 + (i+1)/K)·Δt,
//     on the true arc from x_{k−1} with the step's true (V, W): the LAST ping of
//     the block is at x_k, the block's reference ping (row 0) at fraction 1/K.
//     Choice: one block per step (not K pings per step spread over several
//     blocks), so each filter step gets exactly one image of the seabed swept
//     during that step; at v = 3 m/s and K = 30 the pings are 0.1 m apart, the
//     ground grid's default spacing, so the image is isotropic for SIFT.
//   - a DVL reading as the step's control: u_k = (V_k + n_V, W_k + n_W),
//     n_V ~ N(0, σ_V(k)²), n_W ~ N(0, σ_W(k)²), σ from dvl_std_v, dvl_std_w and
//     the schedule dvl_changes. The filter's control is then the DVL, as on a
//     real AUV; the noise the filter must model is the DVL's, so the simulator's
//     true parameters (oracle) become a_V1 = σ_V², a_W1 = σ_W² (others 0, the
//     Γ terms of [true_motion] kept).
//
// The seabed (world frame, metres, z up, seabed at z = 0):
//   reflectivity(x, y) = sediment(x, y) · feature gain, sediment = 1 + contrast ·
//   two octaves of value noise (lattice sediment_scale_m and scale/4) ∈ ~[1−c, 1+c];
//   three kinds of feature, each placed uniformly (Poisson count, density per
//   100 m²) over the bounding box of the path grown by the swath + 5 m:
//   - rocks: elliptical caps of radius r ∈ [radius_min, radius_max], aspect
//     ∈ [1, 2.5], random orientation, height = height_ratio · r, reflectivity
//     gain ∈ [gain/2, gain]. Their highlight is the face turned to the sonar
//     and their shadow falls behind, so passes from opposite sides place them
//     up to a radius apart;
//   - flat patches (gravel, shell or mud on sand): no height, an irregular
//     outline r(φ) = r₀·(1 + Σ_{m=2..4} α_m cos(mφ + β_m)), α_m ∈ [0, 0.2],
//     r₀ ∈ [patch_radius_min, patch_radius_max], reflectivity gain
//     log-uniform in [patch_gain_min, patch_gain_max] (dark or bright). They
//     look the same from any side: the features two survey lines share;
//   - targets (man-made objects): rectangles of length ∈ [target_length_min,
//     target_length_max] and width ∈ [target_width_min, target_width_max],
//     flat top at target_height_m, gain target_gain: straight edges and a
//     straight-edged shadow.
//
// Ping rendering, per side (port = left of the heading, + y of the vehicle):
//   ground samples g_j = (j + 0.5)·δ, δ = slant resolution R/N, along the line
//   perpendicular to the heading; shadowed if the ray from the sensor at
//   altitude h is blocked: (h − z_j)/g_j > min_{j'<j} (h − z_{j'})/g_{j'};
//   return = reflectivity · sin²(grazing + local slope) (Lambert-like fall-off,
//   faces turned to the sonar brighter), 0 in shadow; slant sample i (centre
//   s_i = (i + 0.5)·R/N) takes the ground sample at g = sqrt(s_i² − h²) (flat
//   seabed), water column (s_i < h) a low noise floor; then multiplicative
//   speckle Gamma(L looks, mean 1), an additive noise floor, and with
//   probability noise_line_probability the whole ping (both sides) is replaced
//   by a bright line (electrical noise, thesis §5.2).
//
// Determinism: everything is drawn from the SonarSimulation streams of `seed`
// (core/Random.h; one sub-stream each for the seabed, the pings and the DVL),
// in a fixed order; the same seed gives the same blocks, byte for byte.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amm/motion/VelocityModel.h"
#include "amm/sonar/SideScanPing.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config
namespace amm::sim
{
struct SimResult;
}

namespace amm::sonar
{
/// [sonar]: simulated side-scan sonar and DVL.
struct SonarSimConfig
{
    static constexpr const char* kSection = "sonar";

    int pings_per_step = 30;       ///< K pings per step = per block
    double slant_range_m = 25;     ///< R, slant range of the last sample [m]
    int samples_per_side = 500;    ///< N samples per side
    double altitude_m = 5;         ///< h, sensor height above the seabed [m], < R
    double speckle_looks = 6;      ///< L of the Gamma speckle (mean 1, variance 1/L); 0 = none
    double noise_floor = 0.02;     ///< additive noise std, in units of a flat seabed's return at 45°
    double sediment_contrast = 0.3;///< c, relative amplitude of the sediment texture [1]
    double sediment_scale_m = 3;   ///< lattice of the coarse sediment octave [m]
    double feature_density = 1.0;  ///< rocks per 100 m² of seabed
    double feature_radius_min_m = 0.3;
    double feature_radius_max_m = 0.9;
    double feature_height_ratio = 0.6;  ///< height / radius
    double feature_gain = 5;       ///< reflectivity gain of the brightest rocks [1]
    double patch_density = 0;      ///< flat patches per 100 m²
    double patch_radius_min_m = 0.5;
    double patch_radius_max_m = 1.5;
    double patch_gain_min = 0.3;   ///< darkest patch (mud) [1]
    double patch_gain_max = 3;     ///< brightest patch (gravel, shell) [1]
    double target_density = 0;     ///< targets per 100 m²
    double target_length_min_m = 1;
    double target_length_max_m = 3;
    double target_width_min_m = 0.4;
    double target_width_max_m = 1;
    double target_height_m = 0.5;
    double target_gain = 8;        ///< reflectivity gain of targets (metal) [1]
    double noise_line_probability = 0.01;  ///< per ping
    double noise_line_level = 6;   ///< bright-line intensity, in flat-seabed units
    double intensity_scale = 3000; ///< uint16 counts per flat-seabed unit
    double dvl_std_v = 0.1;        ///< σ_V of the DVL before any dvl_changes [m/s]
    double dvl_std_w = 0.01;       ///< σ_W of the DVL [rad/s]
    /// Scheduled DVL noise: STEP STD_V STD_W [STEP STD_V STD_W …], from STEP on.
    std::vector<double> dvl_changes;

    void fromIni(config::IniReader& ini);
    void toIni(config::IniWriter& out) const;
    void validate(const std::string& where) const;
    /// σ_V, σ_W in effect at step k (1-based).
    std::pair<double, double> dvlStd(int k) const;
};

struct SeabedFeature
{
    enum class Kind
    {
        Rock,   ///< elliptical cap
        Patch,  ///< flat, irregular outline
        Target  ///< box
    } kind = Kind::Rock;
    double x = 0, y = 0;     ///< centre [m, world]
    double a = 0, b = 0;     ///< semi-axes (rock, patch: r₀ = a = b; target: half length, half width) [m]
    double cos_t = 1, sin_t = 0;  ///< orientation of the a axis
    double height = 0;       ///< [m]
    double gain = 1;         ///< reflectivity multiplier
    std::array<double, 3> lobe_amp{}, lobe_phase{};  ///< patch outline, harmonics m = 2, 3, 4
};

/// The procedural seabed (no stored raster: evaluated on demand).
class Seabed
{
   public:
    Seabed(const SonarSimConfig& cfg, uint64_t seed, double xmin, double ymin, double xmax, double ymax);
    /// Reflectivity and height at a world point.
    void sample(double x, double y, double& refl, double& height) const;
    const std::vector<SeabedFeature>& features() const { return features_; }
    /// Adds a feature (tests, hand-placed targets); it must lie inside the region.
    void addFeature(const SeabedFeature& f);

   private:
    double valueNoise(double x, double y, double scale, uint64_t salt) const;
    SonarSimConfig cfg_;
    uint64_t seed_;
    std::vector<SeabedFeature> features_;
    double gx0_ = 0, gy0_ = 0, cell_ = 5;
    int gnx_ = 0, gny_ = 0;
    std::vector<std::vector<int>> grid_;  ///< feature indices per cell
    void index(size_t i);
};

/// Renders one ping at a sensor pose (world frame). `bright_line` replaces it
/// with a noise line. `rng_state` is advanced (speckle, floor).
class PingRenderer
{
   public:
    PingRenderer(const SonarSimConfig& cfg, const Seabed& seabed, uint64_t seed);
    SideScanPing render(const motion::Pose2& pose, double t, double speed_mps);
    /// Number of noise lines drawn so far.
    size_t noiseLines() const { return noise_lines_; }

   private:
    std::vector<uint16_t> side(const motion::Pose2& pose, double sign);
    double gaussian();
    double uniform();
    const SonarSimConfig& cfg_;
    const Seabed& seabed_;
    Rng s_;
    size_t noise_lines_ = 0;
};

struct SonarSimStats
{
    size_t blocks = 0, pings = 0, noise_lines = 0, features = 0;
};

/// Adds the sonar blocks (Step::other) and replaces every control with the DVL
/// reading; removes the beacon ranges (sonar landmarks alone); replaces
/// true_params with the DVL-equivalent noise and clears true_drift (so the
/// oracle filter uses the noise it really faces). `seed` is the run's seed.
SonarSimStats addSonar(sim::SimResult& sim, const SonarSimConfig& cfg, uint64_t seed);


}  // namespace amm::sonar
