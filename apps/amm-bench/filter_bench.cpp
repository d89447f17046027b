// amm-bench: our bootstrap particle filter vs MRPT's stock
// CMonteCarloLocalization2D on the thesis world, per particle and step.
//
// The job (both filters, same dataset, generated once outside the timed loop):
//   world    the thesis world of the simulator (sim::simulate, SimConfig's
//            defaults): 4 range beacons at (100,100), (300,100), (100,300),
//            (300,300) [m], x_0 = (200, 170, 0), 100 steps, seed 7
//   motion   v = 3 m/s, w = 0.1 rad/s, Δt = 1 s; truth drawn from the velocity
//            model with the thesis noise (SimConfig::defaultTrueMotion() =
//            VelocityNoise{}), no scheduled change
//   sensing  range to every beacon each step, Gaussian noise σ = 2 m
//   filter   N particles uniform over [0,400]² × (−π,π], range likelihood σ = 2 m,
//            systematic resampling when ESS/N < 0.5
// Ours:  amm::filter::ParticleFilter<VelocityModel> fed the velocity commands, with
//        [filter]'s default proposal: the defensive mixture (α = 0.5 of the particles
//        with the V, W variances × 9, importance-weighted back), not a bootstrap;
//        weighted by sensors::BeaconRangeSensor (keep_history off).
// MRPT:  CParticleFilter::executeOn(pfStandardProposal, prSystematic, BETA 0.5) on a
//        CMonteCarloLocalization2D whose options.metricMap is a CBeaconMap
//        (rangeStd 2), fed per step a CActionRobotMovement2D whose odometry is the
//        noise-free arc of that step's velocity command (the information our
//        filter gets: MRPT's actions take odometry, not velocities), with
//        mmGaussian noise matched to the spread of our model's increment at that
//        command (matchedNoise()), and a CSensoryFrame holding a
//        CObservationBeaconRanges. The remaining difference, printed with the
//        sanity check: MRPT's increment noise is Gaussian and uncorrelated in
//        (x, y, φ), ours Gaussian in (V, W, Γ) through the arc; and MRPT's
//        proposal is the bootstrap (pfStandardProposal), ours the defensive mixture.
//
// Counter ns_per_particle_step = CPU time / (iterations · N · steps), in ns.
// BM_FilterOursThreads/N:…/threads:T: ours with [filter] threads = T, timed in
// wall-clock time (CPU time would add up the threads), the same counter per
// wall-clock particle-step; the summary prints 1 ÷ 2 threads at each N.
// Each benchmark keeps one filter (buffers and threads persist, as in a run); each
// iteration re-initialises it (untimed) and runs `steps`
// steps from the uniform start. After the benchmarks, main prints per N the
// ratio MRPT/ours and the linearity of ours (cost per particle-step at N / at 500).
//
// Extra flags besides Google Benchmark's:
//   --amm_no_sanity              skip the untimed localisation check printed first
//   --amm_profile=ours|mrpt:N:T  run one filter for T steps without Google Benchmark
//                                (for valgrind --tool=callgrind), then exit
//
// Other benchmark sources linked into this binary (smoother_bench.cpp,
// sonar_bench.cpp, laser_bench.cpp) register with BENCHMARK() and must not
// define main(); laser_bench.cpp's summary is printed after this one's.
#include <benchmark/benchmark.h>

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/maps/CBeacon.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMonteCarloLocalization2D.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "BenchCommon.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/sensors/RangeSensors.h"
#include "amm/sim/Simulator.h"

using namespace amm;

/// laser_bench.cpp: the laser job's summary.
void printLaserSummary(const std::map<std::string, double>& ns);

