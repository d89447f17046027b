// The EM loop end to end on the thesis world (sim → filter → smoother → M-step).
// Fixed seeds. The simulator draws from its own stream (Stream::Simulation),
// independent of the filter's and EM's streams of the same seed, so one seed
// per run is used for all of them. Tolerances: see each test.
#include "amm/em/Em.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "FilterRun.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/em/EffectiveVariance.h"
#include "amm/sim/Simulator.h"

using namespace amm;
using motion::VelocityModel;
using motion::VelocityNoise;

namespace
{
const motion::Regressor kOp{3.0, 0.1};  // the thesis's operating point

sim::SimConfig thesisWorld(double a_Vv_after_60)
{
    sim::SimConfig c;  // the thesis world: v = 3, w = 0.1, 4 beacons, 400 steps
    if (a_Vv_after_60 != 0.05)
    {
        sim::Change ch;
        ch.key = "change_1";
        ch.index = 1;
        ch.step = 60;
        ch.kind = sim::Change::Kind::Set;
        ch.param = "a_Vv";
        ch.a = a_Vv_after_60;
        c.changes.push_back(ch);
    }
    return c;
}

struct OnlineRun
{
    double sV = 0, sW = 0;
    size_t max_history = 0, updates = 0, failed = 0;
    std::vector<double> sV_steps;  ///< learned s_V after step k + 1
    std::vector<size_t> alarms;
};

OnlineRun runOnline(const sim::SimConfig& sc, uint64_t seed, const VelocityNoise& start,
                    const em::EmConfig& ec = em::EmConfig{})
{
    const sim::SimResult s = sim::simulate(sc, seed);
    filter::FilterConfig fc;
    filter::ParticleFilter<VelocityModel> pf(fc, start, seed);
    pf.initialize();
    em::OnlineEm<VelocityModel> online(ec, {}, {}, seed);
    sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
    OnlineRun r;
    test::stepThrough(s.dataset, ranges, pf, 0, 0, [&](size_t, const filter::StepStats&) {
        online.afterStep(pf);
        r.max_history = std::max(r.max_history, pf.history().size());
        r.sV_steps.push_back(pf.noise().variance(VelocityModel::V, kOp));
    });
    r.alarms = online.changeAlarms();
    r.sV = pf.noise().variance(VelocityModel::V, kOp);
    r.sW = pf.noise().variance(VelocityModel::W, kOp);
    r.updates = online.updates();
    r.failed = online.failedUpdates();
    return r;
}

double median3(double a, double b, double c) { return std::max(std::min(a, b), std::min(std::max(a, b), c)); }

std::vector<filter::StepStats> runAll(const sim::SimResult& s, filter::ParticleFilter<VelocityModel>& pf)
{
    sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
    return test::stepThrough(s.dataset, ranges, pf);
}
}  // namespace

// Bounds (medians of 3 seeds): s_V ∈ (0.5, 1.5)·4.55, s_W ∈ (0.5, 2)·0.50, as
// before the simulator had a stream of its own; checked against the spread of
// the estimator with the new streams (DISABLED_SpreadOverSeeds, seeds 1–20,
// one run each): learned/true s_V median 0.89, range 0.54–1.35; s_W median
// 1.02, range 0.63–1.77. Every one of the 20 runs lies inside the bounds, so
// the median of 3 does too, while a pipeline that does not learn stays at
// s_V/true = 0.11 (the start) and fails.
TEST(OnlineEm, LearnsTheLargerNoiseAfterAChange)
{
    // Thesis Table 4.2 case 1: s_V 0.50 → 4.55 at step 60; the filter starts at 0.05 everywhere.
    std::vector<OnlineRun> runs;
    for (uint64_t seed : {11, 12, 13}) runs.push_back(runOnline(thesisWorld(0.5), seed, VelocityNoise{}));
    const double sV = median3(runs[0].sV, runs[1].sV, runs[2].sV);
    const double sW = median3(runs[0].sW, runs[1].sW, runs[2].sW);
    std::printf("learned s_V %.2f %.2f %.2f (true 4.55), s_W %.2f %.2f %.2f (true 0.50)\n", runs[0].sV, runs[1].sV,
                runs[2].sV, runs[0].sW, runs[1].sW, runs[2].sW);
    EXPECT_GT(sV, 0.5 * 4.55);  // static would stay at 0.50
    EXPECT_LT(sV, 1.5 * 4.55);
    EXPECT_GT(sW, 0.5 * 0.50);
    EXPECT_LT(sW, 2.0 * 0.50);
    for (const auto& r : runs) EXPECT_GT(r.updates, 300u);
    for (const auto& r : runs) EXPECT_EQ(r.failed, 0u);
}

// Bound ±50 % of the truth (median of 3 seeds), as before; the spread with
// the new streams (DISABLED_SpreadOverSeeds, seeds 1–20, one run each):
// s_V/true median 1.07, range 0.59–2.28 (3 of 20 above 1.5: a median of 3
// leaves the bound with probability ≈ 3·0.15² ≈ 6 %); s_W/true median 1.07,
// range 0.75–1.62 (1 of 20 above 1.5).
TEST(OnlineEm, StaysNearTheTruthWithoutAChange)
{
    std::vector<OnlineRun> runs;
    for (uint64_t seed : {21, 22, 23}) runs.push_back(runOnline(thesisWorld(0.05), seed, VelocityNoise{}));
    const double sV = median3(runs[0].sV, runs[1].sV, runs[2].sV);
    const double sW = median3(runs[0].sW, runs[1].sW, runs[2].sW);
    std::printf("learned s_V %.2f %.2f %.2f (true 0.50), s_W %.2f %.2f %.2f (true 0.50)\n", runs[0].sV, runs[1].sV,
                runs[2].sV, runs[0].sW, runs[1].sW, runs[2].sW);
    EXPECT_NEAR(sV, 0.50, 0.5 * 0.50);
    EXPECT_NEAR(sW, 0.50, 0.5 * 0.50);
}

TEST(OnlineEm, HistoryAndWindowStayBounded)
{
    const OnlineRun r = runOnline(thesisWorld(0.05), 5, VelocityNoise{});
    em::EmConfig ec;
    EXPECT_LE(r.max_history, std::max(ec.window, ec.lag) + 1);  // cost per step independent of T
}

