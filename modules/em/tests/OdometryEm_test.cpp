// EM learns the odometry model's noise from data that follow the model with
// known noise (OdometryWorld.h): the learned variances at the two operating
// points of the data (straight legs, turns) near the truth (bounds: see each test).
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "FilterRun.h"
#include "OdometryWorld.h"
#include "amm/core/Log.h"
#include "amm/em/Em.h"

using namespace amm;
using motion::OdometryModel;
using motion::OdometryNoise;

namespace
{
constexpr double kRangeStd = 0.02;

OdometryNoise truthParams()
{
    OdometryNoise p;
    constexpr double kDeg = kDegToRad;
    p.a = {{{0.1 * 0.1, 1e-6, 0.01 * 0.01},                                     // X: 10 % of d, 1 cm
            {0.05 * 0.05, 1e-6, 0.01 * 0.01},                                   // Y: 5 % of d, 1 cm
            {0.1 * kDeg * kDeg, 0.1 * 0.1, (0.5 * kDeg) * (0.5 * kDeg)}}};  // P: 0.3°/√m, 10 %, 0.5°
    return p;
}

filter::FilterConfig filterConfig()
{
    filter::FilterConfig fc;
    fc.particles = 800;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = 2.0;
    fc.init_y_m = 2.0;
    fc.init_yaw_deg = 0.0;
    fc.init_std_xy_m = 0.1;
    fc.init_std_yaw_deg = 2.0;
    return fc;
}

std::vector<filter::StepStats> run(const test::OdometryWorld& w, filter::ParticleFilter<OdometryModel>& pf)
{
    return test::stepThrough(w.ds, w.map, kRangeStd, pf);
}
}  // namespace

TEST(OdometryEm, BatchEmLearnsKnownOdometryNoise)
{
    const OdometryNoise truth = truthParams();
    const auto w = test::odometryWorld(400, truth, kRangeStd, 11);
    em::EmConfig ec;
    ec.batch_iterations = 15;
    const OdometryNoise start;  // MRPT's defaults
    const auto br = em::batchEm<OdometryModel>([&](filter::ParticleFilter<OdometryModel>& pf) { return run(w, pf); },
                                               filterConfig(), start, ec, {}, {}, 5);
    ASSERT_FALSE(br.trace.empty());
    EXPECT_STREQ(br.last_mstep.names.model, "odometry");
    struct Op
    {
        const char* name;
        double d, r;
        double factor;  ///< bound on learned/true (and its inverse)
    };
    // X and Y (the translation channels) at both operating points: within a
    // factor of the truth and closer to it than the start (which is 2–5×
    // off). Not ±20 %: on this world the maximum-likelihood estimate itself
    // spreads by about ±10–25 % (README "Calibrate your robot's odometry
    // noise"), and EM is slow along the Y/P ridge. P (the heading) is weakly
    // identifiable from ranges and only reported.
    // The factors (formerly 1.6 at both points, set on the old random stream)
    // come from DISABLED_SpreadOverSeeds (seeds 1–20, world and filter): the
    // learned/true ratios spread over 0.76–1.24 (X) and 0.81–1.63 (Y) on the
    // straight legs, and over 0.61–2.23 (X) and 0.45–2.35 (Y) at the turns;
    // the bound is the largest factor seen over the 20 seeds at that point,
    // rounded up: 1.7 straight, 2.5 turn. Not learning fails the "closer than
    // the start" check at every point (it held for all 80 seed × point ×
    // channel cases) and the straight-leg bound for X (start/true = 0.21).
    for (const Op op : {Op{"straight", 0.2, 0.0, 1.7}, Op{"turn", 0.05, 0.25, 2.5}})
        for (int c = 0; c < 3; ++c)
        {
            const motion::Regressor r{op.d, op.r};
            const double s_true = truth.variance(c, r), s_learned = br.params.variance(c, r),
                         s_start = start.variance(c, r);
            const char* name = OdometryNoise::names().channel[c];
            std::cout << op.name << " s_" << name << ": start/true " << s_start / s_true << ", learned/true "
                      << s_learned / s_true << "\n";
            if (c == OdometryModel::P) continue;
            EXPECT_GT(s_learned / s_true, 1 / op.factor) << op.name << " channel " << name;
            EXPECT_LT(s_learned / s_true, op.factor) << op.name << " channel " << name;
            EXPECT_LT(std::abs(std::log(s_learned / s_true)), std::abs(std::log(s_start / s_true)))
                << op.name << " channel " << name;
        }
}