namespace
{
constexpr double kRangeStd_m = 2.0;
constexpr size_t kDatasetSteps = 100;
constexpr uint32_t kWorldSeed = 7;
constexpr int64_t kNs[] = {500, 5000, 50000};

/// Steps per benchmark iteration: fewer for the largest N to keep the run short.
int64_t stepsFor(int64_t N) { return N >= 50000 ? 20 : 100; }

// ---------------------------------------------------------------- the world
/// The thesis world (§4.1) from the simulator: dataset, truth x_0..x_T, map.
const sim::SimResult& world()
{
    static const sim::SimResult w = [] {
        sim::SimConfig c;  // the thesis world; no change scheduled
        c.steps = static_cast<int>(kDatasetSteps);
        c.range_std = kRangeStd_m;
        return sim::simulate(c, kWorldSeed);
    }();
    return w;
}

// ------------------------------------------------------ the same job in MRPT
struct MrptInputs
{
    mrpt::maps::CBeaconMap::Ptr map;
    std::vector<mrpt::obs::CActionCollection> actions;  ///< actions[k]: x_k → x_{k+1}
    std::vector<mrpt::obs::CSensoryFrame> frames;       ///< frames[k]: observed at x_{k+1}
};

/// MRPT's Gaussian odometry noise matched to ours at the world's command: the
/// standard deviations of the increment x_{k+1} ⊖ x_k that our velocity model
/// (VelocityNoise{}) draws at (v, w, Δt), from 20 000 draws. mmGaussian's
/// covariance is diag(σ_xy², σ_xy², σ_φ²) with σ_xy = minStdXY + a1·d + a2·|Δφ|,
/// σ_φ = minStdPHI + a3·d + a4·|Δφ|; the command is constant, so a1…a4 = 0 and the
/// minimums carry the spread (σ_xy the RMS of the x and y spreads). What differs
/// from ours: MRPT's increment is Gaussian and uncorrelated in (x, y, φ), ours is
/// Gaussian in (V, W, Γ) and bent through the arc (lateral error and heading correlated).
struct MatchedNoise
{
    double std_x = 0, std_y = 0, std_phi = 0;
    mrpt::obs::CActionRobotMovement2D::TMotionModelOptions options;
};

const MatchedNoise& matchedNoise()
{
    static const MatchedNoise m = [] {
        const auto& u = std::get<motion::VelocityControl>(world().dataset.steps.front().u);
        Rng rng = Rng::stream(kWorldSeed, Stream::Benchmark);
        constexpr int kDraws = 20000;
        double sx = 0, sy = 0, sp = 0, sxx = 0, syy = 0, spp = 0;
        for (int i = 0; i < kDraws; ++i)
        {
            const motion::Pose2 d = motion::VelocityModel::sample({0, 0, 0}, u, motion::VelocityNoise{}, rng);
            sx += d.x, sy += d.y, sp += d.yaw, sxx += d.x * d.x, syy += d.y * d.y, spp += d.yaw * d.yaw;
        }
        const auto sd = [](double s, double ss) { return std::sqrt(std::max(0.0, ss / kDraws - (s / kDraws) * (s / kDraws))); };
        MatchedNoise r;
        r.std_x = sd(sx, sxx), r.std_y = sd(sy, syy), r.std_phi = sd(sp, spp);
        r.options.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
        r.options.gaussianModel = {0.0, 0.0, 0.0, 0.0, std::sqrt(0.5 * (r.std_x * r.std_x + r.std_y * r.std_y)), r.std_phi};
        return r;
    }();
    return m;
}

const MrptInputs& mrptInputs()
{
    static const MrptInputs in = [] {
        const sim::SimResult& w = world();
        MrptInputs r;
        r.map = mrpt::maps::CBeaconMap::Create();
        for (const auto& b : w.map.beacons)
        {
            mrpt::maps::CBeacon beacon;
            beacon.m_ID = b.id;
            beacon.m_typePDF = mrpt::maps::CBeacon::pdfGauss;
            beacon.m_locationGauss.mean = mrpt::poses::CPoint3D(b.x, b.y, b.z);
            beacon.m_locationGauss.cov.setZero();  // known map: var_z = rangeStd²
            r.map->push_back(beacon);
        }
        r.map->likelihoodOptions.rangeStd = kRangeStd_m;

        const auto& mm = matchedNoise().options;
        for (size_t k = 0; k < w.dataset.steps.size(); ++k)
        {
            // The odometry MRPT reads is the command's own arc: what our filter is given.
            const auto& u = std::get<motion::VelocityControl>(w.dataset.steps[k].u);
            const motion::Pose2 arc = motion::VelocityModel::propagate({0, 0, 0}, {u.v, u.w, 0.0}, u.dt);
            mrpt::obs::CActionRobotMovement2D act;
            act.computeFromOdometry(mrpt::poses::CPose2D(arc.x, arc.y, arc.yaw), mm);
            act.timestamp = mrpt::Clock::fromDouble(w.dataset.steps[k].t);
            mrpt::obs::CActionCollection acts;
            acts.insert(act);
            r.actions.push_back(std::move(acts));

            auto obs = mrpt::obs::CObservationBeaconRanges::Create();
            obs->minSensorDistance = 0;
            obs->maxSensorDistance = 1000;
            obs->stdError = static_cast<float>(kRangeStd_m);
            obs->timestamp = act.timestamp;
            for (const auto& m : w.dataset.steps[k].ranges)
            {
                mrpt::obs::CObservationBeaconRanges::TMeasurement meas;
                meas.beaconID = m.beacon_id;
                meas.sensedDistance = static_cast<float>(m.range_m);
                obs->sensedData.push_back(meas);
            }
            mrpt::obs::CSensoryFrame sf;
            sf.insert(obs);
            r.frames.push_back(std::move(sf));
        }
        return r;
    }();
    return in;
}

void resetMrpt(mrpt::slam::CMonteCarloLocalization2D& pdf, size_t N)
{
    pdf.options.metricMap = mrptInputs().map;
    pdf.resetUniform(0, 400, 0, 400, -M_PI, M_PI, static_cast<int>(N));
}

/// Our filter's configuration: [filter]'s defaults (uniform over [0,400]², β 0.5,
/// systematic, the defensive-mixture proposal), or the bootstrap proposal.
filter::FilterConfig oursConfig(size_t N, size_t threads = 1, bool bootstrap = false)
{
    filter::FilterConfig cfg;
    cfg.particles = N;
    cfg.keep_history = false;
    cfg.threads = threads;
    if (bootstrap) cfg.proposal_mixture = 0.0;
    return cfg;
}

using OursFilter = filter::ParticleFilter<motion::VelocityModel>;

/// Our filter and its range sensor on the world.
struct Ours
{
    OursFilter pf;
    sensors::BeaconRangeSensor ranges;
    Ours(const filter::FilterConfig& cfg, uint64_t seed)
        : pf(cfg, motion::VelocityNoise{}, seed), ranges(world().map, rangeConfig())
    {
        pf.initialize();
    }
    static sensors::RangeSensorConfig rangeConfig()
    {
        sensors::RangeSensorConfig rc;
        rc.range_std_m = kRangeStd_m;
        return rc;
    }
    const filter::StepStats& step(size_t k)
    {
        const data::Step& s = world().dataset.steps[k];
        ranges.setObservation(s.ranges, s.range_std_m);
        return pf.step(std::get<motion::VelocityControl>(s.u), {&ranges});
    }
};

// --------------------------------------------------------------- benchmarks
/// Runs ours with `cfg` on the benchmark's N (range 0) for `steps` (range 1) per iteration.
void runOurs(benchmark::State& st, const filter::FilterConfig& cfg)
{
    const int64_t N = st.range(0), T = st.range(1);
    Ours ours(cfg, 1);  // one filter, as in a run: its buffers and threads persist
    for (auto _ : st)
    {
        st.PauseTiming();
        ours.pf.initialize();
        st.ResumeTiming();
        for (int64_t k = 0; k < T; ++k) benchmark::DoNotOptimize(ours.step(static_cast<size_t>(k)));
    }
    bench::setParticleStepCounters(st, N, T);
}
/// Ours with [filter]'s default proposal (the defensive mixture).
void BM_FilterOurs(benchmark::State& st) { runOurs(st, oursConfig(static_cast<size_t>(st.range(0)))); }
/// Ours with the bootstrap proposal (proposal_mixture = 0), MRPT's pfStandardProposal.
void BM_FilterOursBootstrap(benchmark::State& st)
{
    runOurs(st, oursConfig(static_cast<size_t>(st.range(0)), 1, true));
}

void BM_FilterOursThreads(benchmark::State& st)
{
    const size_t threads = static_cast<size_t>(st.range(2));
    runOurs(st, oursConfig(static_cast<size_t>(st.range(0)), threads));
    st.counters["threads"] = static_cast<double>(threads);
}

void BM_FilterMrpt(benchmark::State& st)
{
    const int64_t N = st.range(0), T = st.range(1);
    const MrptInputs& in = mrptInputs();
    const mrpt::bayes::CParticleFilter pf = bench::mrptStandardFilter();
    mrpt::slam::CMonteCarloLocalization2D pdf;
    mrpt::random::getRandomGenerator().randomize(1);
    for (auto _ : st)
    {
        st.PauseTiming();
        resetMrpt(pdf, static_cast<size_t>(N));
        st.ResumeTiming();
        for (int64_t k = 0; k < T; ++k) pf.executeOn(pdf, &in.actions[static_cast<size_t>(k)], &in.frames[static_cast<size_t>(k)]);
        benchmark::ClobberMemory();
    }
    bench::setParticleStepCounters(st, N, T);
}

void registerFilterBenchmarks()
{
    const std::pair<const char*, void (*)(benchmark::State&)> families[] = {
        {"BM_FilterOurs", BM_FilterOurs}, {"BM_FilterOursBootstrap", BM_FilterOursBootstrap}, {"BM_FilterMrpt", BM_FilterMrpt}};
    for (const auto& [name, fn] : families)
        for (int64_t N : kNs)
        {
            auto* b = benchmark::RegisterBenchmark(name, fn);
            b->Args({N, stepsFor(N)})->ArgNames({"N", "steps"})->Unit(benchmark::kMillisecond);
            if (N >= 50000) b->Iterations(2);  // ~0.1 s (ours) to ~2 s (MRPT) per iteration
        }
    for (int64_t N : {int64_t{5000}, int64_t{50000}})
        for (int64_t threads : {1, 2})
        {
            auto* b = benchmark::RegisterBenchmark("BM_FilterOursThreads", BM_FilterOursThreads);
            b->Args({N, stepsFor(N), threads})->ArgNames({"N", "steps", "threads"})->Unit(benchmark::kMillisecond);
            b->UseRealTime()->Repetitions(3)->ReportAggregatesOnly(false);
            if (N >= 50000) b->Iterations(3);
        }
}

// ------------------------------------------------------ sanity (untimed)
struct SanityResult
{
    double final_err_m = 0, mean_err_last20_m = 0;
    size_t resampled_steps = 0;
    double mean_ess_after_resample = 0;  ///< normalised ESS right after resampling (1 = equal weights)
};

SanityResult sanityOurs(size_t N)
{
    const sim::SimResult& w = world();
    Ours ours(oursConfig(N), 11);
    SanityResult r;
    double sum = 0;
    for (size_t k = 0; k < w.dataset.steps.size(); ++k)
    {
        const auto& s = ours.step(k);
        const double e = std::hypot(s.estimate.x - w.truth[k + 1].x, s.estimate.y - w.truth[k + 1].y);
        if (k + 20 >= w.dataset.steps.size()) sum += e;
        r.final_err_m = e;
        if (s.resampled)
        {
            ++r.resampled_steps;
            r.mean_ess_after_resample += 1.0;  // weights are reset to 1/N
        }
    }
    r.mean_err_last20_m = sum / 20;
    if (r.resampled_steps) r.mean_ess_after_resample /= static_cast<double>(r.resampled_steps);
    return r;
}

SanityResult sanityMrpt(size_t N)
{
    const sim::SimResult& w = world();
    const MrptInputs& in = mrptInputs();
    const mrpt::bayes::CParticleFilter pf = bench::mrptStandardFilter();
    mrpt::slam::CMonteCarloLocalization2D pdf;
    mrpt::random::getRandomGenerator().randomize(11);
    resetMrpt(pdf, N);
    SanityResult r;
    double sum = 0;
    for (size_t k = 0; k < w.dataset.steps.size(); ++k)
    {
        mrpt::bayes::CParticleFilter::TParticleFilterStats stats;
        pf.executeOn(pdf, &in.actions[k], &in.frames[k], &stats);
        // executeOn resamples when ESS/N < BETA (ESS_beforeResample is normalised).
        if (stats.ESS_beforeResample < pf.m_options.BETA)
        {
            ++r.resampled_steps;
            r.mean_ess_after_resample += pdf.ESS();
        }
        mrpt::poses::CPose2D mean;
        pdf.getMean(mean);
        const double e = std::hypot(mean.x() - w.truth[k + 1].x, mean.y() - w.truth[k + 1].y);
        if (k + 20 >= w.dataset.steps.size()) sum += e;
        r.final_err_m = e;
    }
    r.mean_err_last20_m = sum / 20;
    if (r.resampled_steps) r.mean_ess_after_resample /= static_cast<double>(r.resampled_steps);
    return r;
}

void printSanity(size_t N)
{
    const SanityResult o = sanityOurs(N), m = sanityMrpt(N);
    const MatchedNoise& mn = matchedNoise();
    const filter::FilterConfig oc = oursConfig(N);
    std::printf("job: both filters are given each step's velocity command (v, w, dt) and the 4 beacon ranges\n"
                "  ours: velocity model, proposal = defensive mixture (alpha %.2f of the particles with V, W\n"
                "        variances x %.0f, importance-weighted), not a bootstrap\n"
                "  MRPT: pfStandardProposal (bootstrap) on odometry = the command's noise-free arc, mmGaussian\n"
                "        sigma_xy %.3f m, sigma_phi %.3f rad = our increment's spread at the command (x %.3f m,\n"
                "        y %.3f m, phi %.3f rad); MRPT's is uncorrelated in (x, y, phi), ours is not\n",
                oc.proposal_mixture, oc.proposal_inflation_vw, mn.options.gaussianModel.minStdXY,
                mn.options.gaussianModel.minStdPHI, mn.std_x, mn.std_y, mn.std_phi);
    std::printf("sanity (untimed), N = %zu, %zu steps from a uniform start, position error vs truth [m]:\n", N,
                world().dataset.steps.size());
    std::printf("  %-5s final %6.2f  mean(last 20) %6.2f  resampled %3zu steps  ESS/N after resampling %.3f\n", "ours",
                o.final_err_m, o.mean_err_last20_m, o.resampled_steps, o.mean_ess_after_resample);
    std::printf("  %-5s final %6.2f  mean(last 20) %6.2f  resampled %3zu steps  ESS/N after resampling %.3f\n", "MRPT",
                m.final_err_m, m.mean_err_last20_m, m.resampled_steps, m.mean_ess_after_resample);
    if (m.resampled_steps && m.mean_ess_after_resample < 0.99)
        std::printf("  note: MRPT 2.5.8 CParticleFilter::executeOn resamples but keeps the ancestors' log-weights\n"
                    "        (performSubstitution copies log_w), so ESS/N right after resampling is %.3f, not 1.\n",
                    m.mean_ess_after_resample);
    std::fflush(stdout);
}

// ------------------------------------------------- profiling (untimed)
/// Runs one filter for `steps` steps outside Google Benchmark, for
/// `valgrind --tool=callgrind` (which cannot decode the rdtscp of benchmark's clock).
int profileRun(const std::string& spec)
{
    char which[16] = {0};
    long long N = 0, T = 0;
    if (std::sscanf(spec.c_str(), "%15[a-z]:%lld:%lld", which, &N, &T) != 3 || N <= 0 || T <= 0 ||
        T > static_cast<long long>(kDatasetSteps) || (std::strcmp(which, "ours") && std::strcmp(which, "mrpt")))
    {
        std::fprintf(stderr, "amm-bench: --amm_profile=%s: expected ours|mrpt:N:steps with 1 <= steps <= %zu\n",
                     spec.c_str(), kDatasetSteps);
        return 2;
    }
    if (std::strcmp(which, "ours") == 0)
    {
        Ours ours(oursConfig(static_cast<size_t>(N)), 1);
        for (long long k = 0; k < T; ++k) ours.step(static_cast<size_t>(k));
        std::printf("ours: N = %lld, %lld steps done\n", N, T);
    }
    else
    {
        const MrptInputs& in = mrptInputs();
        const mrpt::bayes::CParticleFilter pf = bench::mrptStandardFilter();
        mrpt::slam::CMonteCarloLocalization2D pdf;
        resetMrpt(pdf, static_cast<size_t>(N));
        for (long long k = 0; k < T; ++k)
            pf.executeOn(pdf, &in.actions[static_cast<size_t>(k)], &in.frames[static_cast<size_t>(k)]);
        std::printf("mrpt: N = %lld, %lld steps done\n", N, T);
    }
    return 0;
}

// ----------------------------------------------------------------- summary
/// Console output as usual; also keeps ns_per_particle_step of every run.
class CollectingReporter : public benchmark::ConsoleReporter
{
   public:
    explicit CollectingReporter(OutputOptions opts) : ConsoleReporter(opts) {}
    std::map<std::string, double> ns;  ///< run name → ns per particle-step
    std::map<std::string, std::vector<double>> all;  ///< run name → every repetition's

