// Backward simulation over the particle filter's history (docs/filter-and-smoothers.md):
// exact FFBSi (Godsill, Doucet & West 2004; thesis Algorithm 2) and a fast
// independent-Metropolis–Hastings backward kernel (Bunch & Godsill 2013;
// Dau & Chopin 2022, "On backward smoothing algorithms", Ann. Statist.).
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
// O(N·T) for the tables plus O(M·(K+1)·T) density evaluations — at N = 5000,
// T = 100, M = 3 FFBSi costs 1.5 M density evaluations (≈ 0.45 s CPU), IMH with
// K = 2 costs 900 evaluations plus 100 tables (≈ 10 ms, almost all of it the
// tables): ≈ 42× faster (apps/amm-bench/smoother_bench.cpp).
// Mixing caveat, measured on the thesis world: the velocity model's transition
// density is much narrower than the filtering spread (Γ's std is 0.01 rad/s), so
// independent proposals from w_t are rarely accepted (≈ 2 % at N = 500, ≈ 0.7 % at
// N = 5000) and IMH then stays close to the genealogy: unbiased in the sense above
// but with the genealogy's path degeneracy (20 trajectories over 60 steps met
// 2.8 distinct particles at the start vs 6.2 for FFBSi). Prefer FFBSi where its
// O(M·N·T) is affordable (N = 500: ≈ 45 ms per 100-step window), or raise K.
// Why the ancestor is a valid start (Dau & Chopin 2022, §3): when the filter
// resampled at step t (multinomially), the ancestor of particle j given x_{t+1}^j
// is itself distributed as B_t, so the IMH output has the law of FFBSi's for every
// K ≥ 0 (averaged over the particle system); with other resampling schemes, or
// at steps without resampling (ancestor = identity, weights carried), the start
// is approximately so and the K MH steps move the draw toward B_t (K → ∞ gives
// FFBSi conditionally on the particle system). The tests check both statements.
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
#include <type_traits>
#include <utility>
#include <vector>

#include <mrpt/random/RandomGenerators.h>

#include "amm/filter/ParticleFilter.h"
#include "amm/motion/MotionParams.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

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
    /// degenerate over long lags (few distinct early paths). Measured on
    /// ini/sonar_circle.ini (6 seeds, 600 particles) FFBSi still did better:
    /// adaptive RMSE 1.7 m against 3.8 m.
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
    /// ffbsi (exact, thesis Algorithm 2) or imh (fast, see the header comment).
    SmootherMethod method = SmootherMethod::Ffbsi;
    /// MH steps K per backward draw of the imh method (≥ 1).
    size_t mh_steps = 2;

    /// Reads keys trajectories, method, mh_steps; throws InputError.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    /// Throws std::invalid_argument if a field is out of range.
    void validate() const;
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
};

/// A window [t0, t1] of absolute steps in a history whose first record is step
/// `first_step` (ParticleFilter::firstHistoryStep()).
struct HistoryWindow
{
    const std::vector<StepRecord>* history = nullptr;
    size_t first_step = 0;
    size_t t0 = 0, t1 = 0;

    /// Checks t0 ≤ t1 and that both lie in the history; throws std::out_of_range.
    HistoryWindow(const std::vector<StepRecord>& h, size_t first, size_t t0_, size_t t1_);
    /// The window [t0, t1] of a filter's history.
    static HistoryWindow of(const ParticleFilter& pf, size_t t0, size_t t1);
    /// The last `steps` transitions ending at the filter's current step (clamped to the history).
    static HistoryWindow last(const ParticleFilter& pf, size_t steps);

    const StepRecord& at(size_t t) const { return (*history)[t - first_step]; }
    size_t length() const { return t1 - t0 + 1; }
};

/// One backward trajectory over [t0, t1]; element k is step t0 + k.
struct SmoothedTrajectory
{
    std::vector<uint32_t> index;      ///< J_t: particle index in the record of step t
    std::vector<motion::Pose2> pose;  ///< x'_t = x_t^{J_t}
};