TEST(OdometryEm, OnlineEmRunsOnOdometryAndMovesTowardTheTruth)
{
    const OdometryNoise truth = truthParams();
    const auto w = test::odometryWorld(1200, truth, kRangeStd, 12);
    const OdometryNoise start;
    filter::ParticleFilter<OdometryModel> pf(filterConfig(), start, 3);
    pf.initialize();
    em::OnlineEm<OdometryModel> online({}, {}, {}, 3);
    sensors::RangeSensorConfig rc;
    rc.range_std_m = kRangeStd;
    sensors::BeaconRangeSensor ranges(w.map, rc);
    test::stepThrough(w.ds, ranges, pf, 0, 0, [&](size_t, const filter::StepStats&) { online.afterStep(pf); });
    EXPECT_GT(online.updates(), 200u);
    EXPECT_EQ(online.failedUpdates(), 0u);
    for (auto [d, r] : {std::pair{0.2, 0.0}, {0.05, 0.25}})
        for (int c = 0; c < 3; ++c)
            std::cout << "online d=" << d << " ch " << c << " learned/true "
                      << pf.noise().variance(c, {d, r}) / truth.variance(c, {d, r}) << "\n";
    // X on the straight legs: the default starts 4× too low in variance.
    const double ratio = pf.noise().variance(OdometryModel::X, {0.2, 0.0}) / truth.variance(OdometryModel::X, {0.2, 0.0});
    EXPECT_LT(start.variance(OdometryModel::X, {0.2, 0.0}) / truth.variance(OdometryModel::X, {0.2, 0.0}), 0.3);
    std::cout << "online: s_X(straight) learned/true " << ratio << "\n";
    // ±0.5 (formerly ±0.35, set on the old random stream): over seeds 1–20
    // (DISABLED_SpreadOverSeeds) the ratio spread over 0.54–1.37 (median
    // 0.89); ±0.5 is that range rounded out. Not learning stays at 0.21.
    EXPECT_NEAR(ratio, 1.0, 0.5);
}

TEST(OdometryEm, StandingRobotAndHugeIncrementsStayFinite)
{
    // Zero odometry increments (a robot standing still: d = Δφ = 0, only the
    // constant terms act) and a 1 km jump in the odometry: EM keeps running,
    // never produces NaN and keeps every coefficient at or above its floor.
    const OdometryNoise truth = truthParams();
    auto w = test::odometryWorld(120, truth, kRangeStd, 21);
    for (size_t k = 0; k < 60; ++k) w.ds.steps[k].u = motion::OdometryControl{0, 0, 0, 1.0};
    w.ds.steps[90].u = motion::OdometryControl{1000.0, 0, 0, 1.0};
    em::EmConfig ec;
    ec.batch_iterations = 3;
    const em::MStepOptions mo;
    // After the jump the ranges are far from every particle: the sensor model
    // skips them with a warning (captured here, counted below).
    size_t warnings = 0;
    const log::ScopedSink quiet([&](log::Level l, const std::string&) { warnings += l == log::Level::Warning; });
    const auto br = em::batchEm<OdometryModel>([&](filter::ParticleFilter<OdometryModel>& pf) { return run(w, pf); },
                                               filterConfig(), OdometryNoise{}, ec, {}, mo, 5);
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k)
        {
            EXPECT_TRUE(std::isfinite(br.params.a[c][k]));
            EXPECT_GE(br.params.a[c][k], mo.a_min);
        }
    for (const auto& it : br.trace) EXPECT_TRUE(std::isfinite(it.log_evidence));
    EXPECT_GT(warnings, 0u);
}

// How the bounds above were set: the same runs over seeds 1–20 (world and
// filter), printed (run with --gtest_also_run_disabled_tests --gtest_filter=*Spread*).
TEST(OdometryEm, DISABLED_SpreadOverSeeds)
{
    const OdometryNoise truth = truthParams(), start;
    const motion::Regressor ops[2] = {{0.2, 0.0}, {0.05, 0.25}};
    std::vector<double> ratio[2][2], online;
    size_t not_closer = 0;
    for (uint64_t seed = 1; seed <= 20; ++seed)
    {
        const auto w = test::odometryWorld(400, truth, kRangeStd, seed);
        em::EmConfig ec;
        ec.batch_iterations = 15;
        const auto br = em::batchEm<OdometryModel>(
            [&](filter::ParticleFilter<OdometryModel>& pf) { return run(w, pf); }, filterConfig(), start, ec, {}, {},
            seed + 100);
        for (int o = 0; o < 2; ++o)
            for (int c = 0; c < 2; ++c)
            {
                const double q = br.params.variance(c, ops[o]) / truth.variance(c, ops[o]);
                ratio[o][c].push_back(q);
                not_closer += std::abs(std::log(q)) >= std::abs(std::log(start.variance(c, ops[o]) / truth.variance(c, ops[o])));
            }
        const auto w2 = test::odometryWorld(1200, truth, kRangeStd, seed + 200);
        filter::ParticleFilter<OdometryModel> pf(filterConfig(), start, seed + 300);
        pf.initialize();
        em::OnlineEm<OdometryModel> em({}, {}, {}, seed + 300);
        sensors::RangeSensorConfig rc;
        rc.range_std_m = kRangeStd;
        sensors::BeaconRangeSensor ranges(w2.map, rc);
        test::stepThrough(w2.ds, ranges, pf, 0, 0, [&](size_t, const filter::StepStats&) { em.afterStep(pf); });
        online.push_back(pf.noise().variance(OdometryModel::X, ops[0]) / truth.variance(OdometryModel::X, ops[0]));
    }
    auto show = [](const char* what, std::vector<double> v) {
        std::sort(v.begin(), v.end());
        std::printf("%s: median %.3f range %.3f-%.3f (sorted:", what, 0.5 * (v[9] + v[10]), v.front(), v.back());
        for (double x : v) std::printf(" %.2f", x);
        std::printf(")\n");
    };
    show("batch straight s_X", ratio[0][0]);
    show("batch straight s_Y", ratio[0][1]);
    show("batch turn s_X", ratio[1][0]);
    show("batch turn s_Y", ratio[1][1]);
    show("online straight s_X", online);
    std::printf("batch: %zu of 80 (seed, point, channel) not closer to the truth than the start\n", not_closer);
}