TEST(OnlineEm, ConstructorValidatesItsConfig)
{
    em::EmConfig ec;
    ec.window = 5;  // < min_steps = 10
    EXPECT_THROW((em::OnlineEm<VelocityModel>(ec, {}, {}, 1)), InputError);
    ec = em::EmConfig{};
    ec.every = 0;
    EXPECT_THROW((em::OnlineEm<VelocityModel>(ec, {}, {}, 1)), InputError);
}

// An invalid smoother config set in code is an InputError at construction,
// not a silent series of skipped updates (found while porting the tests).
TEST(OnlineEm, InvalidSmootherConfigIsAnInputErrorNotSkippedUpdates)
{
    filter::BackwardSmootherConfig sc;
    sc.trajectories = 0;
    EXPECT_THROW((em::OnlineEm<VelocityModel>(em::EmConfig{}, sc, {}, 1)), InputError);
    // What happens instead: the run goes on and every update is "skipped".
    sim::SimConfig cfg = thesisWorld(0.05);
    cfg.steps = 40;
    const sim::SimResult s = sim::simulate(cfg, 3);
    filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, VelocityNoise{}, 3);
    pf.initialize();
    std::vector<std::string> warnings;
    const log::ScopedSink capture([&](log::Level, const std::string& m) { warnings.push_back(m); });
    try
    {
        em::OnlineEm<VelocityModel> online(em::EmConfig{}, sc, {}, 3);
        sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
        test::stepThrough(s.dataset, ranges, pf, 0, 0, [&](size_t, const filter::StepStats&) { online.afterStep(pf); });
        EXPECT_EQ(online.failedUpdates(), 0u) << "the config error became skipped updates; first warning: "
                                              << (warnings.empty() ? std::string("none") : warnings.front());
    }
    catch (const InputError&)
    {
    }
}

// Bounds as before (last log-evidence > first + 20; s_V > 1.0, from 0.50
// toward 4.55). Spread with the new streams (DISABLED_SpreadOverSeeds, seeds
// 1–20, 6 iterations): log-evidence gain median 139, range 55–237; s_V median
// 3.05, range 1.63–3.63: every seed passes both. A pipeline that does not
// learn gains nothing and keeps s_V = 0.50.
TEST(BatchEm, RaisesTheLogEvidence)
{
    const sim::SimResult s = sim::simulate(thesisWorld(0.5), 31);
    em::EmConfig ec;
    ec.batch_iterations = 6;
    ec.batch_burn_in = 60;
    const auto br = em::batchEm<VelocityModel>(
        [&](filter::ParticleFilter<VelocityModel>& pf) { return runAll(s, pf); }, filter::FilterConfig{},
        VelocityNoise{}, ec, {}, {}, 31);
    ASSERT_GE(br.trace.size(), 2u);
    const double sV = br.params.variance(VelocityModel::V, kOp);
    std::printf("log-evidence first %.1f last %.1f; s_V %.2f\n", br.trace.front().log_evidence,
                br.trace.back().log_evidence, sV);
    EXPECT_GT(br.trace.back().log_evidence, br.trace.front().log_evidence + 20.0);
    EXPECT_GT(sV, 1.0);  // from 0.50 toward 4.55
    EXPECT_EQ(br.trace.front().params, VelocityNoise{});
    EXPECT_EQ(br.last_mstep.names.model, std::string("velocity"));
}

TEST(BatchEm, DrivesTheFilterThroughTheCallback)
{
    // batchEm knows no dataset: each iteration it hands the callback a fresh,
    // initialised filter with that iteration's θ and the same seed, and records
    // what the callback's run gives (log-evidence, rmseOfRun of its stats).
    // Stopped by batch_iterations, it also runs the last M-step's θ through
    // the filter (a fourth, evaluation-only record), and returns the iterate
    // with the highest log-evidence.
    sim::SimConfig sc = thesisWorld(0.05);
    sc.steps = 60;
    const sim::SimResult s = sim::simulate(sc, 41);
    em::EmConfig ec;
    ec.batch_iterations = 3;
    ec.batch_burn_in = 10;
    ec.batch_tolerance = 1e-300;  // run all three
    filter::FilterConfig fc;
    fc.particles = 200;
    fc.keep_history = false;  // batchEm turns it on
    std::vector<VelocityNoise> seen;
    std::vector<double> first_x, evidence;
    std::vector<size_t> steps_at_entry;
    auto run = [&](filter::ParticleFilter<VelocityModel>& pf) {
        seen.push_back(pf.noise());
        steps_at_entry.push_back(pf.stepCount());
        first_x.push_back(pf.particles().x.at(0));
        EXPECT_TRUE(pf.config().keep_history);
        EXPECT_EQ(pf.config().particles, 200u);
        auto stats = runAll(s, pf);
        evidence.push_back(pf.logEvidence());
        return stats;
    };
    size_t rmse_calls = 0;
    auto rmse = [&](const std::vector<filter::StepStats>& st) {
        EXPECT_EQ(st.size(), 60u);
        return static_cast<double>(++rmse_calls);
    };
    const auto br = em::batchEm<VelocityModel>(run, fc, VelocityNoise{}, ec, {}, {}, 7, rmse);
    ASSERT_EQ(br.trace.size(), 4u);
    ASSERT_EQ(seen.size(), 5u);  // + the kept estimate's pass again, for its standard errors
    EXPECT_FALSE(br.converged);
    EXPECT_EQ(rmse_calls, 4u);
    for (size_t i = 0; i < 4; ++i)
    {
        EXPECT_EQ(steps_at_entry[i], 0u);
        EXPECT_EQ(first_x[i], first_x[0]);  // same seed: the same initial draw every iteration
        EXPECT_EQ(br.trace[i].params, seen[i]);
        EXPECT_EQ(br.trace[i].log_evidence, evidence[i]);
        EXPECT_EQ(br.trace[i].rmse_xy, static_cast<double>(i + 1));
        EXPECT_EQ(std::isfinite(br.trace[i].mstep_objective), i < 3) << i;  // the 4th only evaluates
    }
    EXPECT_EQ(seen[0], VelocityNoise{});
    EXPECT_NE(seen[1], seen[0]);  // the M-step's θ is what the next iteration filters with
    const size_t best = static_cast<size_t>(std::max_element(evidence.begin(), evidence.end()) - evidence.begin());
    EXPECT_EQ(br.best_iteration, best);
    EXPECT_EQ(br.params, seen[best]);  // the estimate is the iterate with the highest log-evidence
    // The extra pass is the kept one again (same noise, same seed: the same log-evidence),
    // smoothed with batch_information_trajectories trajectories.
    EXPECT_EQ(seen[4], seen[best]);
    EXPECT_EQ(evidence[4], evidence[best]);
    EXPECT_EQ(br.uncertainty().trajectories, ec.batch_information_trajectories);
    EXPECT_EQ(br.uncertainty().method, "observed (Louis)");
    for (size_t i = 0; i < 4; ++i) EXPECT_GE(br.trace[i].uncertainty.trajectories, 3u) << i;

    // Without rmseOfRun the trace says -1; a large tolerance stops after the second iteration.
    ec.batch_tolerance = 1e9;
    seen.clear();
    evidence.clear();
    const auto br2 = em::batchEm<VelocityModel>(run, fc, VelocityNoise{}, ec, {}, {}, 7);
    EXPECT_TRUE(br2.converged);
    ASSERT_EQ(br2.trace.size(), 2u);
    EXPECT_EQ(br2.trace[0].rmse_xy, -1.0);
    // Same seed, same callback: the first iteration is reproduced exactly.
    EXPECT_EQ(br2.trace[0].log_evidence, br.trace[0].log_evidence);
    EXPECT_EQ(br2.trace[1].params, br.trace[1].params);

    // An invalid config is refused before any filtering.
    ec.batch_iterations = 0;
    seen.clear();
    EXPECT_THROW(em::batchEm<VelocityModel>(run, fc, VelocityNoise{}, ec, {}, {}, 7), InputError);
    EXPECT_TRUE(seen.empty());
}

