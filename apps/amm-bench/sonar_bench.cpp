// Side-scan pipeline benchmarks on the real Iver2 file (docs/sonar.md).
//
//   BM_SonarBlock/K        pre-processing + SIFT of one block of K pings
//   BM_SonarWholeFile      the whole 52 s file in blocks of 64 on one core;
//                          counter realtime_factor = file duration / CPU time
//                          (target >= 10)
//
// Data path from the compile definition AMM_DATASETS_DIR.
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "amm/sonar/SonarProcessing.h"
#include "amm/sonar/XtfReader.h"

namespace
{
const amm::sonar::XtfFile& iver2()
{
    static const amm::sonar::XtfFile x =
        amm::sonar::readXtf(std::string(AMM_DATASETS_DIR) + "/sidescan/scotsman-iver2.xtf");
    return x;
}

double fileDuration(const amm::sonar::XtfFile& x)
{
    return mrpt::Clock::toDouble(x.pings.back().timestamp) - mrpt::Clock::toDouble(x.pings.front().timestamp);
}
}  // namespace

static void BM_SonarBlock(benchmark::State& state)
{
    amm::sonar::setOpenCvThreads(1);  // one core
    const auto& x = iver2();
    const size_t k = static_cast<size_t>(state.range(0));
    const amm::sonar::ProcessingParams p;
    size_t b0 = 64, landmarks = 0, blocks = 0;  // skip block 0 (ping without navigation)
    for (auto _ : state)
    {
        if (b0 + k > x.pings.size()) b0 = 64;
        const auto r = amm::sonar::processBlock(x.pings, b0, b0 + k, p);
        if (!r.ok) throw std::runtime_error(r.skip_reason);
        landmarks += r.landmarks.size();
        ++blocks;
        b0 += k;
        benchmark::DoNotOptimize(r.landmarks.data());
    }
    state.counters["landmarks_per_block"] = benchmark::Counter(double(landmarks) / double(blocks));
    state.counters["pings_per_s"] = benchmark::Counter(double(k), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SonarBlock)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);

static void BM_SonarWholeFile(benchmark::State& state)
{
    amm::sonar::setOpenCvThreads(1);  // one core
    const auto& x = iver2();
    const amm::sonar::ProcessingParams p;
    for (auto _ : state)
    {
        size_t n = 0;
        for (size_t b0 = 0; b0 < x.pings.size(); b0 += 64)
            n += amm::sonar::processBlock(x.pings, b0, std::min(b0 + 64, x.pings.size()), p).landmarks.size();
        benchmark::DoNotOptimize(n);
    }
    // Real-time factor: seconds of sonar data processed per CPU second
    // (kIsIterationInvariantRate divides by the CPU time of the iterations).
    state.counters["realtime_factor"] =
        benchmark::Counter(fileDuration(x), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["file_s"] = fileDuration(x);
}
BENCHMARK(BM_SonarWholeFile)->Unit(benchmark::kMillisecond);