struct SmootherResult
{
    size_t t0 = 0, t1 = 0;
    std::vector<SmoothedTrajectory> trajectories;
    /// controls[k] = u_{t0+k} (the control into step t0+k); the transition
    /// pose[k−1] → pose[k] uses controls[k], k = 1..T (controls[0] is unused).
    std::vector<motion::Control> controls;
    size_t density_evaluations = 0;
    size_t mh_proposals = 0, mh_accepted = 0;  ///< imh only
    double acceptanceRate() const
    {
        return mh_proposals ? static_cast<double>(mh_accepted) / static_cast<double>(mh_proposals) : 0.0;
    }
};

/// Walker/Vose alias table: O(N) build from log-weights, O(1) draws.
class AliasTable
{
   public:
    /// Builds from (unnormalised) log-weights (NaN counts as −inf); returns false
    /// (table unusable) if every weight is zero.
    bool build(const std::vector<double>& logw);
    uint32_t draw(mrpt::random::CRandomGenerator& rng) const
    {
        const uint32_t i = static_cast<uint32_t>((static_cast<uint64_t>(rng.drawUniform32bit()) * n_) >> 32);
        return rng.drawUniform(0.0, 1.0) < prob_[i] ? i : alias_[i];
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
bool drawFromLogWeights(const std::vector<double>& logw, mrpt::random::CRandomGenerator& rng,
                        std::vector<double>& scratch, uint32_t& out);

namespace detail
{
/// Throws if a record's weights do not match its particles.
void checkRecords(const HistoryWindow& win);

inline void initResult(const HistoryWindow& win, size_t M, SmootherResult& r)
{
    r.t0 = win.t0;
    r.t1 = win.t1;
    r.trajectories.assign(M, {});
    for (auto& tr : r.trajectories)
    {
        tr.index.resize(win.length());
        tr.pose.resize(win.length());
    }
    r.controls.resize(win.length());
    for (size_t k = 0; k < win.length(); ++k) r.controls[k] = win.at(win.t0 + k).u;
    checkRecords(win);
}

[[noreturn]] void failNoWeight(size_t t, const char* what);

/// Draws J_{t1} ~ w_{t1} for every trajectory.
void drawTerminal(const HistoryWindow& win, SmootherResult& r, mrpt::random::CRandomGenerator& rng);
}  // namespace detail

/// FFBSi: M trajectories from the exact backward kernel, O(M·N·T).
/// `logTrans(x_t, x_next, u_next)` returns log f(x_next | x_t, u_next).
///
/// The *K variants take a kernel factory instead: `makeKernel(particles_t, u_{t+1})`
/// returns a callable `(i, x_next) → log f(x_next | x_t^i, u_{t+1})`, built once
/// per step so per-step work (e.g. cos/sin of every particle's yaw) is shared
/// by all M trajectories.
template <class MakeKernel>
SmootherResult ffbsiK(const HistoryWindow& win, size_t M, MakeKernel&& makeKernel,
                      mrpt::random::CRandomGenerator& rng)
{
    SmootherResult r;
    detail::initResult(win, M, r);
    detail::drawTerminal(win, r, rng);
    std::vector<double> lp, scratch;
    for (size_t t = win.t1; t-- > win.t0;)
    {
        const size_t k = t - win.t0;
        const StepRecord& rec = win.at(t);
        const motion::Control& u = win.at(t + 1).u;
        const ParticleSet& ps = rec.particles;
        const size_t N = ps.size();
        lp.resize(N);
        const auto kernel = makeKernel(ps, u);
        for (auto& tr : r.trajectories)
        {
            const motion::Pose2 xn = tr.pose[k + 1];
            for (size_t i = 0; i < N; ++i)
            {
                if (rec.logw[i] == -std::numeric_limits<double>::infinity())
                {
                    lp[i] = rec.logw[i];
                    continue;
                }
                lp[i] = rec.logw[i] + kernel(i, xn);
                ++r.density_evaluations;
            }
            uint32_t j;
            if (!drawFromLogWeights(lp, rng, scratch, j))
                detail::failNoWeight(t, "no particle of this step can reach the smoothed pose of the next step");
            tr.index[k] = j;
            tr.pose[k] = ps.pose(j);
        }
    }
    return r;
}

/// IMH backward kernel: M trajectories, K ≥ 1 MH steps per backward draw,
/// each started from the genealogy ancestor. O(N·T + M·(K+1)·T).
template <class MakeKernel>
SmootherResult imhBackwardK(const HistoryWindow& win, size_t M, size_t K, MakeKernel&& makeKernel,
                            mrpt::random::CRandomGenerator& rng)
{
    constexpr double kNegInf = -std::numeric_limits<double>::infinity();
    SmootherResult r;
    detail::initResult(win, M, r);
    detail::drawTerminal(win, r, rng);
    AliasTable alias;
    for (size_t t = win.t1; t-- > win.t0;)
    {
        const size_t k = t - win.t0;
        const StepRecord& rec = win.at(t);
        const StepRecord& next = win.at(t + 1);
        const motion::Control& u = next.u;
        const ParticleSet& ps = rec.particles;
        if (!alias.build(rec.logw)) detail::failNoWeight(t, "every filtering weight is zero");
        const auto kernel = makeKernel(ps, u);
        for (auto& tr : r.trajectories)
        {
            const motion::Pose2 xn = tr.pose[k + 1];
            const uint32_t jn = tr.index[k + 1];
            uint32_t j = jn < next.ancestors.size() ? next.ancestors[jn] : alias.draw(rng);
            if (j >= ps.size()) detail::failNoWeight(t + 1, "ancestor index out of range of the previous step");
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
                if (lfp >= lf || std::log(rng.drawUniform(0.0, 1.0)) < lfp - lf)
                {
                    j = jp;
                    lf = lfp;
                    ++r.mh_accepted;
                }
            }
            if (K > 0 && lf == kNegInf)
                detail::failNoWeight(t, "the MH chain found no particle that can reach the smoothed pose of the next step");
            tr.index[k] = j;
            tr.pose[k] = ps.pose(j);
        }
    }
    return r;
}

namespace detail
{
/// Kernel factory over a plain transition log-density `logTrans(x_t, x_next, u)`.
template <class LogTrans>
auto pointwiseKernel(LogTrans& logTrans)
{
    return [&logTrans](const ParticleSet& ps, const motion::Control& u) {
        return [&logTrans, &ps, u](size_t i, const motion::Pose2& xn) { return logTrans(ps.pose(i), xn, u); };
    };
}
}  // namespace detail

/// FFBSi with a plain transition log-density `logTrans(x_t, x_next, u_next)`.
template <class LogTrans>
SmootherResult ffbsi(const HistoryWindow& win, size_t M, LogTrans&& logTrans, mrpt::random::CRandomGenerator& rng)
{
    return ffbsiK(win, M, detail::pointwiseKernel(logTrans), rng);
}

/// IMH with a plain transition log-density `logTrans(x_t, x_next, u_next)`.
template <class LogTrans>
SmootherResult imhBackward(const HistoryWindow& win, size_t M, size_t K, LogTrans&& logTrans,
                           mrpt::random::CRandomGenerator& rng)
{
    return imhBackwardK(win, M, K, detail::pointwiseKernel(logTrans), rng);
}

/// Runs the configured method with a generic transition log-density.
template <class LogTrans,
          class = std::enable_if_t<std::is_invocable_r_v<double, LogTrans&, const motion::Pose2&,
                                                         const motion::Pose2&, const motion::Control&>>>
SmootherResult backwardSmooth(const HistoryWindow& win, const BackwardSmootherConfig& cfg,
                              LogTrans&& logTrans, mrpt::random::CRandomGenerator& rng)
{
    cfg.validate();
    if (cfg.method == SmootherMethod::Ffbsi) return ffbsi(win, cfg.trajectories, logTrans, rng);
    if (cfg.method == SmootherMethod::Genealogy) return imhBackward(win, cfg.trajectories, 0, logTrans, rng);
    return imhBackward(win, cfg.trajectories, cfg.mh_steps, logTrans, rng);
}

/// Convenience: the density of `params.model` — the velocity model's
/// two-branch VelocityModel::logDensity, or OdometryModel::logDensity.
SmootherResult backwardSmooth(const HistoryWindow& win, const BackwardSmootherConfig& cfg,
                              const motion::MotionParams& params, mrpt::random::CRandomGenerator& rng);

}  // namespace amm::filter