TEST(OverRelax, ExtrapolatesInLogSpace)
{
    VelocityNoise a, b;
    b.a[0][0] = 0.1;  // from 0.05
    b.b[1] = 0.1;     // from 0
    const auto r = em::overRelax(a, b, 2.0, 1e-6);
    EXPECT_NEAR(r.a[0][0], 0.2, 1e-12);
    EXPECT_EQ(r.a[1][1], a.a[1][1]);
    EXPECT_NEAR(r.b[1], 0.2, 1e-15);
    EXPECT_EQ(r.learn, b.learn);
    // ω = 1 is plain EM; an extrapolation below the floor stops at a_min.
    EXPECT_EQ(em::overRelax(a, b, 1.0, 1e-6), b);
    VelocityNoise c = a;
    c.a[0][1] = 1e-4;  // 0.05 → 1e-4: ω = 2 would give 2e-7
    EXPECT_EQ(em::overRelax(a, c, 2.0, 1e-6).a[0][1], 1e-6);
    // A zero coefficient (a_Gv) stays as the M-step left it.
    EXPECT_EQ(em::overRelax(a, b, 2.0, 1e-6).a[2][0], 0.0);
}

namespace
{
std::string validateError(const em::EmConfig& c, const std::string& where = "EmConfig",
                          const std::string& section = "em")
{
    try
    {
        c.validate(where, section);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}

std::string iniError(const std::string& text)
{
    auto ini = config::IniReader::fromText(text, "ini/em.ini");
    em::EmConfig c;
    try
    {
        c.fromIni(ini);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(EmConfig, ValidateNamesWhereSectionKeyValueAndBound)
{
    EXPECT_EQ(validateError(em::EmConfig{}), "");
    em::EmConfig c;
    c.every = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] every = 0: must be >= 1 and <= 1000000");
    c = {};
    c.lag = 0;
    EXPECT_EQ(validateError(c, "online.ini", "em_online"), "online.ini: [em_online] lag = 0: must be >= 1 and <= 1000000");
    c = {};
    c.iterations = 1001;
    EXPECT_EQ(validateError(c), "EmConfig: [em] iterations = 1001: must be >= 1 and <= 1000");
    c = {};
    c.overrelax = 0.5;
    EXPECT_EQ(validateError(c), "EmConfig: [em] overrelax = 0.5: must be in [1, 10]");
    c.overrelax = std::nan("");
    EXPECT_EQ(validateError(c), "EmConfig: [em] overrelax = nan: expected a finite number");
    c = {};
    c.min_steps = 61;
    EXPECT_EQ(validateError(c), "EmConfig: [em] min_steps = 61: must be <= window (60)");
    c = {};
    c.range_std_min_m = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] range_std_min_m = 0: must be > 0");
    c = {};
    c.bearing_std_min_deg = -1;
    EXPECT_EQ(validateError(c), "EmConfig: [em] bearing_std_min_deg = -1: must be > 0");
    c = {};
    c.memory = 1;
    EXPECT_EQ(validateError(c), "EmConfig: [em] memory = 1: must be in [0, 1)");
    c = {};
    c.start_step = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] start_step = 0: must be >= 1 and <= 100000000");
    c = {};
    c.batch_iterations = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] batch_iterations = 0: must be >= 1 and <= 10000");
    c = {};
    c.batch_tolerance = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] batch_tolerance = 0: must be > 0");
    c = {};
    c.step_size = 0.9;
    EXPECT_EQ(validateError(c), "EmConfig: [em] step_size = 0.9: must be in [1, 3]");
    c = {};
    c.change_inflation = 1.0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] change_inflation = 1: must be in [1.1, 100]");
    c = {};
    c.change_threshold = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] change_threshold = 0: must be > 0");
    c = {};
    c.change_levels = 0;
    EXPECT_EQ(validateError(c), "EmConfig: [em] change_levels = 0: must be >= 1 and <= 10");
    c = {};
    c.change_window = 5;
    EXPECT_EQ(validateError(c), "EmConfig: [em] change_window = 5: must be >= min_steps (10)");
    c.change_window = 61;
    EXPECT_EQ(validateError(c), "EmConfig: [em] change_window = 61: must be <= window (60)");
    c = {};
    c.batch_information_trajectories = 1;
    EXPECT_EQ(validateError(c), "EmConfig: [em] batch_information_trajectories = 1: must be 0 (the kept pass's own "
                                "trajectories) or >= 2 (a covariance over trajectories)");
    c = {};
    c.resmooth_every = 0;  // 0 = never: allowed
    c.batch_burn_in = 0;
    c.batch_information_trajectories = 0;
    EXPECT_EQ(validateError(c), "");

    // From an INI, the value is quoted as written there.
    EXPECT_EQ(iniError("[em]\nwindow = 0x10\n").find("ini/em.ini: [em] window = 0x10"), 0u) << iniError("[em]\nwindow = 0x10\n");
    EXPECT_EQ(iniError("[em]\noverrelax = 20\n"), "ini/em.ini: [em] overrelax = 20: must be in [1, 10]");
    EXPECT_EQ(iniError("[em]\nmin_steps = 80\n"), "ini/em.ini: [em] min_steps = 80: must be <= window (60)");
    EXPECT_EQ(iniError("[em]\nbatch_tolerance = 0e0\n"), "ini/em.ini: [em] batch_tolerance = 0e0: must be > 0");
    EXPECT_EQ(iniError("[em]\nstep_size = 2x\n").find("ini/em.ini: [em] step_size = 2x"), 0u);
    EXPECT_EQ(iniError("[em]\nchange_detection = maybe\n").find("ini/em.ini: [em] change_detection = maybe"), 0u)
        << iniError("[em]\nchange_detection = maybe\n");
}

