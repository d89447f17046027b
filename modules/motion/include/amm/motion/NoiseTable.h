// The noise of a motion model with three Gaussian channels whose variances
// grow with the control (docs/motion-models.md), shared by the velocity and
// the odometry model; each model names its own channels and regressors.
//
// Glossary
//   c            channel 0, 1, 2 of the model (velocity: V, W, Γ; odometry: X, Y, P)
//   (r₁, r₂)     the model's regressor values at a control (velocity: v, w;
//                odometry: d = |(Δx, Δy)|, |Δφ|)
//   s_c          variance of channel c:  s_c = r₁²·a_c0 + r₂²·a_c1 + a_c2
//   b_c          bias (mean drift) of channel c
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::motion
{
constexpr int kChannels = 3;

/// The regressor values (r₁, r₂) of one control.
struct Regressor
{
    double r1 = 0, r2 = 0;
};

/// Branch-weighted first and second moments of one channel's deviation d
/// (the M-step's sufficient statistics of one transition; docs/em.md#the-m-step).
struct ChannelMoments
{
    double m1 = 0;  ///< E[d]
    double m2 = 0;  ///< E[d²]
};

/// Names of a model's channels, coefficients and regressors, for INI keys and outputs.
struct NoiseNames
{
    const char* model;                       ///< "velocity", "odometry"
    std::array<const char*, kChannels> channel;  ///< "V", "W", "G"
    std::array<const char*, 3> coefficient;      ///< suffixes: "v", "w", "1" → a_Vv
    std::array<const char*, 2> regressor;        ///< "v", "w" (operating points in outputs)

    std::string coefficientName(int c, int k) const;
    std::string biasName(int c) const;
    /// The 12 names in canonical order: a_{c,k} for c, k = 0..2, then b_0..b_2.
    std::vector<std::string> all() const;
    /// Canonical index of `name`, if it is one of this model's.
    std::optional<size_t> indexOf(const std::string& name) const;
};

struct NoiseTable
{
    /// a[c] = (a_c0, a_c1, a_c2): variance coefficients of channel c.
    std::array<std::array<double, 3>, kChannels> a{};
    /// Biases b_c.
    std::array<double, kChannels> b{};
    /// Channels the M-step learns (the others stay as configured).
    std::array<bool, kChannels> learn{{true, true, true}};
    /// Learn the biases of the learned channels.
    bool learn_bias = false;

    double variance(int c, const Regressor& r) const
    {
        const auto& ac = a[c];
        return r.r1 * r.r1 * ac[0] + r.r2 * r.r2 * ac[1] + ac[2];
    }
    /// Value by canonical index (0..8 coefficients, 9..11 biases).
    double value(size_t i) const;
    void setValue(size_t i, double x);
    /// Canonical indices of the parameters in use: the coefficients of the
    /// learned channels, and their biases when learn_bias.
    std::vector<size_t> indicesInUse() const;
    bool operator==(const NoiseTable& o) const { return a == o.a && b == o.b && learn == o.learn && learn_bias == o.learn_bias; }
    bool operator!=(const NoiseTable& o) const { return !(*this == o); }
};

/// Reads the 12 coefficients and biases of `names` from [section] (constant
/// terms must be > 0 so every variance is > 0, the others ≥ 0) and learn_bias.
void readNoiseTable(config::IniReader& ini, const std::string& section, const NoiseNames& names, NoiseTable& t);
void writeNoiseTable(config::IniWriter& out, const std::string& section, const NoiseNames& names,
                     const NoiseTable& t);
/// Throws InputError "<where>: [section] key = value: must be …" if a value is
/// not finite or out of range (what readNoiseTable enforces, for values set in code).
void validateNoiseTable(const NoiseTable& t, const NoiseNames& names, const std::string& where,
                        const std::string& section);

/// Names of the parameters in use, in canonical order.
std::vector<std::string> namesInUse(const NoiseTable& t, const NoiseNames& names);

}  // namespace amm::motion
