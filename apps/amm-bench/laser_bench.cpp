// amm-bench, laser part: our filter and MRPT's CMonteCarloLocalization2D on
// the same laser job, per particle and step, and the floor both stand on.
//
// The job (generated once, outside the timed loop):
//   world    ini/laser_world.ini's laser world (datasets/laser/office.png,
//            5 cm cells), 50 steps of its route from the start, seed 7, no
//            scheduled change (the first 50 steps precede it)
//   sensing  a 271-ray, 270° scan per step; MRPT's likelihood field LF_Trun,
//            LF_decimation 5, LF_stdHit 0.05 ([MetricMap_occupancyGrid_00_likelihoodOpts]
//            of ini/laser_world.ini), each filter on its own copy of the same grid
//   start    the same N particles for both: ours drawn Gaussian around the
//            start (σ 0.1 m, 3°), copied into MRPT's particle set
// Ours:  ParticleFilter<OdometryModel> (the defensive mixture proposal of
//        [filter], keep_history off) weighted by sensors::MetricMapSensor.
// MRPT:  CParticleFilter::executeOn (pfStandardProposal, prSystematic,
//        BETA 0.5, no KLD) on a CMonteCarloLocalization2D whose
//        options.metricMap is a CMultiMetricMap with the grid, fed the
//        rawlog's CActionRobotMovement2D (MRPT's default noise) and a
//        CSensoryFrame with the scan.
// Floor: BM_LaserLikelihood: only MRPT's computeObservationLikelihood at the
//        N particle poses of each step, as both filters call it (no motion,
//        no weights, no resampling).
// Counter ns_per_particle_step as in filter_bench.cpp; printLaserSummary()
// prints the ratio ours/MRPT and what share of each is the likelihood.
#include <benchmark/benchmark.h>

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMonteCarloLocalization2D.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "BenchCommon.h"
#include "amm/config/IniReader.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/maps/MetricMap.h"
#include "amm/sensors/MetricMapSensor.h"
#include "amm/sim/LaserWorld.h"

using namespace amm;

