#include "amm/em/Em.h"

#include <algorithm>
#include <deque>
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "amm/config/IniReader.h"

namespace amm::em
{
void EmConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    using config::Bounds;
    ini.claimSection(s);
    every = static_cast<size_t>(ini.getInt(s, "every", every, 1, 1'000'000));
    window = static_cast<size_t>(ini.getInt(s, "window", window, 1, 1'000'000));
    lag = static_cast<size_t>(ini.getInt(s, "lag", lag, 1, 1'000'000));
    iterations = static_cast<size_t>(ini.getInt(s, "iterations", iterations, 1, 1000));
    overrelax = ini.getDouble(s, "overrelax", overrelax, config::Bounds::closed(1.0, 10.0));
    resmooth_every = static_cast<size_t>(ini.getInt(s, "resmooth_every", resmooth_every, 0, 1'000'000));
    start_step = static_cast<size_t>(ini.getInt(s, "start_step", start_step, 1, 100'000'000));
    min_steps = static_cast<size_t>(ini.getInt(s, "min_steps", min_steps, 1, 1'000'000));
    if (min_steps > window)
        ini.fail(s, "min_steps", std::to_string(min_steps), "must be <= window (" + std::to_string(window) + ")");
    batch_iterations = static_cast<size_t>(ini.getInt(s, "batch_iterations", batch_iterations, 1, 10'000));
    batch_tolerance = ini.getDouble(s, "batch_tolerance", batch_tolerance, Bounds::gt(0));
    batch_burn_in = static_cast<size_t>(ini.getInt(s, "batch_burn_in", batch_burn_in, 0, 100'000'000));
}

void EmConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "every", every);
    o.set(s, "window", window);
    o.set(s, "lag", lag);
    o.set(s, "iterations", iterations);
    o.set(s, "overrelax", overrelax);
    o.set(s, "resmooth_every", resmooth_every);
    o.set(s, "start_step", start_step);
    o.set(s, "min_steps", min_steps);
    o.set(s, "batch_iterations", batch_iterations);
    o.set(s, "batch_tolerance", batch_tolerance);
    o.set(s, "batch_burn_in", batch_burn_in);
}

/// log a ← log a + ω (log a' − log a) for every learned coefficient; biases b ← b + ω (b' − b).
motion::MotionParams overRelax(const motion::MotionParams& prev, const motion::MotionParams& next, double omega,
                               double a_min)
{
    if (omega == 1.0) return next;
    motion::MotionParams r = next;
    for (size_t c = 0; c < motion::kNumChannels; ++c)
    {
        for (size_t k = 0; k < 3; ++k)
        {
            const double a0 = prev.a[c][k], a1 = next.a[c][k];
            if (a0 > 0 && a1 > 0 && a0 != a1)
                r.a[c][k] = std::max(a_min, std::exp(std::log(a0) + omega * (std::log(a1) - std::log(a0))));
        }
        r.b[c] = prev.b[c] + omega * (next.b[c] - prev.b[c]);
    }
    return r;
}

void addSmoothed(const filter::SmootherResult& sm, const motion::MotionParams& p, size_t skip, MStepData& data)
{
    // controls[k] is u of step t0 + k; the move pose[k] → pose[k+1] used u of step t0 + k + 1.
    const std::vector<motion::Control> moves(sm.controls.begin() + 1, sm.controls.end());
    for (const auto& tr : sm.trajectories) data.addTrajectory(tr.pose, moves, p, skip);
}

OnlineEm::OnlineEm(EmConfig cfg, filter::BackwardSmootherConfig smoother, MStepOptions mstep, uint64_t seed)
    : cfg_(cfg), smoother_(smoother), mstep_(mstep)
{
    rng_.randomize(static_cast<uint32_t>(seed * 2654435761u + 12345u));
}

bool OnlineEm::smoothLag(const filter::ParticleFilter& pf, size_t t0, size_t t1, const motion::MotionParams& theta,
                         filter::SmootherResult& out)
{
    try
    {
        out = filter::backwardSmooth(filter::HistoryWindow::of(pf, t0, t1), smoother_, theta, rng_);
        return true;
    }
    catch (const std::exception& e)
    {
        // Degenerate weights (no trajectory could be drawn): keep θ, count, go on.
        if (failed_++ < 10) std::cerr << "warning: step " << t1 << ": EM update skipped: " << e.what() << "\n";
        return false;
    }
}

void OnlineEm::commit(const filter::SmootherResult& sm, size_t upto, motion::MotionModel model)
{
    // Transition into step s is pose[s−1−t0] → pose[s−t0] with control u_s = controls[s−t0].
    const size_t first = std::max({committed_upto_ + 1, cfg_.start_step, sm.t0 + 1});
    for (size_t s = first; s <= upto; ++s)
    {
        StepSamples ss;
        ss.step = s;
        const size_t k = s - sm.t0;
        const motion::Control& u = sm.controls[k];
        for (const auto& tr : sm.trajectories)
            ss.samples.push_back(MStepData::transition(u, tr.pose[k - 1], tr.pose[k], model));
        window_.push_back(std::move(ss));
        committed_upto_ = s;
    }
    while (window_.size() > cfg_.window) window_.pop_front();
}

