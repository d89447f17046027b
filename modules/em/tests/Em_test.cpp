// The EM loop end to end on the thesis world (sim → filter → smoother → M-step).
// Fixed seeds; tolerances from the spread seen over seeds (README "Measured
// figures"), wide enough for Monte Carlo noise, narrow enough to catch a
// pipeline that does not learn (e.g. a wrong sign in the E-step) or diverges.
#include "amm/em/Em.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "amm/em/EffectiveVariance.h"
#include "amm/sim/Simulator.h"

using namespace amm;

namespace
{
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
    size_t max_history = 0, updates = 0;
};

OnlineRun runOnline(const sim::SimConfig& sc, uint64_t seed, const motion::MotionParams& start)
{
    const sim::SimResult s = sim::simulate(sc, seed);
    filter::FilterConfig fc;
    em::EmConfig ec;
    filter::ParticleFilter pf(fc, s.map, start, seed);
    pf.initialize();
    em::OnlineEm online(ec, {}, {}, seed);
    OnlineRun r;
    for (const auto& st : s.dataset.steps)
    {
        pf.step(st);
        online.afterStep(pf);
        r.max_history = std::max(r.max_history, pf.history().size());
    }
    r.sV = em::EffectiveVariance::of(pf.params(), motion::Channel::V, 3.0, 0.1);
    r.sW = em::EffectiveVariance::of(pf.params(), motion::Channel::W, 3.0, 0.1);
    r.updates = online.updates();
    return r;
}

double median3(double a, double b, double c) { return std::max(std::min(a, b), std::min(std::max(a, b), c)); }
}  // namespace

TEST(OnlineEm, LearnsTheLargerNoiseAfterAChange)
{
    // Thesis Table 4.2 case 1: s_V 0.50 → 4.55 at step 60; the filter starts at 0.05 everywhere.
    std::vector<OnlineRun> runs;
    for (uint64_t seed : {11, 12, 13}) runs.push_back(runOnline(thesisWorld(0.5), seed, motion::MotionParams{}));
    const double sV = median3(runs[0].sV, runs[1].sV, runs[2].sV);
    const double sW = median3(runs[0].sW, runs[1].sW, runs[2].sW);
    std::printf("learned s_V %.2f %.2f %.2f (true 4.55), s_W %.2f %.2f %.2f (true 0.50)\n", runs[0].sV, runs[1].sV,
                runs[2].sV, runs[0].sW, runs[1].sW, runs[2].sW);
    EXPECT_GT(sV, 0.5 * 4.55);  // static would stay at 0.50
    EXPECT_LT(sV, 1.5 * 4.55);
    EXPECT_GT(sW, 0.5 * 0.50);
    EXPECT_LT(sW, 2.0 * 0.50);
    for (const auto& r : runs) EXPECT_GT(r.updates, 300u);
}

TEST(OnlineEm, StaysNearTheTruthWithoutAChange)
{
    std::vector<OnlineRun> runs;
    for (uint64_t seed : {21, 22, 23}) runs.push_back(runOnline(thesisWorld(0.05), seed, motion::MotionParams{}));
    const double sV = median3(runs[0].sV, runs[1].sV, runs[2].sV);
    const double sW = median3(runs[0].sW, runs[1].sW, runs[2].sW);
    std::printf("learned s_V %.2f %.2f %.2f (true 0.50), s_W %.2f %.2f %.2f (true 0.50)\n", runs[0].sV, runs[1].sV,
                runs[2].sV, runs[0].sW, runs[1].sW, runs[2].sW);
    EXPECT_NEAR(sV, 0.50, 0.5 * 0.50);
    EXPECT_NEAR(sW, 0.50, 0.5 * 0.50);
}

TEST(OnlineEm, HistoryAndWindowStayBounded)
{
    const OnlineRun r = runOnline(thesisWorld(0.05), 5, motion::MotionParams{});
    em::EmConfig ec;
    EXPECT_LE(r.max_history, std::max(ec.window, ec.lag) + 1);  // cost per step independent of T
}

TEST(BatchEm, RaisesTheLogEvidence)
{
    const sim::SimResult s = sim::simulate(thesisWorld(0.5), 31);
    em::EmConfig ec;
    ec.batch_iterations = 6;
    ec.batch_burn_in = 60;
    const em::BatchResult br = em::batchEm(s.dataset, s.map, filter::FilterConfig{}, motion::MotionParams{}, ec, {}, {}, 31);
    ASSERT_GE(br.trace.size(), 2u);
    std::printf("log-evidence first %.1f last %.1f; s_V %.2f\n", br.trace.front().log_evidence,
                br.trace.back().log_evidence, em::EffectiveVariance::of(br.params, motion::Channel::V, 3, 0.1));
    EXPECT_GT(br.trace.back().log_evidence, br.trace.front().log_evidence + 20.0);
    EXPECT_GT(em::EffectiveVariance::of(br.params, motion::Channel::V, 3, 0.1), 1.0);  // from 0.50 toward 4.55
}

TEST(OverRelax, ExtrapolatesInLogSpace)
{
    motion::MotionParams a, b;
    b.a[0][0] = 0.1;  // from 0.05
    const auto r = em::overRelax(a, b, 2.0, 1e-6);
    EXPECT_NEAR(r.a[0][0], 0.2, 1e-12);
    EXPECT_EQ(r.a[1][1], a.a[1][1]);
}
