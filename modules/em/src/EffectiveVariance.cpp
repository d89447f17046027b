#include "amm/em/EffectiveVariance.h"

#include <sstream>

#include "amm/em/ChannelLikelihood.h"
#include "amm/config/IniReader.h"

namespace amm::em
{
double EffectiveVariance::of(const motion::MotionParams& p, motion::Channel c, double v, double w)
{
    return p.variance(c, v, w);
}

std::array<double, motion::kNumChannels> EffectiveVariance::all(const motion::MotionParams& p,
                                                                double v, double w)
{
    return {of(p, motion::Channel::V, v, w), of(p, motion::Channel::W, v, w),
            of(p, motion::Channel::G, v, w)};
}

double EffectiveVariance::empirical(const MStepData& data, motion::Channel c, double b)
{
    return ChannelLikelihood(data, c).meanSquaredError(b);
}

std::string EffectiveVariance::describe(const motion::MotionParams& p, double v, double w)
{
    std::ostringstream o;
    const auto s = all(p, v, w);
    for (int ci = 0; ci < motion::kNumChannels; ++ci)
        o << (ci ? "  " : "") << "s_" << motion::channelName(static_cast<motion::Channel>(ci))
          << "(v=" << config::formatDouble(v) << ", w=" << config::formatDouble(w)
          << ") = " << config::formatDouble(s[ci]);
    return o.str();
}

}  // namespace amm::em
