// Noise parameters of the velocity motion model (docs/motion-models.md).
//
// Glossary
//   V, W, Γ     actual translational, rotational velocity and final rotation rate
//   v, w        commanded velocities held for Δt
//   s_c         variance of channel c ∈ {V, W, Γ}:  s_c = v²·a_cv + w²·a_cw + a_c1
//   b_c         bias (mean drift) of channel c, fixed at 0 unless learning is enabled
//
// INI and output names: a_Vv a_Vw a_V1 a_Wv a_Ww a_W1 a_Gv a_Gw a_G1 b_V b_W b_G.
//
// The same struct holds the noise of the odometry motion model
// (OdometryModel.h, [motion] model = odometry): the true pose increment in the
// robot frame is the odometry increment (Δx, Δy, Δφ) plus Gaussian noise with
// independent channels X (along), Y (across), P (heading), each of variance
//   s_c = a_ct·d² + a_cr·Δφ² + a_c1,   d = |(Δx, Δy)|,
// the regressor (d², Δφ², 1) taking the place of (v², w², 1); they are stored
// at the indices of V, W, Γ. INI and output names: a_Xt a_Xr a_X1 a_Yt a_Yr
// a_Y1 a_Pt a_Pr a_P1 b_X b_Y b_P.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::motion
{
/// Noise channels of the velocity model.
enum class Channel : int
{
    V = 0,
    W = 1,
    G = 2
};
constexpr int kNumChannels = 3;

/// Names of channels as used in INI keys and outputs: "V", "W", "G".
const char* channelName(Channel c);

/// Which motion model the parameters belong to.
enum class MotionModel
{
    Velocity,  ///< commanded (v, w) held for Δt (VelocityModel.h)
    Odometry   ///< odometry increments (Δx, Δy, Δφ) (OdometryModel.h)
};
/// INI / output name: "velocity", "odometry".
const char* motionModelName(MotionModel m);
/// Channel name under a model: "V", "W", "G" or "X", "Y", "P".
const char* channelName(MotionModel m, Channel c);

/// Regressor r = (v², w², 1) of the variance s_c = rᵀ a_c.
struct Regressor
{
    double v2 = 0, w2 = 0, one = 1;
};
inline Regressor regressor(double v, double w) { return {v * v, w * w, 1.0}; }

struct MotionParams
{
    /// The model these parameters belong to ([motion] model).
    MotionModel model = MotionModel::Velocity;

    /// a[c] = (a_cv, a_cw, a_c1), variance coefficients [units²/s² per (unit/s)² etc.].
    /// Defaults: the thesis's initial values (all 0.05) for V and W; Γ has only a
    /// small constant term, which keeps the 3-D transition density proper.
    std::array<std::array<double, 3>, kNumChannels> a{
        {{0.05, 0.05, 0.05}, {0.05, 0.05, 0.05}, {0.0, 0.0, 1e-4}}};
    /// Biases (b_V, b_W, b_Γ) [unit/s, rad/s, rad/s].
    std::array<double, kNumChannels> b{{0.0, 0.0, 0.0}};

    /// Learn the Γ coefficients in the M-step (otherwise they stay fixed).
    bool learn_gamma = false;
    /// Learn the biases b_V, b_W (and b_Γ when learn_gamma) in the M-step.
    bool learn_bias = false;

    /// Variance s_c at control (v, w) — for the odometry model at (d, Δφ).
    double variance(Channel c, double v, double w) const
    {
        const auto& ac = a[static_cast<int>(c)];
        return v * v * ac[0] + w * w * ac[1] + ac[2];
    }
    double bias(Channel c) const { return b[static_cast<int>(c)]; }

    /// The 12 velocity-model parameter names in canonical order (a_* then b_*).
    static const std::vector<std::string>& names();
    /// The 12 names under `model`.
    static const std::vector<std::string>& names(MotionModel model);
    /// Value by canonical index (0..11).
    double value(size_t i) const;
    void setValue(size_t i, double x);
    /// Set by name (names of this->model); returns false if the name is unknown.
    bool set(const std::string& name, double x);

    /// Names of the parameters "in use": the six V/W coefficients, the Γ
    /// coefficients when learned, the biases when learned. Odometry: all nine
    /// coefficients (every channel is learned), the three biases when learned.
    std::vector<std::string> namesInUse() const;
    double get(const std::string& name) const;

    /// Learns channel G (Γ, or P for odometry)?
    bool learnsThirdChannel() const { return learn_gamma || model == MotionModel::Odometry; }

    /// Reads section [section]: `model` (velocity | odometry), then that model's
    /// keys (a_Vv … b_G, learn_gamma, learn_bias; or a_Xt … b_P, learn_bias).
    void fromIni(config::IniReader& ini, const std::string& section);
    void toIni(config::IniWriter& out, const std::string& section) const;

    /// Initial parameters of the odometry model (MotionParams.cpp says which).
    static MotionParams odometryDefaults();
};

}  // namespace amm::motion
