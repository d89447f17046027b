#include "amm/motion/MotionParams.h"

#include <stdexcept>

#include "amm/io/IniReader.h"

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
    const auto& n = names();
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
    const auto& n = names();
    for (size_t i = 0; i < n.size(); ++i)
        if (n[i] == name) return value(i);
    throw std::invalid_argument("unknown motion parameter " + name);
}

std::vector<std::string> MotionParams::namesInUse() const
{
    const auto& n = names();
    std::vector<std::string> out(n.begin(), n.begin() + 6);
    if (learn_gamma) out.insert(out.end(), n.begin() + 6, n.begin() + 9);
    if (learn_bias)
    {
        out.push_back("b_V");
        out.push_back("b_W");
        if (learn_gamma) out.push_back("b_G");
    }
    return out;
}

void MotionParams::fromIni(io::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    const auto& n = names();
    for (size_t i = 0; i < 9; ++i)
    {
        // Constant terms keep every variance > 0 (also at v = w = 0).
        const bool constant = (i % 3) == 2;
        setValue(i, ini.getDouble(section, n[i], value(i),
                                  constant ? io::Bounds::gt(0.0) : io::Bounds::ge(0.0)));
    }
    for (size_t i = 9; i < 12; ++i) setValue(i, ini.getDouble(section, n[i], value(i)));
    learn_gamma = ini.getBool(section, "learn_gamma", learn_gamma);
    learn_bias = ini.getBool(section, "learn_bias", learn_bias);
}

void MotionParams::toIni(io::IniWriter& out, const std::string& section) const
{
    const auto& n = names();
    for (size_t i = 0; i < n.size(); ++i) out.set(section, n[i], value(i));
    out.set(section, "learn_gamma", learn_gamma);
    out.set(section, "learn_bias", learn_bias);
}

}  // namespace amm::motion