MStepData OnlineEm::windowData(const motion::MotionParams& theta, const filter::SmootherResult* lag) const
{
    MStepData data;
    for (const auto& ss : window_)
        for (const auto& ts : ss.samples) data.add(ts);
    // The not-yet-committed recent steps of the latest smoothing.
    if (lag)
        for (size_t s = committed_upto_ + 1; s <= lag->t1; ++s)
        {
            if (s <= lag->t0 || s < cfg_.start_step) continue;
            const size_t k = s - lag->t0;
            for (const auto& tr : lag->trajectories)
                data.add(MStepData::transition(lag->controls[k], tr.pose[k - 1], tr.pose[k], theta.model));
        }
    data.reweight(theta);  // branch posteriors under the current θ
    return data;
}

bool OnlineEm::afterStep(filter::ParticleFilter& pf)
{
    const size_t t = pf.stepCount();
    pf.trimHistory((cfg_.resmooth_every ? std::max(cfg_.lag, cfg_.window) : cfg_.lag) + 1);
    if (t < cfg_.start_step || (t - cfg_.start_step) % cfg_.every != 0) return false;
    const size_t t1 = t;
    motion::MotionParams theta = pf.params();
    const bool full = cfg_.resmooth_every && t % cfg_.resmooth_every == 0;
    // Full EM iteration on the window (every resmooth_every steps): re-smooth it
    // all under θ and replace the committed statistics. Otherwise smooth the lag.
    const size_t span = full ? std::max(cfg_.window, cfg_.lag) : cfg_.lag;
    const size_t t0 = std::max(pf.firstHistoryStep(), t1 > span ? t1 - span : size_t{0});
    if (t1 < t0 + 1) return false;
    UpdateReport rep;
    rep.step = t;
    rep.lag_t0 = t0;
    rep.lag_t1 = t1;
    filter::SmootherResult sm;
    if (!smoothLag(pf, t0, t1, theta, sm)) return false;
    if (full)
    {
        window_.clear();
        committed_upto_ = 0;
    }
    // Commit the transitions that are now `lag` steps old.
    commit(sm, t1 >= cfg_.lag ? t1 - cfg_.lag + 1 : 0, theta.model);
    if (window_.size() < cfg_.min_steps) return false;
    for (size_t it = 0; it < cfg_.iterations; ++it)
    {
        if (it > 0 && !smoothLag(pf, t0, t1, theta, sm)) break;
        // The window plus the not-yet-committed recent steps of this smoothing.
        const MStepData data = windowData(theta, &sm);
        rep.transitions = data.size();
        rep.mstep = mstep_.run(data, theta);
        theta = rep.mstep.params;  // (over-relaxing every online update compounds: batch only)
    }
    rep.window_first = window_.front().step;
    pf.setParams(theta);
    ++updates_;
    reports_.push_back(std::move(rep));
    if (reports_.size() > 8) reports_.erase(reports_.begin());
    return true;
}

BatchResult batchEm(const data::Dataset& ds, const io::BeaconMap& map, const filter::FilterConfig& fcfg,
                    const motion::MotionParams& initial, const EmConfig& cfg,
                    const filter::BackwardSmootherConfig& smoother, const MStepOptions& mopt, uint64_t seed,
                    const std::function<double(const std::vector<filter::StepStats>&)>& rmseOfRun)
{
    BatchResult res;
    motion::MotionParams theta = initial;
    filter::FilterConfig fc = fcfg;
    fc.keep_history = true;
    const MStep mstep(mopt);
    mrpt::random::CRandomGenerator rng;
    rng.randomize(static_cast<uint32_t>(seed * 2246822519u + 7u));
    const double T = static_cast<double>(ds.steps.size());
    for (size_t it = 0; it < cfg.batch_iterations; ++it)
    {
        // Same filter seed every iteration: log-evidence differences then reflect θ.
        filter::ParticleFilter pf(fc, map, theta, seed);
        pf.initialize();
        std::vector<filter::StepStats> stats;
        stats.reserve(ds.steps.size());
        for (const auto& s : ds.steps) stats.push_back(pf.step(s));
        BatchIteration rec;
        rec.params = theta;
        rec.log_evidence = pf.logEvidence();
        if (rmseOfRun) rec.rmse_xy = rmseOfRun(stats);

        // More trajectories as the iterations proceed (docs/em.md#why-em-is-slow-here: EM is slow
        // along the V/W ridge and the Monte Carlo E-step is noisy).
        filter::BackwardSmootherConfig sc = smoother;
        sc.trajectories = std::min<size_t>(smoother.trajectories * (it + 1), 64);
        const auto win = filter::HistoryWindow::of(pf, 0, pf.stepCount());
        const filter::SmootherResult sm = filter::backwardSmooth(win, sc, theta, rng);
        MStepData data;
        addSmoothed(sm, theta, std::min(cfg.batch_burn_in, ds.steps.size() > 2 ? ds.steps.size() - 2 : 0), data);
        res.last_mstep = mstep.run(data, theta);
        double objective = 0;
        for (const auto& ch : res.last_mstep.channels)
            if (ch.learned) objective += ch.objective;
        rec.mstep_objective = objective;
        res.trace.push_back(rec);
        theta = overRelax(theta, res.last_mstep.params, cfg.overrelax, mopt.a_min);
        if (it > 0 && std::abs(res.trace[it].log_evidence - res.trace[it - 1].log_evidence) / T < cfg.batch_tolerance)
        {
            res.converged = true;
            break;
        }
    }
    res.params = theta;
    return res;
}

}  // namespace amm::em
