#include "amm/filter/BackwardSmoother.h"

#include <algorithm>

#include "amm/config/IniReader.h"

namespace amm::filter
{
const char* smootherMethodName(SmootherMethod m)
{
    switch (m)
    {
        case SmootherMethod::Ffbsi: return "ffbsi";
        case SmootherMethod::Imh: return "imh";
        case SmootherMethod::Genealogy: return "genealogy";
    }
    return "?";
}

void BackwardSmootherConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const BackwardSmootherConfig before = *this;
    try
    {
        ini.claimSection(s);
        trajectories = static_cast<size_t>(ini.getInt(s, "trajectories", static_cast<long long>(trajectories)));
        method = ini.getEnum(s, "method", method,
                             {{"ffbsi", SmootherMethod::Ffbsi}, {"imh", SmootherMethod::Imh}, {"genealogy", SmootherMethod::Genealogy}});
        mh_steps = static_cast<size_t>(ini.getInt(s, "mh_steps", static_cast<long long>(mh_steps)));
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void BackwardSmootherConfig::validate(const std::string& where, const std::string& s,
                                      const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    check.range("trajectories", static_cast<long long>(trajectories), 1, 1'000'000);
    check.range("mh_steps", static_cast<long long>(mh_steps), 1, 1'000'000);
}

void BackwardSmootherConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "trajectories", trajectories);
    o.set(s, "method", smootherMethodName(method));
    o.set(s, "mh_steps", mh_steps);
}

bool AliasTable::build(const std::vector<double>& logw)
{
    // Vose (1991): split the columns into under- and over-full, pair them up.
    n_ = logw.size();
    if (n_ == 0 || n_ > 0xffffffffull) throw std::runtime_error("AliasTable: need 1 .. 2^32−1 weights");
    double mx = -std::numeric_limits<double>::infinity();
    for (double l : logw)
        if (l > mx) mx = l;  // NaN compares false and is ignored
    if (!(mx > -std::numeric_limits<double>::infinity())) return false;
    scratch_.resize(n_);
    double sum = 0;
    for (size_t i = 0; i < n_; ++i)
    {
        const double w = std::isnan(logw[i]) ? 0.0 : std::exp(logw[i] - mx);
        scratch_[i] = w;
        sum += w;
    }
    const double scale = static_cast<double>(n_) / sum;
    prob_.resize(n_);
    alias_.resize(n_);
    small_.clear();
    large_.clear();
    for (size_t i = 0; i < n_; ++i)
    {
        scratch_[i] *= scale;
        (scratch_[i] < 1.0 ? small_ : large_).push_back(static_cast<uint32_t>(i));
    }
    while (!small_.empty() && !large_.empty())
    {
        const uint32_t s = small_.back(), l = large_.back();
        small_.pop_back();
        prob_[s] = scratch_[s];
        alias_[s] = l;
        scratch_[l] = (scratch_[l] + scratch_[s]) - 1.0;
        if (scratch_[l] < 1.0)
        {
            large_.pop_back();
            small_.push_back(l);
        }
    }
    // Leftovers are full columns up to rounding.
    for (uint32_t i : large_) prob_[i] = 1.0, alias_[i] = i;
    for (uint32_t i : small_) prob_[i] = 1.0, alias_[i] = i;
    return true;
}

bool drawFromLogWeights(const std::vector<double>& logw, Rng& rng,
                        std::vector<double>& cum, uint32_t& out)
{
    const size_t N = logw.size();
    double mx = -std::numeric_limits<double>::infinity();
    for (double l : logw)
        if (l > mx) mx = l;
    if (!(mx > -std::numeric_limits<double>::infinity())) return false;
    cum.resize(N);
    double s = 0;
    for (size_t i = 0; i < N; ++i)
    {
        const double l = logw[i];
        s += (l == l) ? std::exp(l - mx) : 0.0;
        cum[i] = s;
    }
    const double target = rng.uniform() * s;
    size_t j = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), target) - cum.begin());
    if (j >= N) j = N - 1;
    // Never return a zero-weight index (possible only through rounding at the ends).
    while (j > 0 && cum[j] == cum[j - 1]) --j;
    out = static_cast<uint32_t>(j);
    return true;
}

namespace detail
{
void failNoWeight(size_t t, const char* what)
{
    throw std::runtime_error("backward smoother: step " + std::to_string(t) + ": " + what);
}

void checkRecord(size_t t, size_t weights, size_t particles)
{
    if (weights != particles || particles == 0)
        throw std::runtime_error("backward smoother: step " + std::to_string(t) + ": record has " +
                                 std::to_string(weights) + " weights for " + std::to_string(particles) + " particles");
}
}  // namespace detail

}  // namespace amm::filter
