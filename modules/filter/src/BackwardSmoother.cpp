#include "amm/filter/BackwardSmoother.h"

#include <optional>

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
    ini.claimSection(s);
    trajectories = static_cast<size_t>(ini.getInt(s, "trajectories", static_cast<long long>(trajectories), 1, 1'000'000));
    method = ini.getEnum(s, "method", method, {{"ffbsi", SmootherMethod::Ffbsi}, {"imh", SmootherMethod::Imh}, {"genealogy", SmootherMethod::Genealogy}});
    mh_steps = static_cast<size_t>(ini.getInt(s, "mh_steps", static_cast<long long>(mh_steps), 1, 1'000'000));
}

void BackwardSmootherConfig::validate() const
{
    if (trajectories < 1) throw std::invalid_argument("BackwardSmootherConfig: trajectories must be >= 1");
    if (mh_steps < 1) throw std::invalid_argument("BackwardSmootherConfig: mh_steps must be >= 1");
}

void BackwardSmootherConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "trajectories", trajectories);
    o.set(s, "method", smootherMethodName(method));
    o.set(s, "mh_steps", mh_steps);
}

HistoryWindow::HistoryWindow(const std::vector<StepRecord>& h, size_t first, size_t t0_, size_t t1_)
    : history(&h), first_step(first), t0(t0_), t1(t1_)
{
    if (h.empty()) throw std::out_of_range("HistoryWindow: the history is empty (FilterConfig::keep_history off?)");
    const size_t last = first + h.size() - 1;
    if (t0 > t1 || t0 < first || t1 > last)
        throw std::out_of_range("HistoryWindow: window [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                "] is not inside the history [" + std::to_string(first) + ", " +
                                std::to_string(last) + "]");
}

HistoryWindow HistoryWindow::of(const ParticleFilter& pf, size_t t0, size_t t1)
{
    return HistoryWindow(pf.history(), pf.firstHistoryStep(), t0, t1);
}

HistoryWindow HistoryWindow::last(const ParticleFilter& pf, size_t steps)
{
    const auto& h = pf.history();
    const size_t first = pf.firstHistoryStep();
    const size_t t1 = first + (h.empty() ? 0 : h.size() - 1);
    const size_t t0 = t1 - std::min(steps, t1 - first);
    return HistoryWindow(h, first, t0, t1);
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

bool drawFromLogWeights(const std::vector<double>& logw, mrpt::random::CRandomGenerator& rng,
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
    const double target = rng.drawUniform(0.0, 1.0) * s;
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

void checkRecords(const HistoryWindow& win)
{
    for (size_t t = win.t0; t <= win.t1; ++t)
    {
        const StepRecord& rec = win.at(t);
        if (rec.logw.size() != rec.particles.size() || rec.particles.size() == 0)
            throw std::runtime_error("backward smoother: step " + std::to_string(t) + ": record has " +
                                     std::to_string(rec.logw.size()) + " weights for " +
                                     std::to_string(rec.particles.size()) + " particles");
    }
}

void drawTerminal(const HistoryWindow& win, SmootherResult& r, mrpt::random::CRandomGenerator& rng)
{
    const StepRecord& rec = win.at(win.t1);
    AliasTable alias;
    if (!alias.build(rec.logw)) failNoWeight(win.t1, "every filtering weight is zero");
    const size_t k = win.t1 - win.t0;
    for (auto& tr : r.trajectories)
    {
        const uint32_t j = alias.draw(rng);
        tr.index[k] = j;
        tr.pose[k] = rec.particles.pose(j);
    }
}
}  // namespace detail

namespace
{
/// Per step: the prepared density for u_{t+1} (motion::TransitionDensity or
/// motion::OdometryDensity) and cos/sin of every particle's yaw, shared by all
/// M trajectories.
template <class Density>
struct CachedKernel
{
    const ParticleSet* ps;
    Density f;
    std::vector<double> c, s;
    double operator()(size_t i, const motion::Pose2& xn) const { return f(ps->pose(i), c[i], s[i], xn); }
};

template <class Density>
SmootherResult smoothWith(const HistoryWindow& win, const BackwardSmootherConfig& cfg,
                          const motion::MotionParams& params, mrpt::random::CRandomGenerator& rng)
{
    auto makeKernel = [&params](const ParticleSet& ps, const motion::Control& u) {
        CachedKernel<Density> k{&ps, Density(u, params), {}, {}};
        k.c.resize(ps.size());
        k.s.resize(ps.size());
        for (size_t i = 0; i < ps.size(); ++i)
        {
            k.c[i] = std::cos(ps.yaw[i]);
            k.s[i] = std::sin(ps.yaw[i]);
        }
        return k;
    };
    if (cfg.method == SmootherMethod::Ffbsi) return ffbsiK(win, cfg.trajectories, makeKernel, rng);
    if (cfg.method == SmootherMethod::Genealogy) return imhBackwardK(win, cfg.trajectories, 0, makeKernel, rng);
    return imhBackwardK(win, cfg.trajectories, cfg.mh_steps, makeKernel, rng);
}
}  // namespace

SmootherResult backwardSmooth(const HistoryWindow& win, const BackwardSmootherConfig& cfg,
                              const motion::MotionParams& params, mrpt::random::CRandomGenerator& rng)
{
    cfg.validate();
    if (params.model == motion::MotionModel::Odometry)
        return smoothWith<motion::OdometryDensity>(win, cfg, params, rng);
    return smoothWith<motion::TransitionDensity>(win, cfg, params, rng);
}

}  // namespace amm::filter