TEST(EmConfig, IniRoundTrip)
{
    em::EmConfig a;
    a.every = 2;
    a.window = 80;
    a.lag = 7;
    a.iterations = 3;
    a.resmooth_every = 0;
    a.overrelax = 1.5;
    a.start_step = 5;
    a.min_steps = 4;
    a.batch_iterations = 9;
    a.batch_tolerance = 2.5e-4;
    a.batch_burn_in = 11;
    a.batch_information_trajectories = 77;
    a.step_size = 1.75;
    a.change_detection = !a.change_detection;
    a.change_inflation = 2.5;
    a.change_levels = 3;
    a.change_threshold = 4.5;
    a.change_window = 12;
    a.change_jump = !a.change_jump;
    a.learn_range_noise = !a.learn_range_noise;
    a.range_std_min_m = 0.125;
    a.learn_bearing_noise = !a.learn_bearing_noise;
    a.bearing_std_min_deg = 0.25;
    a.memory = 0.975;
    config::IniWriter w;
    a.toIni(w);
    auto ini = config::IniReader::fromText(w.str(), "mem.ini");
    em::EmConfig b;
    b.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(b.every, 2u);
    EXPECT_EQ(b.window, 80u);
    EXPECT_EQ(b.lag, 7u);
    EXPECT_EQ(b.iterations, 3u);
    EXPECT_EQ(b.resmooth_every, 0u);
    EXPECT_EQ(b.overrelax, 1.5);
    EXPECT_EQ(b.start_step, 5u);
    EXPECT_EQ(b.min_steps, 4u);
    EXPECT_EQ(b.batch_iterations, 9u);
    EXPECT_EQ(b.batch_tolerance, 2.5e-4);
    EXPECT_EQ(b.batch_burn_in, 11u);
    EXPECT_EQ(b.batch_information_trajectories, 77u);
    EXPECT_EQ(b.step_size, 1.75);
    EXPECT_EQ(b.change_detection, a.change_detection);
    EXPECT_EQ(b.change_inflation, 2.5);
    EXPECT_EQ(b.change_levels, 3u);
    EXPECT_EQ(b.change_threshold, 4.5);
    EXPECT_EQ(b.change_window, 12u);
    EXPECT_EQ(b.change_jump, a.change_jump);
    EXPECT_EQ(b.learn_range_noise, a.learn_range_noise);
    EXPECT_EQ(b.range_std_min_m, 0.125);
    EXPECT_EQ(b.learn_bearing_noise, a.learn_bearing_noise);
    EXPECT_EQ(b.bearing_std_min_deg, 0.25);
    EXPECT_EQ(b.memory, 0.975);
}

// A fromIni that throws leaves the config as it was (found while porting the
// tests: it used to keep the rejected overrelax = 20).
TEST(EmConfig, FailedFromIniLeavesTheConfigAsItWas)
{
    em::EmConfig c;
    auto bad = config::IniReader::fromText("[em]\noverrelax = 20\n", "ini/bad.ini");
    EXPECT_THROW(c.fromIni(bad), InputError);
    EXPECT_EQ(c.overrelax, em::EmConfig{}.overrelax);
    EXPECT_NO_THROW(c.validate());
    auto ok = config::IniReader::fromText("[em]\nwindow = 40\n", "ini/ok.ini");
    EXPECT_NO_THROW(c.fromIni(ok));
}

// How the bounds above were set: the same runs over seeds 1–20, printed (run
// with --gtest_also_run_disabled_tests --gtest_filter=*Spread*).
TEST(OnlineEm, DISABLED_SpreadOverSeeds)
{
    for (const double a_Vv : {0.5, 0.05})
    {
        const double sV_true = thesisWorld(a_Vv).true_motion.variance(0, kOp) + 9 * (a_Vv - 0.05);
        std::vector<double> v, w;
        for (uint64_t seed = 1; seed <= 20; ++seed)
        {
            const OnlineRun r = runOnline(thesisWorld(a_Vv), seed, VelocityNoise{});
            v.push_back(r.sV / sV_true);
            w.push_back(r.sW / 0.5005);
        }
        std::sort(v.begin(), v.end());
        std::sort(w.begin(), w.end());
        std::printf("online a_Vv %.2f: s_V/true median %.2f range %.2f-%.2f; s_W/true median %.2f range %.2f-%.2f\n",
                    a_Vv, 0.5 * (v[9] + v[10]), v.front(), v.back(), 0.5 * (w[9] + w[10]), w.front(), w.back());
        std::printf("  s_V/true sorted:");
        for (double x : v) std::printf(" %.2f", x);
        std::printf("\n  s_W/true sorted:");
        for (double x : w) std::printf(" %.2f", x);
        std::printf("\n");
    }
    std::vector<double> gain, sv;
    for (uint64_t seed = 1; seed <= 20; ++seed)
    {
        const sim::SimResult s = sim::simulate(thesisWorld(0.5), seed);
        em::EmConfig ec;
        ec.batch_iterations = 6;
        ec.batch_burn_in = 60;
        const auto br = em::batchEm<VelocityModel>(
            [&](filter::ParticleFilter<VelocityModel>& pf) { return runAll(s, pf); }, filter::FilterConfig{},
            VelocityNoise{}, ec, {}, {}, seed);
        gain.push_back(br.trace.back().log_evidence - br.trace.front().log_evidence);
        sv.push_back(br.params.variance(VelocityModel::V, kOp));
    }
    std::sort(gain.begin(), gain.end());
    std::sort(sv.begin(), sv.end());
    std::printf("batch: log-evidence gain median %.1f range %.1f-%.1f; s_V median %.2f range %.2f-%.2f\n",
                0.5 * (gain[9] + gain[10]), gain.front(), gain.back(), 0.5 * (sv[9] + sv[10]), sv.front(), sv.back());
    std::printf("  gain sorted:");
    for (double x : gain) std::printf(" %.0f", x);
    std::printf("\n  s_V sorted:");
    for (double x : sv) std::printf(" %.2f", x);
    std::printf("\n");
}

