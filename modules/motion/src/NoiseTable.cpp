#include "amm/motion/NoiseTable.h"

#include <cmath>
#include <stdexcept>

#include "amm/config/IniReader.h"

namespace amm::motion
{
std::string NoiseNames::coefficientName(int c, int k) const
{
    return std::string("a_") + channel[c] + coefficient[k];
}

std::string NoiseNames::biasName(int c) const { return std::string("b_") + channel[c]; }

std::vector<std::string> NoiseNames::all() const
{
    std::vector<std::string> n;
    for (int c = 0; c < kChannels; ++c)
        for (int k = 0; k < 3; ++k) n.push_back(coefficientName(c, k));
    for (int c = 0; c < kChannels; ++c) n.push_back(biasName(c));
    return n;
}

std::optional<size_t> NoiseNames::indexOf(const std::string& name) const
{
    const auto n = all();
    for (size_t i = 0; i < n.size(); ++i)
        if (n[i] == name) return i;
    return std::nullopt;
}

double NoiseTable::value(size_t i) const
{
    if (i < 9) return a[i / 3][i % 3];
    if (i < 12) return b[i - 9];
    throw std::out_of_range("NoiseTable::value");
}

void NoiseTable::setValue(size_t i, double x)
{
    if (i < 9)
        a[i / 3][i % 3] = x;
    else if (i < 12)
        b[i - 9] = x;
    else
        throw std::out_of_range("NoiseTable::setValue");
}

std::vector<size_t> NoiseTable::indicesInUse() const
{
    std::vector<size_t> out;
    for (int c = 0; c < kChannels; ++c)
        if (learn[c])
            for (int k = 0; k < 3; ++k) out.push_back(static_cast<size_t>(3 * c + k));
    if (learn_bias)
        for (int c = 0; c < kChannels; ++c)
            if (learn[c]) out.push_back(static_cast<size_t>(9 + c));
    return out;
}

std::vector<std::string> namesInUse(const NoiseTable& t, const NoiseNames& names)
{
    const auto all = names.all();
    std::vector<std::string> out;
    for (size_t i : t.indicesInUse()) out.push_back(all[i]);
    return out;
}

namespace
{
/// Constant terms keep every variance > 0 (also with a zero control).
bool isConstantTerm(size_t i) { return i < 9 && i % 3 == 2; }
}  // namespace

void readNoiseTable(config::IniReader& ini, const std::string& section, const NoiseNames& names, NoiseTable& t)
{
    const auto n = names.all();
    for (size_t i = 0; i < 9; ++i)
        t.setValue(i, ini.getDouble(section, n[i], t.value(i),
                                    isConstantTerm(i) ? config::Bounds::gt(0.0) : config::Bounds::ge(0.0)));
    for (size_t i = 9; i < 12; ++i) t.setValue(i, ini.getDouble(section, n[i], t.value(i)));
    t.learn_bias = ini.getBool(section, "learn_bias", t.learn_bias);
}

void writeNoiseTable(config::IniWriter& out, const std::string& section, const NoiseNames& names,
                     const NoiseTable& t)
{
    const auto n = names.all();
    for (size_t i = 0; i < n.size(); ++i) out.set(section, n[i], t.value(i));
    out.set(section, "learn_bias", t.learn_bias);
}

void validateNoiseTable(const NoiseTable& t, const NoiseNames& names, const std::string& where,
                        const std::string& section)
{
    const auto n = names.all();
    for (size_t i = 0; i < n.size(); ++i)
    {
        const double v = t.value(i);
        const config::Bounds ok = i >= 9 ? config::Bounds::any()
                                         : (isConstantTerm(i) ? config::Bounds::gt(0.0) : config::Bounds::ge(0.0));
        if (!std::isfinite(v) || !ok.contains(v))
            throw InputError(where + ": [" + section + "] " + n[i] + " = " + config::formatDouble(v) + ": " +
                             (std::isfinite(v) ? ok.describe() : std::string("must be a finite number")));
    }
}

}  // namespace amm::motion