    void ReportRuns(const std::vector<Run>& runs) override
    {
        for (const auto& r : runs)
        {
            if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
            const auto it = r.counters.find("ns_per_particle_step");
            if (it == r.counters.end()) continue;
            ns[r.benchmark_name()] = it->second.value * 1e9;
            all[r.benchmark_name()].push_back(it->second.value * 1e9);
        }
        ConsoleReporter::ReportRuns(runs);
    }
};

std::string runName(const char* family, int64_t N)
{
    return std::string(family) + "/N:" + std::to_string(N) + "/steps:" + std::to_string(stepsFor(N)) +
           (N >= 50000 ? "/iterations:2" : "");
}

void printSummary(const CollectingReporter& rep)
{
    const auto get = [&](const char* fam, int64_t N) {
        const auto it = rep.ns.find(runName(fam, N));
        return it == rep.ns.end() ? NAN : it->second;
    };
    const double ours500 = get("BM_FilterOurs", 500), mrpt500 = get("BM_FilterMrpt", 500);
    bool any = false;
    for (int64_t N : kNs) any = any || !std::isnan(get("BM_FilterOurs", N)) || !std::isnan(get("BM_FilterMrpt", N));
    if (!any) return;
    std::printf("\nsummary: ns per particle-step (CPU), thesis world; ours = [filter]'s default proposal (defensive\n"
                "mixture), ours-boot = the bootstrap proposal, as MRPT's pfStandardProposal; targets: MRPT/ours >= 5,\n"
                "ours <= 100 ns at N = 5000 on one thread, ours linear in N\n");
    std::printf("  %7s %10s %10s %10s %10s %18s %18s\n", "N", "ours", "ours-boot", "MRPT", "MRPT/ours",
                "ours(N)/ours(500)", "MRPT(N)/MRPT(500)");
    for (int64_t N : kNs)
    {
        const double o = get("BM_FilterOurs", N), ob = get("BM_FilterOursBootstrap", N), m = get("BM_FilterMrpt", N);
        std::printf("  %7lld %10.1f %10.1f %10.1f %10.2f %18.2f %18.2f  %s%s\n", static_cast<long long>(N), o, ob, m,
                    m / o, o / ours500, m / mrpt500,
                    std::isnan(o) || std::isnan(m) ? "" : (m / o >= 5.0 ? "ratio met" : "ratio NOT met"),
                    N == 5000 && !std::isnan(o) ? (o <= 100.0 ? ", <= 100 ns met" : ", <= 100 ns NOT met") : "");
    }
    const double lin = get("BM_FilterOurs", 50000) / ours500;
    if (!std::isnan(lin))
        std::printf("  linearity of ours: cost per particle-step at N = 50000 is %.2f x that at N = 500 (%s)\n", lin,
                    lin < 1.5 ? "linear within 1.5x" : "NOT linear within 1.5x");
    std::fflush(stdout);
}
/// [filter] threads: 1 ÷ 2 threads per N.
void printThreadsSummary(const CollectingReporter& rep)
{
    // [filter] threads: wall-clock ns per particle-step, median of the repetitions.
    bool anyThreads = false;
    for (int64_t N : {int64_t{5000}, int64_t{50000}})
    {
        std::vector<double> t1, t2;
        for (const auto& [name, vs] : rep.all)
        {
            const std::string base = "BM_FilterOursThreads/N:" + std::to_string(N) + "/steps:" + std::to_string(stepsFor(N));
            if (name.rfind(base + "/threads:1/", 0) == 0) t1.insert(t1.end(), vs.begin(), vs.end());
            if (name.rfind(base + "/threads:2/", 0) == 0) t2.insert(t2.end(), vs.begin(), vs.end());
        }
        if (t1.empty() || t2.empty()) continue;
        if (!anyThreads)
            std::printf("\nsummary: [filter] threads, ours on the same job (wall clock, median of %zu repetitions; ns per particle-step):\n", t1.size());
        anyThreads = true;
        const auto med = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
        };
        const double a = med(t1), b = med(t2);
        std::printf("  %7lld  1 thread %8.1f  2 threads %8.1f  speed-up %.2f x (target at N = 50000: >= 1.7)\n",
                    static_cast<long long>(N), a, b, a / b);
    }
    std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv)
{
    bool sanity = true;
    // The default reporter would take colour from --benchmark_color; a custom one must do it itself.
    bool color = isatty(fileno(stdout)) != 0;
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i)
    {
        if (std::strcmp(argv[i], "--benchmark_color=false") == 0 || std::strcmp(argv[i], "--benchmark_color=no") == 0)
            color = false;
        if (std::strcmp(argv[i], "--help") == 0)  // Google Benchmark's usage follows, then it exits
            std::printf("amm-bench [--amm_no_sanity] [--amm_profile=ours|mrpt:N:steps] [Google Benchmark flags]\n"
                        "  --amm_no_sanity   skip the untimed localisation check printed first\n"
                        "  --amm_profile=... run one filter for `steps` steps (<= %zu) without Google Benchmark\n"
                        "                    (for valgrind --tool=callgrind), then exit\n"
                        "  e.g. --benchmark_filter=BM_Filter: the filter comparison and its summary only\n\n",
                        kDatasetSteps);
        if (std::strcmp(argv[i], "--amm_no_sanity") == 0)
            sanity = false;
        else if (std::strncmp(argv[i], "--amm_profile=", 14) == 0)
            return profileRun(argv[i] + 14);
        else
            args.push_back(argv[i]);
    }
    int n = static_cast<int>(args.size());
    registerFilterBenchmarks();
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
    if (sanity) printSanity(5000);
    CollectingReporter rep(color ? benchmark::ConsoleReporter::OO_ColorTabular : benchmark::ConsoleReporter::OO_Tabular);
    benchmark::RunSpecifiedBenchmarks(&rep);
    printSummary(rep);
    printThreadsSummary(rep);
    printLaserSummary(rep.ns);
    benchmark::Shutdown();
    return 0;
}