// The CUSUM's increment: the log ratio of the one-step predictive likelihoods
// under θ′ and θ, from the filter's own particles (docs/em.md#change-detection).
TEST(ChangeDetection, PredictiveRatioIsZeroForTheSameNoiseAndFavoursTheTruth)
{
    const sim::SimResult s = sim::simulate(thesisWorld(0.5), 41);  // s_V 0.50 → 4.55 at step 60
    using Online = em::OnlineEm<VelocityModel>;
    for (const bool atTruth : {false, true})
    {
        // The filter runs with θ = the pre-change noise (0.05 everywhere) or with the
        // post-change truth; the alternative is θ with s_V ×4.
        VelocityNoise theta;
        if (atTruth) theta.a[0][0] = 0.5;
        filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, theta, 41);
        pf.initialize();
        sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
        double sumUp = 0, maxSame = 0;
        test::stepThrough(s.dataset, ranges, pf, 0, 0, [&](size_t k, const filter::StepStats&) {
            pf.trimHistory(3);
            maxSame = std::max(maxSame, std::abs(Online::logPredictiveRatio(pf, theta, theta)));
            if (k >= 80) sumUp += Online::logPredictiveRatio(pf, theta, Online::scaled(theta, VelocityModel::V, 4.0));
        });
        EXPECT_LT(maxSame, 1e-9);
        std::printf("%s: sum over steps 81-400 of log(z(4 s_V)/z) = %.1f\n", atTruth ? "at the truth" : "too small",
                    sumUp);
        if (atTruth)
            EXPECT_LT(sumUp, 0.0);  // the truth's predictive likelihood is the larger on average
        else
            EXPECT_GT(sumUp, 20.0);  // 9x too small a V variance: the inflated model wins clearly
    }
}

namespace
{
/// Steps after the change at step 60 until the learned s_V first comes within ±25 % of
/// the truth 4.55 (row k holds the noise after step k + 1; the steps left if never).
size_t riseSteps(const OnlineRun& r, double sV_true)
{
    for (size_t k = 59; k < r.sV_steps.size(); ++k)
        if (std::abs(r.sV_steps[k] / sV_true - 1.0) <= 0.25) return k - 59;
    return r.sV_steps.size() - 59;
}
}  // namespace

// Adaptation speed with the thesis INIs' [em] (change_detection = true, step_size = 1.5,
// the other change_* keys at their defaults) on thesis case 1 (s_V 0.50 → 4.55 at step 60). Bound: median of 5 seeds ≤ 120 steps to come within ±25 %. On seeds 100–119
// with plain EM (step_size 1, change_detection off: the pace before issue 13) 3 of 20 seeds
// came within 120 steps (median 175, quartiles 145–200): a median of 5 such seeds passes
// with probability ≈ 3 %. With change detection and step size 1.5, 17 of 20 did
// (median 34.5, quartiles 23–47): it fails with probability ≈ 3 %.
TEST(OnlineEm, AdaptsWithinTensOfStepsAfterAChange)
{
    const double sV_true = 9 * 0.5 + 0.01 * 0.05 + 0.05;
    std::vector<size_t> rise;
    for (uint64_t seed : {31, 32, 33, 34, 35})
    {
        em::EmConfig ec;
        ec.change_detection = true;
        ec.step_size = 1.5;
        const OnlineRun r = runOnline(thesisWorld(0.5), seed, VelocityNoise{}, ec);
        rise.push_back(riseSteps(r, sV_true));
        std::printf("seed %d: rise %zu steps, %zu alarms, final s_V %.2f\n", static_cast<int>(seed), rise.back(),
                    r.alarms.size(), r.sV);
        EXPECT_FALSE(r.alarms.empty()) << seed;
    }
    std::sort(rise.begin(), rise.end());
    EXPECT_LE(rise[2], 120u);  // median of 5
}

namespace
{
/// change_1 = STEP (range_std | bearing_std) VALUE.
sim::Change sensorChange(int step, sim::Change::Kind kind, double value)
{
    sim::Change ch;
    ch.key = "change_1";
    ch.index = 1;
    ch.step = step;
    ch.kind = kind;
    ch.a = value;
    return ch;
}

/// The thesis world with the range std 2 → 5 m at step 100 (ini/thesis_sensor_noise_change.ini).
sim::SimConfig rangeChangeWorld()
{
    sim::SimConfig c;
    c.changes.push_back(sensorChange(100, sim::Change::Kind::RangeStd, 5.0));
    return c;
}

struct RangeRun
{
    double range_std = 0, sV = 0;
    std::vector<size_t> alarms;
    std::vector<int> alarm_channels;
    std::vector<double> range_std_steps;  ///< after step k + 1
};

/// Online EM learning the range std too, as amm-experiment's adaptive mode does.
RangeRun runLearningRange(uint64_t seed, const em::EmConfig& base)
{
    const sim::SimResult s = sim::simulate(rangeChangeWorld(), seed);
    filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, VelocityNoise{}, seed);
    pf.initialize();
    em::EmConfig ec = base;
    ec.learn_range_noise = true;
    em::OnlineEm<VelocityModel> online(ec, {}, {}, seed);
    sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
    const size_t kr = online.learnSensorNoise(
        "range",
        [&](size_t t, const motion::Pose2& x, double& ss, size_t& n) {
            if (t >= 1 && t <= s.dataset.steps.size()) ranges.addSquaredResiduals(s.dataset.steps[t - 1].ranges, x.x, x.y, ss, n);
        },
        ranges.rangeStd(), ec.range_std_min_m);
    RangeRun r;
    test::stepThrough(s.dataset, ranges, pf, 0, 0, [&](size_t, const filter::StepStats&) {
        online.afterStep(pf);
        ranges.setRangeStd(online.sensorStd(kr));
        r.range_std_steps.push_back(online.sensorStd(kr));
    });
    r.range_std = online.sensorStd(kr);
    r.sV = pf.noise().variance(VelocityModel::V, kOp);
    r.alarms = online.changeAlarms();
    r.alarm_channels = online.changeAlarmChannels();
    return r;
}
}  // namespace

