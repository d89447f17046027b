#include "amm/motion/MotionParams.h"

#include <cmath>
#include <stdexcept>

#include "amm/config/IniReader.h"

namespace amm::motion
{
const char* channelName(Channel c)
{
    switch (c)
    {
        case Channel::V: return "V";
        case Channel::W: return "W";
        case Channel::G: return "G";
    }
    return "?";
}

const char* motionModelName(MotionModel m) { return m == MotionModel::Odometry ? "odometry" : "velocity"; }

const char* channelName(MotionModel m, Channel c)
{
    if (m == MotionModel::Velocity) return channelName(c);
    switch (c)
    {
        case Channel::V: return "X";
        case Channel::W: return "Y";
        case Channel::G: return "P";
    }
    return "?";
}

const std::vector<std::string>& MotionParams::names(MotionModel model)
{
    static const std::vector<std::string> odo{"a_Xt", "a_Xr", "a_X1", "a_Yt", "a_Yr", "a_Y1",
                                              "a_Pt", "a_Pr", "a_P1", "b_X",  "b_Y",  "b_P"};
    return model == MotionModel::Odometry ? odo : names();
}

MotionParams MotionParams::odometryDefaults()
{
    // MRPT's default odometry noise (CActionRobotMovement2D mmGaussian:
    // σ_xy = 0.01 m + 0.01·d + 0.0573 m/rad·|Δφ|, σ_φ = 0.2° + 1°/m·d + 0.05·|Δφ|)
    // in variance form: the squares of its terms, cross terms dropped.
    constexpr double kDeg = M_PI / 180.0;
    const double a2 = 0.001 / kDeg;  // RAD2DEG(0.001), applied per radian by MRPT
    MotionParams p;
    p.model = MotionModel::Odometry;
    p.a = {{{0.01 * 0.01, a2 * a2, 0.01 * 0.01},
            {0.01 * 0.01, a2 * a2, 0.01 * 0.01},
            {kDeg * kDeg, 0.05 * 0.05, (0.2 * kDeg) * (0.2 * kDeg)}}};
    return p;
}

const std::vector<std::string>& MotionParams::names()
{
    static const std::vector<std::string> n{"a_Vv", "a_Vw", "a_V1", "a_Wv", "a_Ww", "a_W1",
                                            "a_Gv", "a_Gw", "a_G1", "b_V",  "b_W",  "b_G"};
    return n;
}

double MotionParams::value(size_t i) const
{
    if (i < 9) return a[i / 3][i % 3];
    if (i < 12) return b[i - 9];
    throw std::out_of_range("MotionParams::value");
}

void MotionParams::setValue(size_t i, double x)
{
    if (i < 9)
        a[i / 3][i % 3] = x;
    else if (i < 12)
        b[i - 9] = x;
    else
        throw std::out_of_range("MotionParams::setValue");
}

bool MotionParams::set(const std::string& name, double x)
{
    const auto& n = names(model);
    for (size_t i = 0; i < n.size(); ++i)
        if (n[i] == name)
        {
            setValue(i, x);
            return true;
        }
    return false;
}

double MotionParams::get(const std::string& name) const
{
    const auto& n = names(model);
    for (size_t i = 0; i < n.size(); ++i)
        if (n[i] == name) return value(i);
    throw std::invalid_argument("unknown motion parameter " + name);
}

std::vector<std::string> MotionParams::namesInUse() const
{
    const auto& n = names(model);
    std::vector<std::string> out(n.begin(), n.begin() + 6);
    if (learnsThirdChannel()) out.insert(out.end(), n.begin() + 6, n.begin() + 9);
    if (learn_bias)
    {
        out.push_back(n[9]);
        out.push_back(n[10]);
        if (learnsThirdChannel()) out.push_back(n[11]);
    }
    return out;
}

void MotionParams::fromIni(config::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    const MotionModel m = ini.getEnum(section, "model", model,
                                      {{"velocity", MotionModel::Velocity}, {"odometry", MotionModel::Odometry}});
    if (m != model) *this = m == MotionModel::Odometry ? odometryDefaults() : MotionParams{};
    const auto& n = names(model);
    for (size_t i = 0; i < 9; ++i)
    {
        // Constant terms keep every variance > 0 (also at v = w = 0).
        const bool constant = (i % 3) == 2;
        setValue(i, ini.getDouble(section, n[i], value(i),
                                  constant ? config::Bounds::gt(0.0) : config::Bounds::ge(0.0)));
    }
    for (size_t i = 9; i < 12; ++i) setValue(i, ini.getDouble(section, n[i], value(i)));
    if (model == MotionModel::Velocity)
        learn_gamma = ini.getBool(section, "learn_gamma", learn_gamma);
    else if (ini.has(section, "learn_gamma"))
        ini.fail(section, "learn_gamma", ini.getString(section, "learn_gamma", ""),
                 "is a velocity-model key; with model = odometry every channel (X, Y, P) is learned");
    learn_bias = ini.getBool(section, "learn_bias", learn_bias);
}

void MotionParams::toIni(config::IniWriter& out, const std::string& section) const
{
    out.set(section, "model", motionModelName(model));
    const auto& n = names(model);
    for (size_t i = 0; i < n.size(); ++i) out.set(section, n[i], value(i));
    if (model == MotionModel::Velocity) out.set(section, "learn_gamma", learn_gamma);
    out.set(section, "learn_bias", learn_bias);
}

}  // namespace amm::motion
