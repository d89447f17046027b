#include "amm/motion/MotionConfig.h"

#include <stdexcept>

#include "amm/config/IniReader.h"

namespace amm::motion
{
void MotionConfig::fromIni(config::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    enum class Kind
    {
        Velocity,
        Odometry
    };
    const Kind current = isOdometry() ? Kind::Odometry : Kind::Velocity;
    const Kind k = ini.getEnum(section, "model", current,
                               {{VelocityModel::kName, Kind::Velocity}, {OdometryModel::kName, Kind::Odometry}});
    // A change of model starts from that model's defaults.
    if (k != current) noise = k == Kind::Odometry ? MotionNoise(OdometryNoise{}) : MotionNoise(VelocityNoise{});
    std::visit([&](auto& n) { n.fromIni(ini, section); }, noise);
}

void MotionConfig::toIni(config::IniWriter& out, const std::string& section) const
{
    out.set(section, "model", modelName());
    std::visit([&](const auto& n) { n.toIni(out, section); }, noise);
}

void MotionConfig::validate(const std::string& where, const std::string& section) const
{
    std::visit([&](const auto& n) { n.validate(where, section); }, noise);
}

const NoiseNames& MotionConfig::names() const
{
    return std::visit([](const auto& n) -> const NoiseNames& { return n.names(); }, noise);
}

const NoiseTable& MotionConfig::table() const
{
    return std::visit([](const auto& n) -> const NoiseTable& { return n; }, noise);
}

double parameter(const NoiseTable& t, const NoiseNames& names, const std::string& name)
{
    const auto i = names.indexOf(name);
    if (!i) throw std::invalid_argument(std::string("unknown ") + names.model + " motion parameter " + name);
    return t.value(*i);
}

}  // namespace amm::motion
