// [motion]: which motion model the filter runs and its (initial) noise. The
// key `model` picks one of the known models; the rest of the section is that
// model's (VelocityNoise, OdometryNoise). Code that runs a model takes the
// alternative with std::visit, so adding a model is one new file plus one
// line in MotionNoise and in fromIni.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

namespace amm::motion
{
using MotionNoise = std::variant<VelocityNoise, OdometryNoise>;

/// The model type of a noise type (VelocityNoise → VelocityModel, …).
template <class Noise>
struct ModelOf;
template <>
struct ModelOf<VelocityNoise>
{
    using type = VelocityModel;
};
template <>
struct ModelOf<OdometryNoise>
{
    using type = OdometryModel;
};

struct MotionConfig
{
    static constexpr const char* kSection = "motion";
    /// The velocity model with the thesis's initial noise unless [motion] says otherwise.
    MotionNoise noise = VelocityNoise{};

    /// Reads `model` (velocity | odometry), then that model's keys.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where, const std::string& section = kSection) const;

    const char* modelName() const { return names().model; }
    const NoiseNames& names() const;
    const NoiseTable& table() const;
    /// Names of the parameters in use and their values.
    std::vector<std::string> namesInUse() const { return motion::namesInUse(table(), names()); }
    bool isVelocity() const { return std::holds_alternative<VelocityNoise>(noise); }
    bool isOdometry() const { return std::holds_alternative<OdometryNoise>(noise); }
};

/// Value of a named parameter (one of names.all()); throws std::invalid_argument if unknown.
double parameter(const NoiseTable& t, const NoiseNames& names, const std::string& name);

}  // namespace amm::motion