namespace
{
constexpr int kSteps = 50;
constexpr uint64_t kSeed = 7;
constexpr int64_t kLaserNs[] = {500, 5000};

struct LaserJob
{
    sim::SimResult world;
    std::shared_ptr<const maps::MetricMap> ours;       ///< our filter's grid
    std::shared_ptr<const maps::MetricMap> mrptMaps;   ///< MRPT's filter's copy (same file, same options)
    std::vector<mrpt::obs::CActionCollection> actions;
    std::vector<mrpt::obs::CSensoryFrame> frames;
    filter::FilterConfig filter;
};

const LaserJob& job()
{
    static const LaserJob j = [] {
        const std::string iniPath = std::string(AMM_SOURCE_DIR) + "/ini/laser_world.ini";
        config::IniReader ini(iniPath);
        LaserJob r;
        sim::SimConfig sim;
        sim.fromIni(ini);
        sim.steps = kSteps;
        sim.changes.clear();
        sim::LaserWorldConfig laser;
        laser.fromIni(ini);
        maps::MetricMapConfig mc;
        mc.fromIni(ini);
        r.filter.fromIni(ini);
        r.filter.keep_history = false;
        const std::string mapFile = (std::filesystem::path(iniPath).parent_path() / laser.map_file).string();
        r.ours = maps::MetricMap::load(mc, mapFile);
        r.mrptMaps = maps::MetricMap::load(mc, mapFile);
        r.world = sim::simulateLaser(sim, laser, r.ours, kSeed);
        for (const auto& s : r.world.dataset.steps)
        {
            mrpt::obs::CActionCollection acts;
            acts.insert(*s.odometry_action);
            r.actions.push_back(std::move(acts));
            mrpt::obs::CSensoryFrame sf;
            for (const auto& o : s.other) sf.insert(o);
            r.frames.push_back(std::move(sf));
        }
        return r;
    }();
    return j;
}

using Filter = filter::ParticleFilter<motion::OdometryModel>;

struct Ours
{
    Filter pf;
    sensors::MetricMapSensor sensor;
    Ours(size_t N, uint64_t seed) : pf(config(N), motion::OdometryNoise{}, seed), sensor(job().ours) { pf.initialize(); }
    static filter::FilterConfig config(size_t N)
    {
        filter::FilterConfig c = job().filter;
        c.particles = N;
        return c;
    }
    void step(size_t k)
    {
        const auto& s = job().world.dataset.steps[k];
        sensor.setObservation(s.observations);
        benchmark::DoNotOptimize(pf.step(std::get<motion::OdometryControl>(s.u), {&sensor}));
    }
};

/// MRPT's filter started from our initial particles.
void resetMrpt(mrpt::slam::CMonteCarloLocalization2D& pdf, size_t N, uint64_t seed)
{
    Filter init(Ours::config(N), motion::OdometryNoise{}, seed);
    init.initialize();
    const auto& p = init.particles();
    pdf.resetDeterministic(mrpt::math::TPose2D(0, 0, 0), N);
    for (size_t i = 0; i < N; ++i)
    {
        pdf.m_particles[i].d = mrpt::math::TPose2D(p.x[i], p.y[i], p.yaw[i]);
        pdf.m_particles[i].log_w = 0;
    }
    // MRPT's filter needs a non-const map; computeObservationLikelihood fills its caches either way.
    pdf.options.metricMap = std::const_pointer_cast<mrpt::maps::CMultiMetricMap>(
        std::shared_ptr<const mrpt::maps::CMultiMetricMap>(job().mrptMaps, &job().mrptMaps->mrpt()));
}

void BM_LaserOurs(benchmark::State& st)
{
    const int64_t N = st.range(0);
    std::optional<Ours> ours;
    uint64_t seed = 1;
    for (auto _ : st)
    {
        st.PauseTiming();
        ours.emplace(static_cast<size_t>(N), seed++);
        st.ResumeTiming();
        for (size_t k = 0; k < kSteps; ++k) ours->step(k);
    }
    bench::setParticleStepCounters(st, N, static_cast<int64_t>(kSteps));
}

void BM_LaserMrpt(benchmark::State& st)
{
    const int64_t N = st.range(0);
    const auto& j = job();
    const auto pf = bench::mrptStandardFilter();
    mrpt::slam::CMonteCarloLocalization2D pdf;
    mrpt::random::getRandomGenerator().randomize(1);
    uint64_t seed = 1;
    for (auto _ : st)
    {
        st.PauseTiming();
        resetMrpt(pdf, static_cast<size_t>(N), seed++);
        st.ResumeTiming();
        for (size_t k = 0; k < kSteps; ++k) pf.executeOn(pdf, &j.actions[k], &j.frames[k]);
        benchmark::ClobberMemory();
    }
    bench::setParticleStepCounters(st, N, static_cast<int64_t>(kSteps));
}

/// The floor: MRPT's likelihood at N poses spread around each step's truth.
void BM_LaserLikelihood(benchmark::State& st)
{
    const int64_t N = st.range(0);
    const auto& j = job();
    Rng rng(3);
    std::vector<mrpt::poses::CPose3D> poses;
    for (size_t k = 0; k < kSteps; ++k)
        for (int64_t i = 0; i < N; ++i)
        {
            const auto& x = j.world.truth[k + 1];
            poses.emplace_back(x.x + rng.gaussian(0, 0.05), x.y + rng.gaussian(0, 0.05), 0, x.yaw + rng.gaussian(0, 0.02), 0, 0);
        }
    const auto& m = j.ours->mrpt();
    for (auto _ : st)
    {
        double sum = 0;
        for (size_t k = 0; k < kSteps; ++k)
        {
            const auto& obs = *j.world.dataset.steps[k].observations[0].obs;
            for (int64_t i = 0; i < N; ++i) sum += m.computeObservationLikelihood(obs, poses[k * static_cast<size_t>(N) + static_cast<size_t>(i)]);
        }
        benchmark::DoNotOptimize(sum);
    }
    bench::setParticleStepCounters(st, N, static_cast<int64_t>(kSteps));
}

bool registered = [] {
    for (int64_t N : kLaserNs)
    {
        benchmark::RegisterBenchmark("BM_LaserOurs", BM_LaserOurs)->Arg(N)->ArgName("N")->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark("BM_LaserMrpt", BM_LaserMrpt)->Arg(N)->ArgName("N")->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark("BM_LaserLikelihood", BM_LaserLikelihood)->Arg(N)->ArgName("N")->Unit(benchmark::kMillisecond);
    }
    return true;
}();
}  // namespace

/// Called by main (filter_bench.cpp) with every run's ns per particle-step.
void printLaserSummary(const std::map<std::string, double>& ns)
{
    auto get = [&](const char* fam, int64_t N) {
        const auto it = ns.find(std::string(fam) + "/N:" + std::to_string(N));
        return it == ns.end() ? NAN : it->second;
    };
    bool any = false;
    for (int64_t N : kLaserNs) any = any || !std::isnan(get("BM_LaserOurs", N)) || !std::isnan(get("BM_LaserMrpt", N));
    if (!any) return;
    std::printf("\nsummary: laser job, ns per particle-step (CPU), target: ours <= 1.0 x MRPT (both call MRPT's likelihood)\n");
    std::printf("  %6s %10s %10s %12s %10s %18s %18s\n", "N", "ours", "MRPT", "likelihood", "ours/MRPT",
                "likelihood/ours", "likelihood/MRPT");
    for (int64_t N : kLaserNs)
    {
        const double o = get("BM_LaserOurs", N), m = get("BM_LaserMrpt", N), l = get("BM_LaserLikelihood", N);
        std::printf("  %6lld %10.1f %10.1f %12.1f %10.2f %18.2f %18.2f  %s\n", static_cast<long long>(N), o, m, l, o / m,
                    l / o, l / m, std::isnan(o) || std::isnan(m) ? "" : (o <= m ? "met" : "NOT met"));
    }
    std::fflush(stdout);
}
