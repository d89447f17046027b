// Noise parameters of the velocity motion model (DESIGN.md §2).
//
// Glossary
//   V, W, Γ     actual translational, rotational velocity and final rotation rate
//   v, w        commanded velocities held for Δt
//   s_c         variance of channel c ∈ {V, W, Γ}:  s_c = v²·a_cv + w²·a_cw + a_c1
//   b_c         bias (mean drift) of channel c, fixed at 0 unless learning is enabled
//
// INI and output names: a_Vv a_Vw a_V1 a_Wv a_Ww a_W1 a_Gv a_Gw a_G1 b_V b_W b_G.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace amm::io
{
class IniReader;
class IniWriter;
}  // namespace amm::io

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

/// Regressor r = (v², w², 1) of the variance s_c = rᵀ a_c.
struct Regressor
{
    double v2 = 0, w2 = 0, one = 1;
};
inline Regressor regressor(double v, double w) { return {v * v, w * w, 1.0}; }

struct MotionParams
{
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

    /// Variance s_c at control (v, w).
    double variance(Channel c, double v, double w) const
    {
        const auto& ac = a[static_cast<int>(c)];
        return v * v * ac[0] + w * w * ac[1] + ac[2];
    }
    double bias(Channel c) const { return b[static_cast<int>(c)]; }

    /// All 12 parameter names in canonical order (a_* then b_*).
    static const std::vector<std::string>& names();
    /// Value by canonical index (0..11).
    double value(size_t i) const;
    void setValue(size_t i, double x);
    /// Set by name; returns false if the name is unknown.
    bool set(const std::string& name, double x);

    /// Names of the parameters "in use": the six V/W coefficients, the Γ
    /// coefficients when learned, the biases when learned.
    std::vector<std::string> namesInUse() const;
    double get(const std::string& name) const;

    /// Reads section [section] (keys a_Vv … b_G, learn_gamma, learn_bias).
    void fromIni(io::IniReader& ini, const std::string& section);
    void toIni(io::IniWriter& out, const std::string& section) const;
};

}  // namespace amm::motion
