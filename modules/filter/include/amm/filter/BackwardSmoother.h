// Backward simulation over the particle filter's history (docs/filter-and-smoothers.md):
// exact FFBSi (Godsill, Doucet & West 2004; thesis Algorithm 2) and a fast
// independent-Metropolis–Hastings backward kernel (Bunch & Godsill 2013;
// Dau & Chopin 2022, "On backward smoothing algorithms", Ann. Statist.).
//
// Written once for any model M that provides M::State, M::Particles
// (with size()), M::Control, M::Noise, M::state(particles, i) and M::Kernel,
// constructed from (particles of step t, u_{t+1}, θ), whose (i, x') returns
// log f(x' | x_t^i, u_{t+1}) (docs/filter-and-smoothers.md#motion-models). The
// planar motion models are such models; so is the 1-D linear-Gaussian model
// the tests check against the Kalman smoother.
//
// Glossary
//   x_t^i, w_t^i      particle i of the history record at step t and its normalised
//                     filtering weight (after the observation, before resampling)
//   a_{t+1}^j         ancestor of particle j of step t+1 in step t (StepRecord::ancestors)
//   f(x'|x, u)        transition density p(x_{t+1} = x' | x_t = x, u_{t+1})
//   M                 number of backward trajectories; N particles; T = t1 − t0 steps
//   J_t, x'_t         index and pose of one backward trajectory at step t
//
// Both methods draw J_{t1} ~ w_{t1}, then for t = t1−1 … t0 draw J_t from the
// backward kernel  B_t(i) ∝ w_t^i · f(x'_{t+1} | x_t^i, u_{t+1}).
//
// FFBSi draws from B_t exactly: N density evaluations per draw, O(M·N·T).
//
// IMH: the chain on {1..N} starts at the genealogy ancestor J_t⁰ = a_{t+1}^{J_{t+1}}
// and runs K Metropolis–Hastings steps proposing i' ~ w_t (independent of the
// current state) and accepting with probability min(1, f(x'_{t+1}|x_t^{i'}) /
// f(x'_{t+1}|x_t^{J})); B_t is its invariant law (the w_t's cancel). Proposals come
// from a Walker/Vose alias table of w_t built once per step in O(N) and shared by
// all M trajectories; each proposal is then O(1) (two uniforms). Cost:
// O(N·T) for the tables plus O(M·(K+1)·T) density evaluations, against FFBSi's
// O(M·N·T); apps/amm-bench/smoother_bench.cpp measures both (README,
// "Measured figures").
// Mixing caveat: the velocity model's transition density is much narrower than
// the filtering spread (Γ's std is 0.01 rad/s), so independent proposals from
// w_t are rarely accepted and IMH then stays close to the genealogy, with its
// path degeneracy. Prefer FFBSi where its O(M·N·T) is affordable, or raise K.
// Why the ancestor is a valid start (Dau & Chopin 2022, §3): when the filter
// resampled at step t multinomially and moved the particles with the model
// itself (a bootstrap proposal), the ancestor of particle j given x_{t+1}^j is
// distributed as B_t, so the IMH output has the law of FFBSi's for every K ≥ 0
// (averaged over the particle system). With other resampling schemes, at steps
// without resampling (ancestor = identity, weights carried), or with the
// defensive-mixture proposal (the ancestor's law is then ∝ w·q, not ∝ w·f), the
// start is only approximately so and the K MH steps move the draw toward B_t
// (K → ∞ gives FFBSi conditionally on the particle system).
//
// Why not the rejection sampler of Douc, Garivier, Moulines & Olsson (2011): it
// needs a bound f(x'|x, u) ≤ C over x, and the velocity model's density contains
// |det J| = 2·g(φ/2)/(c·Δt³), which grows like 1/c as the chord c → 0 (a particle
// x_t^i lying on top of x'_{t+1}); no finite global C exists, and a per-step bound
// would need an O(N) scan per draw. The IMH kernel needs no bound.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/filter/ParticleFilter.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::filter
{
enum class SmootherMethod
{
    Ffbsi,  ///< exact backward simulation, O(M·N·T)
    Imh,    ///< independent-MH backward kernel from the genealogy ancestor, O(N·T + M·K·T)
    /// The filter's own paths: each trajectory follows the ancestors of a final
    /// particle drawn by weight (imh with K = 0), O(M·T). Consistent in path
    /// space also when the likelihood depends on a particle's whole path (the
    /// sonar landmarks are kept per particle, DynamicLandmarkMap.h), where a
    /// backward kernel joins a particle to a past whose map it never had; but
    /// degenerate over long lags (few distinct early paths).
    Genealogy
};
/// INI / output name: "ffbsi", "imh", "genealogy".
const char* smootherMethodName(SmootherMethod m);

/// Options of the backward smoother: INI section [smoother].
struct BackwardSmootherConfig
{
    static constexpr const char* kSection = "smoother";

    /// Number of backward trajectories M (thesis: 3).
    size_t trajectories = 3;
    /// ffbsi (exact, thesis Algorithm 2), imh (fast, see the header comment) or genealogy.
    SmootherMethod method = SmootherMethod::Ffbsi;
    /// MH steps K per backward draw of the imh method (≥ 1).
    size_t mh_steps = 2;

    /// Reads keys trajectories, method, mh_steps and validates them.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    /// Throws InputError "<where>: [section] key = value: must be …".
    void validate(const std::string& where = "BackwardSmootherConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
};

/// A window [t0, t1] of absolute steps in a history of records (StepRecord)
/// whose first record is step `first_step`.
template <class Record>
struct HistoryWindow
{
    const std::vector<Record>* history = nullptr;
    size_t first_step = 0;
    size_t t0 = 0, t1 = 0;

    /// Checks t0 ≤ t1 and that both lie in the history; throws std::out_of_range.
    HistoryWindow(const std::vector<Record>& h, size_t first, size_t t0_, size_t t1_)
        : history(&h), first_step(first), t0(t0_), t1(t1_)
    {
        if (h.empty()) throw std::out_of_range("HistoryWindow: the history is empty (FilterConfig::keep_history off?)");
        const size_t last = first + h.size() - 1;
        if (t0 > t1 || t0 < first || t1 > last)
            throw std::out_of_range("HistoryWindow: window [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                    "] is not inside the history [" + std::to_string(first) + ", " +
                                    std::to_string(last) + "]");
    }
    const Record& at(size_t t) const { return (*history)[t - first_step]; }
    size_t length() const { return t1 - t0 + 1; }
};

/// The window [t0, t1] of a filter's history.
template <class Filter>
HistoryWindow<typename Filter::Record> windowOf(const Filter& pf, size_t t0, size_t t1)
{
    return {pf.history(), pf.firstHistoryStep(), t0, t1};
}
/// The last `steps` transitions ending at the filter's current step (clamped to the history).
template <class Filter>
HistoryWindow<typename Filter::Record> lastWindow(const Filter& pf, size_t steps)
{
    const size_t first = pf.firstHistoryStep();
    const size_t t1 = first + (pf.history().empty() ? 0 : pf.history().size() - 1);
    return {pf.history(), first, t1 - std::min(steps, t1 - first), t1};
}

/// One backward trajectory over [t0, t1]; element k is step t0 + k.
template <class State>
struct SmoothedTrajectory
{
    std::vector<uint32_t> index;  ///< J_t: particle index in the record of step t
    std::vector<State> pose;      ///< x'_t = x_t^{J_t}
};

template <class State, class Control>
struct SmootherResult
{
    size_t t0 = 0, t1 = 0;
    std::vector<SmoothedTrajectory<State>> trajectories;
    /// controls[k] = u_{t0+k} (the control into step t0+k); the transition
    /// pose[k−1] → pose[k] uses controls[k], k = 1..T (controls[0] is unused).
    std::vector<Control> controls;
    size_t density_evaluations = 0;
    size_t mh_proposals = 0, mh_accepted = 0;  ///< imh only
    double acceptanceRate() const
    {
        return mh_proposals ? static_cast<double>(mh_accepted) / static_cast<double>(mh_proposals) : 0.0;
    }
};

/// The result type of smoothing model M's records.
template <class Model>
using SmootherResultOf = SmootherResult<typename Model::State, typename Model::Control>;

/// Walker/Vose alias table: O(N) build from log-weights, O(1) draws.
class AliasTable
{
   public:
    /// Builds from (unnormalised) log-weights (NaN counts as −inf); returns false
    /// (table unusable) if every weight is zero.
    bool build(const std::vector<double>& logw);
    uint32_t draw(Rng& rng) const
    {
        const uint32_t i = rng.index(n_);
        return rng.uniform() < prob_[i] ? i : alias_[i];
    }
    size_t size() const { return n_; }

   private:
    uint64_t n_ = 0;
    std::vector<double> prob_;
    std::vector<uint32_t> alias_;
    std::vector<double> scratch_;
    std::vector<uint32_t> small_, large_;
};

/// Draws an index with probability ∝ exp(logw[i]) by inversion, O(N). Returns
/// false if every entry is −inf (or NaN).
bool drawFromLogWeights(const std::vector<double>& logw, Rng& rng, std::vector<double>& scratch, uint32_t& out);

namespace detail
{
[[noreturn]] void failNoWeight(size_t t, const char* what);
/// Throws if a record's weights do not match its particles.
void checkRecord(size_t t, size_t weights, size_t particles);

template <class Model, class Record>
SmootherResultOf<Model> initResult(const HistoryWindow<Record>& win, size_t M)
{
    SmootherResultOf<Model> r;
    r.t0 = win.t0;
    r.t1 = win.t1;
    r.trajectories.assign(M, {});
    for (auto& tr : r.trajectories)
    {
        tr.index.resize(win.length());
        tr.pose.resize(win.length());
    }
    r.controls.resize(win.length());
    for (size_t t = win.t0; t <= win.t1; ++t)
    {
        const Record& rec = win.at(t);
        checkRecord(t, rec.logw.size(), rec.particles.size());
        r.controls[t - win.t0] = rec.u;
    }
    return r;
}

/// Draws J_{t1} ~ w_{t1} for every trajectory.
template <class Model, class Record>
void drawTerminal(const HistoryWindow<Record>& win, SmootherResultOf<Model>& r, Rng& rng)
{
    const Record& rec = win.at(win.t1);
    AliasTable alias;
    if (!alias.build(rec.logw)) failNoWeight(win.t1, "every filtering weight is zero");
    const size_t k = win.t1 - win.t0;
    for (auto& tr : r.trajectories)
    {
        const uint32_t j = alias.draw(rng);
        tr.index[k] = j;
        tr.pose[k] = Model::state(rec.particles, j);
    }
}
}  // namespace detail

/// FFBSi: M trajectories from the exact backward kernel, O(M·N·T).
template <class Model, class Record>
SmootherResultOf<Model> ffbsi(const HistoryWindow<Record>& win, size_t M, const typename Model::Noise& theta, Rng& rng)
{
    auto r = detail::initResult<Model>(win, M);
    detail::drawTerminal<Model>(win, r, rng);
    std::vector<double> lp, scratch;
    for (size_t t = win.t1; t-- > win.t0;)
    {
        const size_t k = t - win.t0;
        const Record& rec = win.at(t);
        const size_t N = rec.particles.size();
        lp.resize(N);
        const typename Model::Kernel kernel(rec.particles, win.at(t + 1).u, theta);
        for (auto& tr : r.trajectories)
        {
            const auto xn = tr.pose[k + 1];
            for (size_t i = 0; i < N; ++i)
            {
                if (rec.logw[i] == kNegInf)
                {
                    lp[i] = kNegInf;
                    continue;
                }
                lp[i] = rec.logw[i] + kernel(i, xn);
                ++r.density_evaluations;
            }
            uint32_t j;
            if (!drawFromLogWeights(lp, rng, scratch, j))
                detail::failNoWeight(t, "no particle of this step can reach the smoothed pose of the next step");
            tr.index[k] = j;
            tr.pose[k] = Model::state(rec.particles, j);
        }
    }
    return r;
}

/// IMH backward kernel: M trajectories, K MH steps per backward draw, each
/// started from the genealogy ancestor (K = 0: the genealogy itself).
/// O(N·T + M·(K+1)·T).
template <class Model, class Record>
SmootherResultOf<Model> imhBackward(const HistoryWindow<Record>& win, size_t M, size_t K,
                                    const typename Model::Noise& theta, Rng& rng)
{
    auto r = detail::initResult<Model>(win, M);
    detail::drawTerminal<Model>(win, r, rng);
    AliasTable alias;
    for (size_t t = win.t1; t-- > win.t0;)
    {
        const size_t k = t - win.t0;
        const Record& rec = win.at(t);
        const Record& next = win.at(t + 1);
        if (!alias.build(rec.logw)) detail::failNoWeight(t, "every filtering weight is zero");
        const typename Model::Kernel kernel(rec.particles, next.u, theta);
        for (auto& tr : r.trajectories)
        {
            const auto xn = tr.pose[k + 1];
            const uint32_t jn = tr.index[k + 1];
            uint32_t j = jn < next.ancestors.size() ? next.ancestors[jn] : alias.draw(rng);
            if (j >= rec.particles.size()) detail::failNoWeight(t + 1, "ancestor index out of range of the previous step");
            if (rec.logw[j] == kNegInf) j = alias.draw(rng);  // defensive: weightless ancestor
            double lf = 0;
            if (K > 0)
            {
                lf = kernel(j, xn);
                ++r.density_evaluations;
            }
            for (size_t s = 0; s < K; ++s)
            {
                const uint32_t jp = alias.draw(rng);
                ++r.mh_proposals;
                if (jp == j)
                {
                    ++r.mh_accepted;
                    continue;
                }
                const double lfp = kernel(jp, xn);
                ++r.density_evaluations;
                if (lfp == kNegInf) continue;
                // accept with probability min(1, f'/f); −inf current always moves
                if (lfp >= lf || std::log(rng.uniform()) < lfp - lf)
                {
                    j = jp;
                    lf = lfp;
                    ++r.mh_accepted;
                }
            }
            if (K > 0 && lf == kNegInf)
                detail::failNoWeight(t, "the MH chain found no particle that can reach the smoothed pose of the next step");
            tr.index[k] = j;
            tr.pose[k] = Model::state(rec.particles, j);
        }
    }
    return r;
}

/// Runs the configured method on model M's records.
template <class Model, class Record>
SmootherResultOf<Model> backwardSmooth(const HistoryWindow<Record>& win, const BackwardSmootherConfig& cfg,
                                       const typename Model::Noise& theta, Rng& rng)
{
    cfg.validate();
    switch (cfg.method)
    {
        case SmootherMethod::Ffbsi: return ffbsi<Model>(win, cfg.trajectories, theta, rng);
        case SmootherMethod::Genealogy: return imhBackward<Model>(win, cfg.trajectories, 0, theta, rng);
        case SmootherMethod::Imh: break;
    }
    return imhBackward<Model>(win, cfg.trajectories, cfg.mh_steps, theta, rng);
}

/// The same over a filter's history window, with the filter's model.
template <class Filter>
SmootherResultOf<typename Filter::Model> smoothWindow(const Filter& pf, size_t t0, size_t t1,
                                                      const BackwardSmootherConfig& cfg,
                                                      const typename Filter::Noise& theta, Rng& rng)
{
    return backwardSmooth<typename Filter::Model>(windowOf(pf, t0, t1), cfg, theta, rng);
}

}  // namespace amm::filter
