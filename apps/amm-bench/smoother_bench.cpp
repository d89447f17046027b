// amm-bench: backward smoothers on a thesis-world history — exact FFBSi
// (O(M·N·T)) vs the independent-MH backward kernel (O(N·T) alias tables plus
// O(M·(K+1)·T) density evaluations), see modules/filter/include/amm/filter/BackwardSmoother.h.
//
// The job (history generated once per N, outside the timed loop):
//   world    the thesis world of filter_bench.cpp (sim::simulate: 4 beacons, v = 3,
//            w = 0.1, Δt = 1, range noise σ = 2 m, truth from VelocityNoise{}), T = 100
//            steps, seed 7
//   filter   amm::filter::ParticleFilter<VelocityModel>, N particles uniform over
//            [0,400]², systematic resampling when ESS/N < 0.5, keep_history on
//   smoother M = 3 trajectories over the whole window [0, 100], the velocity model's
//            two-branch density (VelocityModel::Density) at VelocityNoise{}
//
// Counters
//   density_evals     transition-density evaluations per smoothing run
//   acceptance        IMH: accepted / proposed MH moves (self-proposals count as accepted)
//   speedup_vs_ffbsi  IMH: (FFBSi CPU time per run) / (IMH CPU time per run), both
//                     measured by this file with std::clock at the same N; FFBSi's
//                     time is taken from BM_SmootherFfbsi when it ran first, otherwise
//                     measured here (untimed by the framework) before the loop.
// Target: speedup_vs_ffbsi ≥ 5 at N = 5000.
//
// No main(): filter_bench.cpp provides it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/sensors/RangeSensors.h"
#include "amm/sim/Simulator.h"

using namespace amm;

namespace
{
constexpr size_t kSteps = 100, kTrajectories = 3;
constexpr uint32_t kWorldSeed = 7;

using Filter = filter::ParticleFilter<motion::VelocityModel>;

/// The filter's history after kSteps thesis-world steps with N particles.
std::unique_ptr<Filter> thesisHistory(size_t N)
{
    sim::SimConfig world;  // the thesis world; no change scheduled
    world.steps = static_cast<int>(kSteps);
    const sim::SimResult w = sim::simulate(world, kWorldSeed);
    filter::FilterConfig cfg;
    cfg.particles = N;
    cfg.keep_history = true;
    auto pf = std::make_unique<Filter>(cfg, motion::VelocityNoise{}, 11);
    pf->initialize();
    sensors::BeaconRangeSensor ranges(w.map, {});
    for (const auto& s : w.dataset.steps)
    {
        ranges.setObservation(s.ranges, s.range_std_m);
        pf->step(std::get<motion::VelocityControl>(s.u), {&ranges});
    }
    return pf;
}

const Filter& historyFor(size_t N)
{
    static std::map<size_t, std::unique_ptr<Filter>> cache;
    auto& p = cache[N];
    if (!p) p = thesisHistory(N);
    return *p;
}

filter::SmootherResultOf<motion::VelocityModel> runSmoother(const Filter& pf, filter::SmootherMethod m, size_t K, Rng& rng)
{
    filter::BackwardSmootherConfig c;
    c.trajectories = kTrajectories;
    c.method = m;
    c.mh_steps = K;
    return filter::smoothWindow(pf, 0, kSteps, c, pf.noise(), rng);
}

std::map<size_t, double>& ffbsiSeconds()  // per N, wall seconds per run
{
    static std::map<size_t, double> s;
    return s;
}

/// Process CPU seconds since `t0` (std::clock; the smoothers are single-threaded,
/// and CPU time is not inflated by other load on the machine as wall time is).
double secondsSince(std::clock_t t0) { return static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC; }

void BM_SmootherFfbsi(benchmark::State& state)
{
    const size_t N = static_cast<size_t>(state.range(0));
    const auto& pf = historyFor(N);
    Rng rng = Rng::stream(1, Stream::Benchmark);
    size_t evals = 0;
    const std::clock_t t0 = std::clock();
    for (auto _ : state)
    {
        auto r = runSmoother(pf, filter::SmootherMethod::Ffbsi, 1, rng);
        evals = r.density_evaluations;
        benchmark::DoNotOptimize(r);
    }
    ffbsiSeconds()[N] = secondsSince(t0) / static_cast<double>(state.iterations());
    state.counters["density_evals"] = static_cast<double>(evals);
}

void BM_SmootherImh(benchmark::State& state)
{
    const size_t N = static_cast<size_t>(state.range(0)), K = static_cast<size_t>(state.range(1));
    const auto& pf = historyFor(N);
    Rng rng = Rng::stream(2, Stream::Benchmark);
    if (!ffbsiSeconds().count(N))
    {
        const int reps = 3;
        const std::clock_t t0 = std::clock();
        for (int i = 0; i < reps; ++i) benchmark::DoNotOptimize(runSmoother(pf, filter::SmootherMethod::Ffbsi, 1, rng));
        ffbsiSeconds()[N] = secondsSince(t0) / reps;
    }
    size_t evals = 0, prop = 0, acc = 0;
    const std::clock_t t0 = std::clock();
    for (auto _ : state)
    {
        auto r = runSmoother(pf, filter::SmootherMethod::Imh, K, rng);
        evals = r.density_evaluations;
        prop += r.mh_proposals;
        acc += r.mh_accepted;
        benchmark::DoNotOptimize(r);
    }
    const double imh = secondsSince(t0) / static_cast<double>(state.iterations());
    state.counters["density_evals"] = static_cast<double>(evals);
    state.counters["acceptance"] = prop ? static_cast<double>(acc) / static_cast<double>(prop) : 0.0;
    state.counters["speedup_vs_ffbsi"] = ffbsiSeconds()[N] / imh;
}
}  // namespace

BENCHMARK(BM_SmootherFfbsi)->ArgName("N")->Arg(500)->Arg(5000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SmootherImh)
    ->ArgNames({"N", "K"})
    ->Args({500, 2})
    ->Args({5000, 1})
    ->Args({5000, 2})
    ->Args({5000, 3})
    ->Unit(benchmark::kMillisecond);
