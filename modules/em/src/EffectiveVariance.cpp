#include "amm/em/EffectiveVariance.h"

#include <sstream>

#include "amm/config/IniReader.h"
#include "amm/em/ChannelLikelihood.h"

namespace amm::em
{
std::array<double, motion::kChannels> EffectiveVariance::all(const motion::NoiseTable& t, const motion::Regressor& r)
{
    return {t.variance(0, r), t.variance(1, r), t.variance(2, r)};
}

double EffectiveVariance::empirical(const ChannelRows& rows, double b)
{
    return ChannelLikelihood(rows).meanSquaredError(b);
}

std::string EffectiveVariance::describe(const motion::NoiseTable& t, const motion::NoiseNames& names,
                                        const motion::Regressor& r)
{
    std::ostringstream o;
    const auto s = all(t, r);
    for (int c = 0; c < motion::kChannels; ++c)
        o << (c ? "  " : "") << "s_" << names.channel[c] << "(" << names.regressor[0] << "="
          << config::formatDouble(r.r1) << ", " << names.regressor[1] << "=" << config::formatDouble(r.r2)
          << ") = " << config::formatDouble(s[c]);
    return o.str();
}

}  // namespace amm::em