// ini/thesis_sensor_noise_change.ini's setting (plain online EM): seeds 1–20 of
// amm-experiment gave σ_r ÷ truth 1.013 (0.972–1.029, 20 of 20 within ±15 %) and
// s_V ÷ truth 1.09 (0.78–1.65) at the end; without learning the range, s_V ends
// at ≈ 125×. Bounds, per seed of 3: σ_r within ±15 % of 5 m at the end and below
// 3 m before the change; s_V below 3× its true 0.50 (the motion keeps the blame off).
TEST(OnlineEm, LearnsTheRangeStdWithTheMotionNoise)
{
    for (uint64_t seed : {31, 32, 33})
    {
        const RangeRun r = runLearningRange(seed, em::EmConfig{});
        std::printf("seed %lu: range std %.2f at step 90, %.2f at the end (true 2 then 5), s_V %.2f (true 0.50)\n",
                    static_cast<unsigned long>(seed), r.range_std_steps.at(89), r.range_std, r.sV);
        EXPECT_LT(r.range_std_steps.at(89), 3.0);
        EXPECT_NEAR(r.range_std, 5.0, 0.15 * 5.0);
        EXPECT_LT(r.sV, 3.0 * 0.50);
    }
}

// With change detection the range std has CUSUMs of its own: the change at
// step 100 raises an alarm on the range group within 20 steps (without them
// the alarm came on a motion channel and s_V ended at 3.1× the truth, seeds
// 1–20 of amm-experiment; with them 1.17×). Bounds, per seed of 3: an alarm
// of the range group in steps 100–120; σ_r within ±15 % of 5 m and s_V below
// 3× its true 0.50 at the end. False alarms happen (a median of 7 per seed in
// amm-experiment, which is why the sensor-noise INI runs plain EM).
TEST(ChangeDetection, ARangeChangeIsBlamedOnTheRange)
{
    em::EmConfig ec;
    ec.change_detection = true;
    ec.step_size = 1.5;
    for (uint64_t seed : {41, 42, 43})
    {
        const RangeRun r = runLearningRange(seed, ec);
        bool range_alarm = false;
        std::printf("seed %lu: alarms (channel)", static_cast<unsigned long>(seed));
        for (size_t k = 0; k < r.alarms.size(); ++k)
        {
            std::printf(" %zu (%d)", r.alarms[k], r.alarm_channels[k]);
            range_alarm = range_alarm || (r.alarms[k] >= 100 && r.alarms[k] <= 120 && r.alarm_channels[k] == motion::kChannels);
        }
        std::printf("; range std %.2f at the end, s_V %.2f\n", r.range_std, r.sV);
        EXPECT_TRUE(range_alarm) << "seed " << seed;
        EXPECT_NEAR(r.range_std, 5.0, 0.15 * 5.0);
        EXPECT_LT(r.sV, 3.0 * 0.50);
    }
}

namespace
{
/// The thesis world observed by range and bearing (ini/thesis_bearing_noise_change.ini):
/// range std 2 m throughout, bearing std 2° → 6° at step 100.
sim::SimConfig bearingChangeWorld()
{
    sim::SimConfig c;
    c.sensor = sim::SimConfig::Sensor::RangeBearing;
    c.bearing_std_deg = 2.0;
    c.changes.push_back(sensorChange(100, sim::Change::Kind::BearingStd, 6.0));
    return c;
}

struct BearingRun
{
    double range_std = 0, bearing_std = 0, sV = 0;
    std::vector<double> bearing_std_steps;  ///< after step k + 1
    std::vector<size_t> alarms;
    std::vector<int> alarm_channels;
    size_t residual_calls = 0;  ///< of the residual callbacks
};

/// Online EM learning the range and bearing stds of a range-bearing sensor with
/// the motion noise, as amm-experiment's adaptive mode does; `grouped`: both
/// stds from one residual callback (learnSensorNoises), as amm-localize does.
BearingRun runLearningBearing(uint64_t seed, bool learn_bearing, em::EmConfig ec = {}, bool grouped = false)
{
    const sim::SimResult s = sim::simulate(bearingChangeWorld(), seed);
    filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, VelocityNoise{}, seed);
    pf.initialize();
    ec.learn_range_noise = true;
    ec.learn_bearing_noise = learn_bearing;
    em::OnlineEm<VelocityModel> online(ec, {}, {}, seed);
    sensors::RangeBearingSensor rb(s.map, sensors::RangeSensorConfig{});
    const auto& steps = s.dataset.steps;
    BearingRun r;
    // One callback per std: the range's or the bearing's residuals of each measurement.
    const auto residuals = [&](bool bearing) {
        return [&, bearing](size_t t, const motion::Pose2& x, double& ss, size_t& n) {
            ++r.residual_calls;
            double unused = 0;
            if (t >= 1 && t <= steps.size())
                rb.addSquaredResiduals(steps[t - 1].bearings, x.x, x.y, x.yaw, bearing ? unused : ss,
                                       bearing ? ss : unused, n);
        };
    };
    size_t kr = 0, kb = 1;
    if (grouped)
        kr = online.learnSensorNoises(
            {{"range", rb.rangeStd(), ec.range_std_min_m}, {"bearing", rb.bearingStd(), ec.bearing_std_min_deg}},
            [&](size_t t, const motion::Pose2& x, double* ss, size_t* n) {
                ++r.residual_calls;
                size_t m = 0;
                if (t >= 1 && t <= steps.size()) rb.addSquaredResiduals(steps[t - 1].bearings, x.x, x.y, x.yaw, ss[0], ss[1], m);
                n[0] += m;
                n[1] += m;
            });
    else
    {
        kr = online.learnSensorNoise("range", residuals(false), rb.rangeStd(), ec.range_std_min_m);
        if (learn_bearing)
            kb = online.learnSensorNoise("bearing", residuals(true), rb.bearingStd(), ec.bearing_std_min_deg);
    }
    EXPECT_EQ(online.sensorNoises(), learn_bearing ? 2u : 1u);
    EXPECT_EQ(online.sensorNoiseName(kr), "range");
    if (learn_bearing)
    {
        EXPECT_EQ(online.sensorNoiseName(kb), "bearing");
    }
    std::vector<filter::SensorModel*> sensors{&rb};
    for (size_t k = 0; k < steps.size(); ++k)
    {
        rb.setObservation(steps[k].bearings);
        pf.step(std::get<motion::VelocityControl>(steps[k].u), sensors);
        online.afterStep(pf);
        rb.setRangeStd(online.sensorStd(kr));
        if (learn_bearing) rb.setBearingStd(online.sensorStd(kb));
        r.bearing_std_steps.push_back(rb.bearingStd());
    }
    r.range_std = rb.rangeStd();
    r.bearing_std = rb.bearingStd();
    r.sV = pf.noise().variance(VelocityModel::V, kOp);
    r.alarms = online.changeAlarms();
    r.alarm_channels = online.changeAlarmChannels();
    return r;
}
}  // namespace

