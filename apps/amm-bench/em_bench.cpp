// Online EM benchmarks (issue targets):
//   BM_ThesisExperimentAdaptive/T:400 — the thesis experiment's adaptive filter:
//       N = 500, M = 3, EM every step, T = 400 steps; wall time per run.
//   BM_ThesisExperimentAdaptive/T:4000 — the same mission ten times longer; the
//       counter s_per_step must stay within 1.3× of T = 400 (bounded window).
//   BM_ThesisExperimentStatic/T:400 — the static filter on the same data.
// The dataset is simulated once per T outside the timed loop.
#include <benchmark/benchmark.h>

#include <map>

#include "amm/em/Em.h"
#include "amm/sensors/RangeSensors.h"
#include "amm/sim/Simulator.h"

using namespace amm;

namespace
{
const sim::SimResult& mission(int T)
{
    static std::map<int, sim::SimResult> cache;
    auto it = cache.find(T);
    if (it == cache.end())
    {
        sim::SimConfig c;  // the thesis world
        c.steps = T;
        sim::Change ch;
        ch.key = "change_1";
        ch.index = 1;
        ch.step = 60;
        ch.param = "a_Vv";
        ch.a = 0.5;
        c.changes.push_back(ch);
        it = cache.emplace(T, sim::simulate(c, 1)).first;
    }
    return it->second;
}

void runMission(benchmark::State& state, bool adaptive)
{
    const auto& s = mission(static_cast<int>(state.range(0)));
    size_t steps = 0;
    for (auto _ : state)
    {
        filter::FilterConfig fc;  // N = 500, defaults
        fc.keep_history = adaptive;
        filter::ParticleFilter<motion::VelocityModel> pf(fc, motion::VelocityNoise{}, 1);
        pf.initialize();
        sensors::BeaconRangeSensor ranges(s.map, {});
        em::OnlineEm<motion::VelocityModel> online(em::EmConfig{}, filter::BackwardSmootherConfig{}, em::MStepOptions{}, 1);
        for (const auto& st : s.dataset.steps)
        {
            ranges.setObservation(st.ranges, st.range_std_m);
            pf.step(std::get<motion::VelocityControl>(st.u), {&ranges});
            if (adaptive) online.afterStep(pf);
        }
        benchmark::DoNotOptimize(pf.noise());
        steps += s.dataset.steps.size();
    }
    // CPU seconds per filter step (printed with an SI prefix: 5m = 5 ms).
    state.counters["s_per_step"] =
        benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_ThesisExperimentAdaptive(benchmark::State& state) { runMission(state, true); }
void BM_ThesisExperimentStatic(benchmark::State& state) { runMission(state, false); }
}  // namespace

BENCHMARK(BM_ThesisExperimentAdaptive)->ArgName("T")->Arg(400)->Arg(4000)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_ThesisExperimentStatic)->ArgName("T")->Arg(400)->Unit(benchmark::kMillisecond);
