// Expectation–Maximisation of the motion-noise parameters (docs/em.md).
//
//   E-step: backward simulation of M trajectories from the particle filter's
//           history (filter::backwardSmooth, density under the current θ)
//   M-step: em::MStep on the branch-weighted motion errors of those trajectories
//
// Written once for any motion model of the filter (templates over Motion);
// batchEm runs the filter through a callback, so EM knows nothing of datasets
// or sensors.
//
// Two ways to run it:
//   OnlineEm — during a run, every `every` steps: backward-simulate M
//              trajectories over the last `lag` steps (fixed-lag smoothing);
//              the transitions that have become `lag` steps old are committed
//              to a sliding window holding the last `window` steps; then
//              `iterations` M-steps over the window plus the newest, not yet
//              committed steps (branch weights recomputed under the current θ;
//              with iterations > 1 the lag is re-smoothed under the new θ),
//              warm-started from the current θ. The filter
//              continues with the new θ. History, lag and window are bounded,
//              so the cost per step does not grow with the mission's length.
//              Statistics committed earlier were smoothed under the θ of their
//              time, as in online EM by stochastic approximation; every
//              `resmooth_every` steps the whole window is re-smoothed under the
//              current θ (a full EM iteration on the window).
//   batchEm  — over a whole dataset: filter with θ, smooth the whole history,
//              M-step, repeat until the filter's log-evidence stops improving.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "amm/config/IniReader.h"
#include "amm/core/Log.h"
#include "amm/em/MStep.h"
#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/ParticleFilter.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::em
{
/// [em]
struct EmConfig
{
    static constexpr const char* kSection = "em";

    /// Online: run an update every `every` filter steps (thesis: every step).
    size_t every = 1;
    /// Online: length L of the sliding window of committed steps the M-step uses.
    size_t window = 60;
    /// Online: smoothing lag [steps]: a transition is committed once `lag`
    /// later observations have been smoothed into it.
    size_t lag = 10;
    /// Online: EM iterations per update (each re-smooths the lag under the new θ).
    size_t iterations = 1;
    /// Online: every this many steps the whole window is re-smoothed under the
    /// current θ and replaces the committed statistics (a full EM iteration on
    /// the window; 0 = never). Between these, statistics committed under older
    /// θ slow the approach to a new noise level down.
    size_t resmooth_every = 3;
    /// Batch: over-relaxation ω of each EM iteration in log space,
    /// log a ← log a + ω·(log M(a) − log a) (ω = 1: plain EM). EM is slow here
    /// (docs/em.md#why-em-is-slow-here: much of the information on the motion
    /// noise is missing); ω > 1 extrapolates along the EM direction.
    double overrelax = 1.0;
    /// Online: first step whose transitions are committed (lets the filter
    /// converge from a uniform start before its history is trusted).
    size_t start_step = 20;
    /// Online: committed steps needed before the first M-step.
    size_t min_steps = 10;
    /// Online: steps of the window at which some sensor weighed the particles
    /// needed for an M-step; with fewer the window says nothing about the
    /// noise and θ is left as it is (0 = no such condition). Sparse sensors
    /// (sonar landmarks between revisits) otherwise let Monte-Carlo EM drift.
    size_t min_observed_steps = 0;
    /// Online: forgetting factor ρ ∈ [0, 1) per step of the transitions that
    /// have left the window (docs/em.md#memory-beyond-the-window). They stay in
    /// the M-step, frozen as smoothed when they left, with weight ρ^age: the
    /// information of the past as the prior of the window, ≈ ρ/(1 − ρ) more
    /// steps. An alarm of the change detector forgets them. 0 = off.
    double memory = 0;

    /// Batch: maximum EM iterations and the stopping rule on the per-step
    /// log-evidence change.
    size_t batch_iterations = 15;
    double batch_tolerance = 1e-3;
    /// Batch: steps at the start of the mission left out of the M-step.
    size_t batch_burn_in = 20;
    /// Batch: smoothed trajectories the standard errors of the kept estimate
    /// come from (one more filter pass with it, then this many trajectories;
    /// 0 = the kept pass's own, at most 64). The observed information is a
    /// difference of two Monte Carlo averages: with tens of trajectories it is
    /// often not positive definite, and a coefficient is then reported undetermined.
    size_t batch_information_trajectories = 200;

    /// Online: step size ω of each online update in log a (stochastic
    /// approximation with over-relaxation, docs/em.md#online-em):
    /// log a ← log a + ω·(log a_M − log a), b ← b + ω·(b_M − b); 1 = plain EM.
    double step_size = 1.0;
    /// Online: CUSUM change detection on the filter's predictive likelihood
    /// (docs/em.md#change-detection): CUSUMs of the log ratio of the one-step
    /// predictive likelihoods under s_c·κ^j and s_c/κ^j against θ. Off by
    /// default (the odometry model is not tuned for it); the thesis INIs turn
    /// it on with step_size 1.5.
    bool change_detection = false;
    /// κ: variance factor of the alternatives (> 1): s_c·κ^j and s_c/κ^j, j = 1..change_levels.
    double change_inflation = 2.0;
    size_t change_levels = 4;
    /// h: a CUSUM above this raises an alarm [nats].
    double change_threshold = 5.0;
    /// After an alarm the window restarts at this many steps and grows by one
    /// per step back to `window`.
    size_t change_window = 10;
    /// After an alarm θ also jumps to the alternative with the largest CUSUM.
    bool change_jump = true;
    /// Online: learn the range sensor's noise with the motion noise
    /// (docs/em.md#learning-the-sensor-noise): at every update σ_r² is the mean
    /// squared range residual of the smoothed poses over the window (the M-step
    /// of the Gaussian range model; the poses carry the motion noise, the
    /// residuals the sensor's), and the filter weighs with the new σ_r from the
    /// next step on. Needs beacon ranges with the Gaussian model, or
    /// range–bearing measurements (their range std).
    bool learn_range_noise = false;
    /// Lower bound of the learned range std [m] (> 0).
    double range_std_min_m = 0.05;
    /// Online: learn the bearing std of range–bearing measurements the same
    /// way (σ_b² = mean squared wrapped bearing residual over the window).
    bool learn_bearing_noise = false;
    /// Lower bound of the learned bearing std [deg] (> 0).
    double bearing_std_min_deg = 0.05;

    /// Reads [section] and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [em] key = value: must be …".
    void validate(const std::string& where = "EmConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// One online update, for traces and reports.
struct UpdateReport
{
    size_t step = 0;                ///< filter step after which it ran
    size_t lag_t0 = 0, lag_t1 = 0;  ///< smoothed steps
    size_t window_first = 0;        ///< oldest committed step in the window
    size_t transitions = 0;         ///< samples the M-step used
    MStepResult mstep;
};

/// Over-relaxed EM update from `prev` toward the M-step result `next` (see
/// EmConfig::overrelax): log a ← log a + ω (log a' − log a), b ← b + ω (b' − b).
motion::NoiseTable overRelax(const motion::NoiseTable& prev, const motion::NoiseTable& next, double omega,
                             double a_min);

/// Adds the smoothed trajectories of `sm` (skipping the first `skip`
/// transitions) to `data`.
template <class Motion>
void addSmoothed(const filter::SmootherResultOf<Motion>& sm, size_t skip, MStepData<Motion>& data)
{
    // controls[k] is u of step t0 + k; the move pose[k] → pose[k+1] used u of step t0 + k + 1.
    const std::vector<typename Motion::Control> moves(sm.controls.begin() + 1, sm.controls.end());
    for (const auto& tr : sm.trajectories) data.addTrajectory(tr.pose, moves, skip);
}

template <class Motion>
class OnlineEm
{
   public:
    using Filter = filter::ParticleFilter<Motion>;
    using Noise = typename Motion::Noise;
    using Result = filter::SmootherResultOf<Motion>;
    using State = typename Motion::State;
    /// Adds to (sum_sq, count) the squared residuals of one observation-noise
    /// std's measurements of filter step t seen from pose x, in that std's unit
    /// squared (what EmConfig::learn_range_noise and learn_bearing_noise learn from).
    using Residuals = std::function<void(size_t t, const State& x, double& sum_sq, size_t& count)>;
    /// The same for several stds at once (learnSensorNoises): adds to sum_sq[j]
    /// and count[j] for the group's j-th std.
    using GroupResiduals = std::function<void(size_t t, const State& x, double* sum_sq, size_t* count)>;
    /// One std of a group: its name, its initial value and its lower bound.
    struct SensorNoiseSpec
    {
        std::string name;
        double initial_std = 0;
        double min_std = 0;
    };

    /// Smoothing draws from the OnlineEm stream of `seed`.
    OnlineEm(EmConfig cfg, filter::BackwardSmootherConfig smoother, MStepOptions mstep, uint64_t seed)
        : cfg_(cfg), smoother_(smoother), mstep_(mstep), rng_(Rng::stream(seed, Stream::OnlineEm))
    {
        cfg_.validate();
        smoother_.validate();  // a bad smoother config is an InputError here, not skipped updates later
    }

    /// An observation-noise std learned with the motion noise ([em]
    /// learn_range_noise, learn_bearing_noise): at every update σ² is the mean
    /// squared residual of the smoothed poses over the window, floored at
    /// min_std; with change detection it gets its own CUSUMs. `name` is for
    /// reports ("range", "bearing"). Call before the first step; returns its index.
    size_t learnSensorNoise(std::string name, Residuals residuals, double initial_std, double min_std)
    {
        return learnSensorNoises({{std::move(name), initial_std, min_std}},
                                 [r = std::move(residuals)](size_t t, const State& x, double* ss, size_t* n) {
                                     r(t, x, ss[0], n[0]);
                                 });
    }
    /// Several stds whose residuals one pass over the same measurements gives
    /// (the range and bearing of range–bearing data), learned as learnSensorNoise
    /// learns one. Returns the index of the first; the others follow in order.
    size_t learnSensorNoises(std::vector<SensorNoiseSpec> specs, GroupResiduals residuals)
    {
        if (specs.empty() || !residuals)
            throw std::invalid_argument("OnlineEm::learnSensorNoises: needs at least one std and a residual callback");
        if (!window_.empty() || !cusum_.empty() || updates_ > 0)
            throw std::logic_error("OnlineEm::learnSensorNoise(" + specs[0].name + "): call it before the first step");
        for (const auto& sp : specs)
            if (!(sp.initial_std > 0) || !(sp.min_std > 0) || !std::isfinite(sp.initial_std))
                throw std::invalid_argument("OnlineEm::learnSensorNoise(" + sp.name + "): the stds must be > 0");
        const size_t first = noises_.size();
        for (auto& sp : specs) noises_.push_back({std::move(sp.name), sp.initial_std, sp.min_std});
        sensor_groups_.push_back({std::move(residuals), first});
        return first;
    }
    /// The learned observation-noise stds, in learnSensorNoise order.
    size_t sensorNoises() const { return noises_.size(); }
    const std::string& sensorNoiseName(size_t k) const { return noises_.at(k).name; }
    /// The std the filter should weigh with (the initial one until learned).
    double sensorStd(size_t k) const { return noises_.at(k).std; }

    /// Call after every ParticleFilter::step; may change pf's noise.
    /// Returns true if an update ran.
    bool afterStep(Filter& pf)
    {
        const size_t t = pf.stepCount();
        if (!pf.history().empty()) observed_.push_back(pf.history().back().observed);
        while (observed_.size() > window_cap_ + cfg_.lag) observed_.pop_front();
        pf.trimHistory((cfg_.resmooth_every ? std::max(cfg_.lag, cfg_.window) : cfg_.lag) + 1);
        if (cfg_.change_detection && t >= cfg_.start_step) detectChange(pf);
        if (cfg_.memory > 0) forget();
        if (window_cap_ < cfg_.window) ++window_cap_;  // the window grows back after an alarm
        if (t < cfg_.start_step || (t - cfg_.start_step) % cfg_.every != 0) return false;
        Noise theta = pf.noise();
        // Full EM iteration on the window (every resmooth_every steps): re-smooth
        // it all under θ and replace the committed statistics. Otherwise smooth the lag.
        // After an alarm the window restarts at window_cap_ committed steps (+ the lag).
        const bool full = force_full_ || (cfg_.resmooth_every && t % cfg_.resmooth_every == 0);
        force_full_ = false;
        const size_t span =
            full ? std::min(std::max(cfg_.window, cfg_.lag), window_cap_ + cfg_.lag) : cfg_.lag;
        const size_t t0 = std::max(pf.firstHistoryStep(), t > span ? t - span : size_t{0});
        if (t < t0 + 1) return false;
        UpdateReport rep;
        rep.step = t;
        rep.lag_t0 = t0;
        rep.lag_t1 = t;
        Result sm;
        if (!smoothLag(pf, t0, t, theta, sm)) return false;
        if (full)
        {
            // Steps this smoothing no longer spans leave the window (into the memory).
            for (const auto& ss : window_)
                if (ss.step <= sm.t0) remember(ss, theta);
            window_.clear();
            committed_upto_ = 0;
        }
        // Commit the transitions that are now `lag` steps old.
        commit(sm, t >= cfg_.lag ? t - cfg_.lag + 1 : 0, theta);
        // After an alarm the steps since the change point that are smoothed but not yet
        // committed count too, so that a jump to a wrong level is corrected within
        // min_steps steps of the change point rather than min_steps + lag.
        const size_t first_recent = std::max({committed_upto_ + 1, t0 + 1, cfg_.start_step, regime_start_});
        const size_t recent = regime_start_ && first_recent <= t ? t + 1 - first_recent : 0;
        if (window_.size() + recent < cfg_.min_steps) return false;
        if (cfg_.min_observed_steps && observedInWindow() < cfg_.min_observed_steps)
        {
            ++uninformed_;
            return false;
        }
        for (size_t it = 0; it < cfg_.iterations; ++it)
        {
            if (it > 0 && !smoothLag(pf, t0, t, theta, sm)) break;
            // The window plus the not-yet-committed recent steps of this smoothing.
            const MStepData<Motion> data = windowData(sm);
            rep.transitions = data.size();
            rep.mstep = mstep_.run(withMemory(data.input(theta)), theta, theta.names());
            Noise next = rep.mstep.as(theta);
            if (cfg_.step_size != 1.0)
                static_cast<motion::NoiseTable&>(next) =
                    overRelax(theta, next, cfg_.step_size, mstep_.options().a_min);
            theta = next;
        }
        rep.window_first = window_.empty() ? first_recent : window_.front().step;
        updateSensorStds(sm, first_recent);
        pf.setNoise(theta);
        ++updates_;
        reports_.push_back(std::move(rep));
        if (reports_.size() > 8) reports_.erase(reports_.begin());
        return true;
    }

    const EmConfig& config() const { return cfg_; }
    const std::vector<UpdateReport>& reports() const { return reports_; }
    size_t updates() const { return updates_; }
    /// Steps at which the change detector raised an alarm.
    const std::vector<size_t>& changeAlarms() const { return alarms_; }
    /// For each alarm, the channel whose CUSUM raised it (motion::kChannels + k: sensor noise k).
    const std::vector<int>& changeAlarmChannels() const { return alarm_channels_; }
    /// The CUSUM statistics after the last step: [2L·c + 2(j−1)] toward s_c·κ^j,
    /// [2L·c + 2(j−1) + 1] toward s_c/κ^j (L = change_levels); then
    /// [2L·(kChannels + k) + …] the same for the variance of sensor noise k.
    const std::vector<double>& cusum() const { return cusum_; }
    /// log of the one-step predictive likelihood ratio p̂(y_t | y_1:t−1; θ')/p̂(y_t | y_1:t−1; θ) of the
    /// last record of `pf`'s history, from the filter's own particles:
    ///   ẑ'/ẑ = Σ_i w_t^i · p'(x_t^i | x_{t−1}^{a_t^i}) / p(x_t^i | x_{t−1}^{a_t^i})
    /// (w_t the filtering weights at t, which already contain p/q and g; docs/em.md#change-detection).
    static double logPredictiveRatio(const Filter& pf, const Noise& theta, const Noise& alt)
    {
        return logPredictiveRatios(pf, theta, {alt}).at(0);
    }
    /// The same for several alternatives (p evaluated once per particle).
    static std::vector<double> logPredictiveRatios(const Filter& pf, const Noise& theta, const std::vector<Noise>& alts)
    {
        std::vector<double> out(alts.size(), 0.0);
        const auto& h = pf.history();
        if (h.size() < 2) return out;
        const auto& cur = h.back();
        const auto& prev = h[h.size() - 2];
        if (cur.ancestors.empty()) return out;
        const size_t N = cur.logw.size();
        const typename Motion::Density p(cur.u, theta);
        std::vector<motion::Pose2> x0(N), x1(N);
        std::vector<double> base(N);  // log w_t^i − log p(x_t^i | x_{t−1}^{a_t^i})
        for (size_t i = 0; i < N; ++i)
        {
            x0[i] = prev.particles.pose(cur.ancestors[i]);
            x1[i] = cur.particles.pose(i);
            const double lp = p(x0[i], x1[i]);
            base[i] = std::isfinite(lp) ? cur.logw[i] - lp : -std::numeric_limits<double>::infinity();
        }
        std::vector<double> terms(N);
        for (size_t j = 0; j < alts.size(); ++j)
        {
            const typename Motion::Density pa(cur.u, alts[j]);
            for (size_t i = 0; i < N; ++i)
            {
                terms[i] = std::isfinite(base[i]) ? base[i] + pa(x0[i], x1[i]) : base[i];
                if (std::isnan(terms[i])) terms[i] = -std::numeric_limits<double>::infinity();
            }
            out[j] = logSumExpOrZero(terms);
        }
        return out;
    }
    /// θ with the variance coefficients of channel c multiplied by `factor`.
    static Noise scaled(const Noise& theta, int c, double factor)
    {
        Noise n = theta;
        for (auto& a : n.a[c]) a *= factor;
        return n;
    }
    /// Updates skipped because the smoother found no trajectory (counted warnings).
    size_t failedUpdates() const { return failed_; }
    /// Updates skipped because the window had fewer than min_observed_steps observed steps.
    size_t uninformedUpdates() const { return uninformed_; }

   private:
    /// log p̂(y_t | y_1:t−1) under σ_k²·f against σ_k², for every sensor noise k
    /// and each variance factor f of `factors` (out[k·F + j]), from the filter's
    /// weights at t (they contain the sensor's likelihood under σ_k):
    /// log Σ_i w_t^i · g'(y_t | x_t^i)/g(y_t | x_t^i),
    /// log g'/g = −½ n log f − ½ Σe²·(1/f − 1)/σ_k² for n residuals e at x_t^i.
    std::vector<double> sensorLogPredictiveRatios(const Filter& pf, const std::vector<double>& factors) const
    {
        const size_t K = noises_.size(), F = factors.size();
        std::vector<double> out(K * F, 0.0);
        const auto& h = pf.history();
        if (h.empty() || K == 0) return out;
        const auto& cur = h.back();
        const size_t N = cur.logw.size();
        std::vector<double> ss(N * K, 0.0);  // particle i, noise k at i·K + k
        std::vector<size_t> n(N * K, 0);
        for (size_t i = 0; i < N; ++i) residualsOf(pf.stepCount(), cur.particles.pose(i), &ss[i * K], &n[i * K]);
        std::vector<double> terms(N);
        for (size_t k = 0; k < K; ++k)
        {
            bool any = false;
            for (size_t i = 0; i < N; ++i) any = any || n[i * K + k] > 0;
            if (!any) continue;
            const double inv_var = 1.0 / (noises_[k].std * noises_[k].std);
            for (size_t j = 0; j < F; ++j)
            {
                const double f = factors[j], lf = std::log(f);
                for (size_t i = 0; i < N; ++i)
                    terms[i] = cur.logw[i] - 0.5 * static_cast<double>(n[i * K + k]) * lf -
                               0.5 * ss[i * K + k] * inv_var * (1.0 / f - 1.0);
                out[k * F + j] = logSumExpOrZero(terms);
            }
        }
        return out;
    }

    /// log Σ exp(terms) (the CUSUMs' log predictive ratio); 0 when no term is
    /// finite (that step says nothing: the CUSUM does not move).
    static double logSumExpOrZero(const std::vector<double>& terms)
    {
        double mx = -std::numeric_limits<double>::infinity();
        for (const double v : terms) mx = std::max(mx, v);
        if (!std::isfinite(mx)) return 0.0;
        double sum = 0;
        for (const double v : terms) sum += std::exp(v - mx);
        return mx + std::log(sum);
    }

    /// One step of the CUSUMs: per learned channel c, direction and level
    /// j = 1..change_levels, θ with s_c·κ^j and s_c/κ^j against θ (and per
    /// learned sensor noise σ_k²·κ^j and σ_k²/κ^j against σ_k²). When one exceeds h:
    /// restart the window short and (change_jump) move θ or σ_k to the
    /// alternative whose CUSUM is the largest (the likeliest size of the change).
    void detectChange(Filter& pf)
    {
        const Noise theta = pf.noise();
        const size_t L = cfg_.change_levels;
        const size_t groups = motion::kChannels + noises_.size();
        if (cusum_.size() != 2 * groups * L)
        {
            cusum_.assign(2 * groups * L, 0.0);
            cusum_zero_.assign(cusum_.size(), pf.stepCount());
        }
        std::vector<Noise> alts;
        std::vector<size_t> index;
        for (int c = 0; c < motion::kChannels; ++c)
        {
            if (!theta.learn[c]) continue;
            for (size_t i = 0; i < 2 * L; ++i)
            {
                alts.push_back(scaled(theta, c, level(i)));
                index.push_back(2 * L * static_cast<size_t>(c) + i);
            }
        }
        std::vector<double> llr = logPredictiveRatios(pf, theta, alts);
        std::vector<double> factors;
        for (size_t i = 0; i < 2 * L; ++i) factors.push_back(level(i));
        for (size_t k = 0; k < noises_.size(); ++k)
            for (size_t i = 0; i < 2 * L; ++i) index.push_back(2 * L * (motion::kChannels + k) + i);
        const std::vector<double> r = sensorLogPredictiveRatios(pf, factors);
        llr.insert(llr.end(), r.begin(), r.end());
        for (size_t k = 0; k < llr.size(); ++k)
        {
            double& C = cusum_[index[k]];
            C = std::max(0.0, C + llr[k]);
            if (C == 0.0) cusum_zero_[index[k]] = pf.stepCount();
        }
        const auto it = std::max_element(cusum_.begin(), cusum_.end());
        if (*it <= cfg_.change_threshold) return;
        const size_t i = static_cast<size_t>(it - cusum_.begin());
        alarms_.push_back(pf.stepCount());
        alarm_channels_.push_back(static_cast<int>(i / (2 * L)));
        // The change point: the last step at which the alarming CUSUM was 0.
        // The window keeps only steps after it.
        regime_start_ = cusum_zero_[i] + 1;
        for (auto& mem : memory_) mem.clear();  // the past is another regime
        memory_upto_ = pf.stepCount();
        std::fill(cusum_.begin(), cusum_.end(), 0.0);
        std::fill(cusum_zero_.begin(), cusum_zero_.end(), pf.stepCount());
        window_cap_ = cfg_.change_window;
        while (!window_.empty() && (window_.size() > window_cap_ || window_.front().step < regime_start_))
            window_.pop_front();
        if (cfg_.change_jump)
        {
            const size_t group = i / (2 * L);
            if (group < static_cast<size_t>(motion::kChannels))
                pf.setNoise(scaled(theta, static_cast<int>(group), level(i % (2 * L))));
            else
            {
                SensorNoise& sn = noises_[group - motion::kChannels];
                sn.std = std::max(sn.min_std, sn.std * std::sqrt(level(i % (2 * L))));
            }
        }
        force_full_ = true;  // re-smooth the short window under the new θ now
    }
    /// Variance factor of alternative i (0..2L−1) of a channel: κ^(j) up for even i, κ^(−j) down for odd i.
    double level(size_t i) const
    {
        const double j = static_cast<double>(i / 2 + 1);
        return std::pow(cfg_.change_inflation, i % 2 == 0 ? j : -j);
    }

    /// Committed transitions of one step (one per trajectory).
    struct StepSamples
    {
        size_t step = 0;  ///< the move into x_step
        std::vector<typename MStepData<Motion>::Sample> samples;
        /// Per learned sensor noise: squared residuals at x_step, summed over the trajectories.
        std::vector<double> noise_sum_sq;
        std::vector<size_t> noise_count;
    };

    /// An observation-noise std learned with the motion noise (learnSensorNoise).
    struct SensorNoise
    {
        std::string name;
        double std = 0;
        double min_std = 0;
    };
    /// The stds noises_[first …] whose residuals one callback gives.
    struct SensorGroup
    {
        GroupResiduals residuals;
        size_t first = 0;
    };

    /// Adds the residuals of every sensor noise at pose x of step s to ss[k], n[k].
    void residualsOf(size_t s, const State& x, double* ss, size_t* n) const
    {
        for (const auto& g : sensor_groups_) g.residuals(s, x, ss + g.first, n + g.first);
    }
    /// The same at step s of every trajectory of a smoothing result.
    void residualsAt(const Result& sm, size_t s, std::vector<double>& ss, std::vector<size_t>& n) const
    {
        const size_t i = s - sm.t0;
        for (const auto& tr : sm.trajectories) residualsOf(s, tr.pose[i], ss.data(), n.data());
    }

    /// σ_k² = mean squared residual over the window and the recent smoothed steps.
    void updateSensorStds(const Result& sm, size_t first_recent)
    {
        const size_t K = noises_.size();
        if (K == 0) return;
        std::vector<double> ss(K, 0.0);
        std::vector<size_t> n(K, 0);
        for (const auto& w : window_)
            for (size_t k = 0; k < K; ++k)
            {
                ss[k] += w.noise_sum_sq[k];
                n[k] += w.noise_count[k];
            }
        for (size_t s = std::max({committed_upto_ + 1, sm.t0 + 1, first_recent}); s <= sm.t1; ++s)
            residualsAt(sm, s, ss, n);
        for (size_t k = 0; k < K; ++k)
            if (n[k] > 0) noises_[k].std = std::max(noises_[k].min_std, std::sqrt(ss[k] / static_cast<double>(n[k])));
    }

    /// Smooths [t0, t1] under θ; false (counted warning) if the smoother fails.
    bool smoothLag(const Filter& pf, size_t t0, size_t t1, const Noise& theta, Result& out)
    {
        try
        {
            out = filter::smoothWindow(pf, t0, t1, smoother_, theta, rng_);
            return true;
        }
        catch (const std::exception& e)
        {
            // Degenerate weights (no trajectory could be drawn): keep θ, count, go on.
            if (failed_++ < 10) log::warn("step " + std::to_string(t1) + ": EM update skipped: " + e.what());
            return false;
        }
    }

    /// The sample of the move into step s of a smoothing result, per trajectory.
    static void movesInto(const Result& sm, size_t s, std::vector<typename MStepData<Motion>::Sample>& out)
    {
        const size_t k = s - sm.t0;
        const auto& u = sm.controls[k];
        for (const auto& tr : sm.trajectories) out.push_back({u, Motion::transition(tr.pose[k - 1], tr.pose[k], u)});
    }

    /// Commits the transitions of steps (committed_upto_, upto] from `sm`.
    void commit(const Result& sm, size_t upto, const Noise& theta)
    {
        // Transition into step s is pose[s−1−t0] → pose[s−t0] with control u_s = controls[s−t0].
        const size_t first = std::max({committed_upto_ + 1, cfg_.start_step, sm.t0 + 1, regime_start_});
        for (size_t s = first; s <= upto; ++s)
        {
            StepSamples ss;
            ss.step = s;
            movesInto(sm, s, ss.samples);
            ss.noise_sum_sq.assign(noises_.size(), 0.0);
            ss.noise_count.assign(noises_.size(), 0);
            residualsAt(sm, s, ss.noise_sum_sq, ss.noise_count);
            window_.push_back(std::move(ss));
            committed_upto_ = s;
        }
        while (window_.size() > window_cap_)
        {
            remember(window_.front(), theta);
            window_.pop_front();
        }
    }

    /// A committed step that leaves the window joins the memory ([em] memory):
    /// its rows under θ, merged with the rows of the same regressor (their
    /// log-likelihood is linear in w, w·m1, w·m2, so the merge is exact).
    void remember(const StepSamples& ss, const Noise& theta)
    {
        if (cfg_.memory <= 0 || ss.step <= memory_upto_) return;
        memory_upto_ = ss.step;
        MStepData<Motion> d;
        for (const auto& x : ss.samples) d.add(x);
        const MStepInput in = d.input(theta);
        for (int c = 0; c < motion::kChannels; ++c)
            for (const ChannelRow& r : in.rows[c])
            {
                auto& mem = memory_[c];
                auto it = std::find_if(mem.begin(), mem.end(),
                                       [&](const ChannelRow& m) { return m.r1sq == r.r1sq && m.r2sq == r.r2sq; });
                if (it == mem.end()) it = mem.insert(mem.end(), {r.r1sq, r.r2sq, 0.0, 0.0, 0.0});
                const double w = it->w + 1.0;
                it->m1 += (r.m1 - it->m1) / w;  // running means of m1, m2 over the w transitions
                it->m2 += (r.m2 - it->m2) / w;
                it->w = w;
            }
    }

    /// The window's M-step input with the memory's rows appended.
    MStepInput withMemory(MStepInput in) const
    {
        if (cfg_.memory <= 0) return in;
        for (int c = 0; c < motion::kChannels; ++c)
            in.rows[c].insert(in.rows[c].end(), memory_[c].begin(), memory_[c].end());
        in.group.resize(in.size(), 0);  // the memory is not a trajectory of its own
        return in;
    }

    /// One step of forgetting: every memory row's weight × ρ; rows below 10⁻³ go.
    void forget()
    {
        for (auto& mem : memory_)
        {
            for (auto& r : mem) r.w *= cfg_.memory;
            mem.erase(std::remove_if(mem.begin(), mem.end(), [](const ChannelRow& r) { return r.w < 1e-3; }),
                      mem.end());
        }
    }

    /// The committed window plus the not-yet-committed recent steps of `lag`.
    MStepData<Motion> windowData(const Result& lag) const
    {
        // Each step holds one sample per trajectory; the k-th of every step is
        // counted as trajectory k, so the information is per data set.
        MStepData<Motion> data;
        for (const auto& ss : window_)
            for (size_t k = 0; k < ss.samples.size(); ++k) data.add(ss.samples[k], static_cast<uint32_t>(k));
        std::vector<typename MStepData<Motion>::Sample> recent;
        for (size_t s = std::max({committed_upto_ + 1, lag.t0 + 1, cfg_.start_step, regime_start_}); s <= lag.t1; ++s)
        {
            recent.clear();
            movesInto(lag, s, recent);
            for (size_t k = 0; k < recent.size(); ++k) data.add(recent[k], static_cast<uint32_t>(k));
        }
        return data;
    }

    EmConfig cfg_;
    filter::BackwardSmootherConfig smoother_;
    MStep mstep_;
    Rng rng_;
    std::deque<StepSamples> window_;
    size_t committed_upto_ = 0;          ///< last committed step
    size_t window_cap_ = cfg_.window;    ///< current window length (short after an alarm)
    std::vector<double> cusum_;
    std::vector<size_t> cusum_zero_;  ///< last step at which each CUSUM was 0
    size_t regime_start_ = 0;         ///< first step after the last detected change
    bool force_full_ = false;
    std::vector<size_t> alarms_;
    std::vector<int> alarm_channels_;
    std::vector<SensorNoise> noises_;  ///< learnSensorNoise
    std::vector<SensorGroup> sensor_groups_;
    /// [em] memory: per channel, aggregated rows of the steps that left the window.
    std::array<ChannelRows, motion::kChannels> memory_;
    size_t memory_upto_ = 0;  ///< the last step absorbed (or forgotten at an alarm)
    std::vector<UpdateReport> reports_;  ///< last few only
    size_t updates_ = 0, failed_ = 0, uninformed_ = 0;
    std::deque<bool> observed_;  ///< StepRecord::observed of the last window + lag steps
    size_t observedInWindow() const { return static_cast<size_t>(std::count(observed_.begin(), observed_.end(), true)); }
};

/// Per-iteration record of batch EM.
template <class Noise>
struct BatchIteration
{
    Noise params;                ///< θ used in this iteration's E-step
    double log_evidence = 0;     ///< filter's log p̂(y_1:T | θ)
    /// Complete-data log-likelihood at the M-step's new θ (NaN for the last,
    /// evaluation-only record of a run that hit batch_iterations).
    double mstep_objective = 0;
    double rmse_xy = -1;         ///< of the filter with θ, when truth is known
    /// Standard errors of θ from the observed information of this pass's
    /// smoothed trajectories (MStep::observedUncertainty).
    Uncertainty uncertainty;
};

template <class Noise>
struct BatchResult
{
    /// The estimate: of the iterates the filter ran with, the one with the
    /// highest log-evidence (EM's Monte Carlo E-step does not raise it
    /// monotonically; the last M-step's θ was never run through the filter).
    Noise params;
    size_t best_iteration = 0;  ///< index into trace of `params`
    MStepResult last_mstep;
    std::vector<BatchIteration<Noise>> trace;
    /// The per-step log-evidence change fell below batch_tolerance.
    bool converged = false;
    /// Standard errors of `params`: from batch_information_trajectories
    /// trajectories of one more pass with it, or (0) from its own pass's.
    Uncertainty information;
    const Uncertainty& uncertainty() const
    {
        return information.trajectories > 0 ? information : trace.at(best_iteration).uncertainty;
    }
};

/// Batch EM over a whole run: filter with θ (`runFilter` steps the filter
/// through the data and returns its per-step stats), smooth the whole history
/// with more trajectories each iteration, M-step, repeat until the filter's
/// per-step log-evidence change is below batch_tolerance. `rmseOfRun`
/// (optional) gives each pass's error against truth. The filter runs with
/// the same seed every iteration, so log-evidence differences reflect θ.
template <class Motion>
BatchResult<typename Motion::Noise> batchEm(
    const std::function<std::vector<filter::StepStats>(filter::ParticleFilter<Motion>&)>& runFilter,
    const filter::FilterConfig& fcfg, const typename Motion::Noise& initial, const EmConfig& cfg,
    const filter::BackwardSmootherConfig& smoother, const MStepOptions& mopt, uint64_t seed,
    const std::function<double(const std::vector<filter::StepStats>&)>& rmseOfRun = {})
{
    using Noise = typename Motion::Noise;
    cfg.validate();
    BatchResult<Noise> res;
    Noise theta = initial;
    filter::FilterConfig fc = fcfg;
    fc.keep_history = true;
    const MStep mstep(mopt);
    Rng rng = Rng::stream(seed, Stream::BatchEm);
    // One filter pass with θ (the same seed every time: log-evidence
    // differences then reflect θ); its record joins the trace.
    auto evaluate = [&](const Noise& th, filter::ParticleFilter<Motion>& pf) {
        pf.initialize();
        const std::vector<filter::StepStats> stats = runFilter(pf);
        res.trace.push_back({th, pf.logEvidence(), std::numeric_limits<double>::quiet_NaN(),
                             rmseOfRun ? rmseOfRun(stats) : -1.0, Uncertainty{}});
        return pf.stepCount();
    };
    // The transitions of `trajectories` trajectories smoothed under θ over the
    // pass just run, and the standard errors of θ from them.
    auto smoothed = [&](const filter::ParticleFilter<Motion>& pf, const Noise& th, size_t trajectories,
                        Uncertainty& u) {
        const size_t T = pf.stepCount();
        filter::BackwardSmootherConfig sc = smoother;
        sc.trajectories = trajectories;
        const auto sm = filter::smoothWindow(pf, 0, T, sc, th, rng);
        MStepData<Motion> data;
        addSmoothed<Motion>(sm, std::min(cfg.batch_burn_in, T > 2 ? T - 2 : 0), data);
        u = mstep.observedUncertainty(data.input(th), th, th.names());
        return data;
    };
    auto smoothAndMeasure = [&](const filter::ParticleFilter<Motion>& pf, const Noise& th, size_t trajectories) {
        return smoothed(pf, th, trajectories, res.trace.back().uncertainty);
    };
    // The kept estimate's own filter pass again (same seed), smoothed with more
    // trajectories. If that fails, the kept pass's own standard errors stand.
    auto measureKept = [&]() {
        if (cfg.batch_information_trajectories == 0) return;
        try
        {
            filter::ParticleFilter<Motion> pf(fc, res.params, seed);
            pf.initialize();
            runFilter(pf);
            smoothed(pf, res.params, cfg.batch_information_trajectories, res.information);
        }
        catch (const std::exception& e)
        {
            res.information = Uncertainty{};
            log::warn(std::string("standard errors from the kept pass's own trajectories: smoothing ") +
                      std::to_string(cfg.batch_information_trajectories) + " failed: " + e.what());
        }
    };
    for (size_t it = 0; it < cfg.batch_iterations; ++it)
    {
        filter::ParticleFilter<Motion> pf(fc, theta, seed);
        const size_t T = evaluate(theta, pf);
        // More trajectories as the iterations proceed (docs/em.md#why-em-is-slow-here:
        // EM is slow along the V/W ridge and the Monte Carlo E-step is noisy).
        const MStepData<Motion> data =
            smoothAndMeasure(pf, theta, std::min<size_t>(smoother.trajectories * (it + 1), 64));
        res.last_mstep = mstep.run(data, theta);
        res.trace.back().mstep_objective = res.last_mstep.objective();
        Noise next = theta;
        static_cast<motion::NoiseTable&>(next) = overRelax(theta, res.last_mstep.params, cfg.overrelax, mopt.a_min);
        theta = next;
        const double perStep = static_cast<double>(std::max<size_t>(T, 1));
        const double change = it > 0 ? (res.trace[it].log_evidence - res.trace[it - 1].log_evidence) / perStep : 0.0;
        // Numbered by iterate, as em_trace.csv and best_iteration are (0 = the starting noise).
        log::info("EM iterate " + std::to_string(it) + "/" + std::to_string(cfg.batch_iterations) +
                  (it == 0 ? " (the starting noise)" : "") + ": log-evidence " +
                  config::formatDouble(res.trace[it].log_evidence) +
                  (it > 0 ? " (change " + config::formatDouble(change) + " per step)" : std::string()));
        if (it > 0 && std::abs(change) < cfg.batch_tolerance)
        {
            res.converged = true;
            break;
        }
    }
    if (!res.converged)
    {
        // The last M-step's θ has not been run through the filter yet.
        filter::ParticleFilter<Motion> pf(fc, theta, seed);
        evaluate(theta, pf);
        smoothAndMeasure(pf, theta, std::min<size_t>(smoother.trajectories * cfg.batch_iterations, 64));
        log::info("EM iterate " + std::to_string(res.trace.size() - 1) + "/" + std::to_string(cfg.batch_iterations) +
                  " (the last M-step's noise): log-evidence " + config::formatDouble(res.trace.back().log_evidence));
    }
    for (size_t i = 0; i < res.trace.size(); ++i)
        if (res.trace[i].log_evidence > res.trace[res.best_iteration].log_evidence) res.best_iteration = i;
    res.params = res.trace[res.best_iteration].params;
    measureKept();
    if (!res.converged)
        log::warn("batch EM did not converge after " + std::to_string(cfg.batch_iterations) +
                  " iterations (the per-step log-evidence change stayed above [em] batch_tolerance = " +
                  config::formatDouble(cfg.batch_tolerance) + "); the best iterate is kept");
    return res;
}

}  // namespace amm::em