// [em] learn_bearing_noise: the bearing std 2° → 6° at step 100 is learned with
// the motion noise and the range std. Bounds, per seed of 3 (tuned on none of
// them; amm-experiment's figures are in the README): σ_b below 3° before the
// change and within ±15 % of 6° at the end; σ_r within ±15 % of 2 m; s_V below
// 3× its true 0.50. Without learning the bearing, EM puts the bearing errors
// into the motion noise: s_V ends above 1.5× the truth on every seed (the
// check that the test can tell the two apart).
TEST(OnlineEm, LearnsTheBearingStdWithTheMotionNoise)
{
    for (uint64_t seed : {51, 52, 53})
    {
        const BearingRun r = runLearningBearing(seed, true);
        const BearingRun fixed = runLearningBearing(seed, false);
        std::printf("seed %lu: bearing std %.2f deg at step 90, %.2f at the end (true 2 then 6); range std %.2f "
                    "(true 2); s_V %.2f (true 0.50; %.2f with the bearing std fixed at 2)\n",
                    static_cast<unsigned long>(seed), r.bearing_std_steps.at(89), r.bearing_std, r.range_std, r.sV,
                    fixed.sV);
        EXPECT_LT(r.bearing_std_steps.at(89), 3.0);
        EXPECT_NEAR(r.bearing_std, 6.0, 0.15 * 6.0);
        EXPECT_NEAR(r.range_std, 2.0, 0.15 * 2.0);
        EXPECT_LT(r.sV, 3.0 * 0.50);
        EXPECT_GT(fixed.sV, 1.5 * 0.50);
        EXPECT_EQ(fixed.bearing_std, 2.0);
    }
}

// Both stds from one residual callback (amm-localize, range-bearing data) give
// the same run to the last bit as one callback each, with half the calls; with
// change detection, so that the CUSUMs of both stds are exercised too.
TEST(OnlineEm, TwoStdsFromOneResidualCallbackLearnAsFromTwo)
{
    em::EmConfig ec;
    ec.change_detection = true;
    ec.step_size = 1.5;
    const BearingRun two = runLearningBearing(44, true, ec, false);
    const BearingRun one = runLearningBearing(44, true, ec, true);
    EXPECT_EQ(one.bearing_std_steps, two.bearing_std_steps);
    EXPECT_EQ(one.range_std, two.range_std);
    EXPECT_EQ(one.sV, two.sV);
    EXPECT_EQ(one.alarms, two.alarms);
    EXPECT_EQ(one.alarm_channels, two.alarm_channels);
    // The sensor CUSUMs did run: some alarm is the range's or the bearing's.
    EXPECT_NE(std::find_if(one.alarm_channels.begin(), one.alarm_channels.end(),
                           [](int c) { return c >= motion::kChannels; }),
              one.alarm_channels.end());
    EXPECT_EQ(2 * one.residual_calls, two.residual_calls);
}

// With change detection the second learned std (the bearing, k = 1, after the
// range) has CUSUMs of its own: the bearing change at step 100 raises an alarm
// of group kChannels + 1 within 25 steps, and σ_b ends within ±20 % of 6°.
// Bounds per seed of 2 (amm-experiment on seeds 100–119: a bearing alarm in
// steps 100–125 in 20 of 20 seeds, but a median of 18 alarms per seed, most of
// them false, which is why ini/thesis_bearing_noise_change.ini runs plain EM).
TEST(ChangeDetection, ABearingChangeIsBlamedOnTheBearing)
{
    em::EmConfig ec;
    ec.change_detection = true;
    ec.step_size = 1.5;
    for (uint64_t seed : {44, 45})
    {
        const BearingRun r = runLearningBearing(seed, true, ec);
        bool bearing_alarm = false;
        std::printf("seed %lu: alarms (channel)", static_cast<unsigned long>(seed));
        for (size_t k = 0; k < r.alarms.size(); ++k)
        {
            std::printf(" %zu (%d)", r.alarms[k], r.alarm_channels[k]);
            bearing_alarm = bearing_alarm ||
                            (r.alarms[k] >= 100 && r.alarms[k] <= 125 && r.alarm_channels[k] == motion::kChannels + 1);
        }
        std::printf("; bearing std %.2f deg at the end\n", r.bearing_std);
        EXPECT_TRUE(bearing_alarm) << "seed " << seed;
        EXPECT_NEAR(r.bearing_std, 6.0, 0.2 * 6.0);
    }
}

TEST(OnlineEm, SensorNoisesAreDeclaredBeforeTheFirstStepWithPositiveStds)
{
    em::OnlineEm<VelocityModel> online(em::EmConfig{}, {}, {}, 1);
    const auto none = [](size_t, const motion::Pose2&, double&, size_t&) {};
    EXPECT_THROW(online.learnSensorNoise("range", none, 0.0, 0.05), std::invalid_argument);
    EXPECT_THROW(online.learnSensorNoise("range", none, 2.0, 0.0), std::invalid_argument);
    EXPECT_EQ(online.learnSensorNoise("range", none, 2.0, 0.05), 0u);
    EXPECT_EQ(online.learnSensorNoise("bearing", none, 1.0, 0.05), 1u);
    EXPECT_EQ(online.sensorNoiseName(1), "bearing");
    EXPECT_EQ(online.sensorStd(1), 1.0);
    EXPECT_EQ(online.sensorStd(0), 2.0);
    // A group needs a std and a callback, each std positive.
    const auto group = [](size_t, const motion::Pose2&, double*, size_t*) {};
    EXPECT_THROW(online.learnSensorNoises({}, group), std::invalid_argument);
    EXPECT_THROW(online.learnSensorNoises({{"range", 2.0, 0.05}}, nullptr), std::invalid_argument);
    EXPECT_THROW(online.learnSensorNoises({{"range", 2.0, 0.05}, {"bearing", -1.0, 0.05}}, group),
                 std::invalid_argument);
    EXPECT_EQ(online.learnSensorNoises({{"range", 2.0, 0.05}, {"bearing", 1.0, 0.05}}, group), 2u);
    EXPECT_EQ(online.sensorNoiseName(3), "bearing");
}

namespace
{
/// The thesis world with the beacons seen only in steps 1–`seen`; θ after every step.
std::vector<VelocityNoise> blindAfter(size_t seen, size_t min_observed, size_t* uninformed)
{
    const sim::SimResult s = sim::simulate(thesisWorld(0.05), 7);
    filter::FilterConfig fc;
    VelocityNoise start = sim::SimConfig::defaultTrueMotion();
    filter::ParticleFilter<VelocityModel> pf(fc, start, 7);
    pf.initialize();
    em::EmConfig ec;
    ec.min_observed_steps = min_observed;
    em::OnlineEm<VelocityModel> online(ec, {}, {}, 7);
    sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
    std::vector<VelocityNoise> theta;
    for (size_t k = 0; k < 200; ++k)
    {
        const data::Step& st = s.dataset.steps[k];
        ranges.setObservation(st.ranges, st.range_std_m);
        std::vector<filter::SensorModel*> sensors;
        if (k < seen) sensors.push_back(&ranges);
        pf.step(data::controlOf<motion::VelocityControl>(st, k, s.dataset.source), sensors);
        online.afterStep(pf);
        theta.push_back(pf.noise());
    }
    *uninformed = online.uninformedUpdates();
    return theta;
}
}  // namespace

// A window that observed nothing says nothing about the motion noise: with
// [em] min_observed_steps the online update leaves θ exactly as it was once
// the last observed step has left the window (window 60 + lag 10), and only
// then. Without it, Monte-Carlo EM keeps moving θ on the unobserved steps
// (the drift of the sonar missions between revisits).
TEST(OnlineEm, AWindowWithoutObservationsLeavesTheNoiseUnchanged)
{
    const size_t seen = 80, span = em::EmConfig{}.window + em::EmConfig{}.lag;
    size_t uninformed = 0;
    const auto guarded = blindAfter(seen, 5, &uninformed);
    EXPECT_GT(uninformed, 50u);
    // Still learning while the window holds observed steps ...
    EXPECT_FALSE(guarded[seen - 1] == guarded[40]);
    // ... frozen once it holds fewer than 5.
    const size_t frozen = seen + span - 5;
    for (size_t k = frozen; k < guarded.size(); ++k) ASSERT_TRUE(guarded[k] == guarded[frozen]) << "step " << k + 1;
    size_t none = 0;
    const auto plain = blindAfter(seen, 0, &none);
    EXPECT_EQ(none, 0u);
    EXPECT_FALSE(plain.back() == plain[frozen]) << "without the condition θ should keep moving";
    const double s0 = guarded[frozen].variance(VelocityModel::V, kOp);
    std::printf("s_V at step %zu: %.3f; at step 200 %.3f with the condition, %.3f without\n", frozen + 1, s0,
                guarded.back().variance(VelocityModel::V, kOp), plain.back().variance(VelocityModel::V, kOp));
}

namespace
{
/// Median over steps 201–400 of |log(s_c learned ÷ true)| for V and W, online EM
/// (plain, started at the truth) on the thesis world with a_Vv = 0.5 throughout.
std::array<double, 2> settledErrors(uint64_t seed, double memory)
{
    sim::SimConfig c;
    c.true_motion.a[0][0] = 0.5;
    const sim::SimResult s = sim::simulate(c, seed);
    VelocityNoise start;
    start.a[0][0] = 0.5;
    filter::ParticleFilter<VelocityModel> pf(filter::FilterConfig{}, start, seed);
    pf.initialize();
    em::EmConfig ec;
    ec.memory = memory;
    em::OnlineEm<VelocityModel> online(ec, {}, {}, seed);
    sensors::BeaconRangeSensor ranges(s.map, sensors::RangeSensorConfig{});
    const double tV = c.true_motion.variance(VelocityModel::V, kOp), tW = c.true_motion.variance(VelocityModel::W, kOp);
    std::vector<double> eV, eW;
    test::stepThrough(s.dataset, ranges, pf, 0, 0, [&](size_t k, const filter::StepStats&) {
        online.afterStep(pf);
        if (k < 200) return;
        eV.push_back(std::abs(std::log(pf.noise().variance(VelocityModel::V, kOp) / tV)));
        eW.push_back(std::abs(std::log(pf.noise().variance(VelocityModel::W, kOp) / tW)));
    });
    const auto med = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    return {med(eV), med(eW)};
}
}  // namespace

// [em] memory: the transitions that left the window stay in the M-step with
// weight ρ^age, so in a regime that holds the estimate rests on ≈ ρ/(1 − ρ)
// more steps. amm-experiment on seeds 100–119 of this world (plain EM):
// settled_error W 0.192 → 0.066, V 0.166 → 0.150 with ρ = 0.98; on the 3 seeds
// here V gets worse (0.49 → 0.74 summed; docs/em.md: the memory steadies the
// weakly observed W, not V). Bound: the mean W error with memory below 0.7×
// the one without (a memory never filled, or forgotten every step, fails).
TEST(OnlineEm, MemoryOfPastStepsSteadiesTheEstimateWhileTheRegimeHolds)
{
    double v0 = 0, w0 = 0, v1 = 0, w1 = 0;
    for (uint64_t seed : {61, 62, 63})
    {
        const auto without = settledErrors(seed, 0.0), with = settledErrors(seed, 0.98);
        std::printf("seed %lu: settled |log| V %.3f -> %.3f, W %.3f -> %.3f with memory 0.98\n",
                    static_cast<unsigned long>(seed), without[0], with[0], without[1], with[1]);
        v0 += without[0], w0 += without[1], v1 += with[0], w1 += with[1];
    }
    std::printf("sums: V %.3f -> %.3f, W %.3f -> %.3f\n", v0, v1, w0, w1);
    EXPECT_LT(w1, 0.7 * w0);
}
