#include "amm/sim/Simulator.h"

#include <gtest/gtest.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationBearingRange.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "amm/data/Dataset.h"
#include "amm/config/IniReader.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Rawlog.h"
#include "amm/io/Tum.h"
#include "amm/core/Random.h"
#include "amm/motion/CActionVelocity.h"
#include "amm/motion/MotionConfig.h"
#include "amm/motion/registerClasses.h"

namespace fs = std::filesystem;
using namespace amm;
using motion::VelocityControl;

namespace
{
const VelocityControl& velocityOf(const data::Step& s) { return std::get<VelocityControl>(s.u); }

double param(const motion::VelocityNoise& p, const std::string& name)
{
    return motion::parameter(p, motion::VelocityNoise::names(), name);
}

sim::SimConfig simConfig(const std::string& text)
{
    auto ini = config::IniReader::fromText(text, "test.ini");
    sim::SimConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    return c;
}

std::string slurp(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

fs::path tempDir(const std::string& name)
{
    const fs::path d = fs::temp_directory_path() / ("amm_sim_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(d);
    return d;
}

struct Moments
{
    double mean = 0, var = 0;  ///< mean and variance about a known mean 0
    size_t n = 0;
};

/// Mean and (known-mean) variance of e_V = V − E[V] or e_W over steps [k0, k1].
Moments errors(const sim::SimResult& r, int k0, int k1, bool rotation, bool centred)
{
    Moments m;
    double s = 0, s2 = 0;
    for (int k = k0; k <= k1; ++k)
    {
        const auto& u = velocityOf(r.dataset.steps[k - 1]);
        const auto& d = r.true_drift[k - 1];
        const auto& p = r.true_params[k - 1];
        const double e = rotation ? r.true_velocities[k - 1].W - (u.w * d.mul_W - d.add_W + p.b[1])
                                  : r.true_velocities[k - 1].V - (u.v * d.mul_V - d.add_V + p.b[0]);
        const double raw = centred ? e : (rotation ? r.true_velocities[k - 1].W - u.w : r.true_velocities[k - 1].V - u.v);
        s += raw;
        s2 += e * e;
        ++m.n;
    }
    m.mean = s / m.n;
    m.var = s2 / m.n;
    return m;
}

/// n·ŝ/s ~ χ²_n: relative tolerance of ŝ at ~4.5 standard deviations.
double chi2RelTol(size_t n) { return 4.5 * std::sqrt(2.0 / n); }
}  // namespace

TEST(Simulator, SameSeedSameDatasetAndBytes)
{
    const auto cfg = simConfig("[simulation]\nsteps = 120\n[changes]\nchange_1 = 60 set a_Vv 0.5\nchange_2 = 90 range_std 5\n");
    const auto a = sim::simulate(cfg, 42), b = sim::simulate(cfg, 42), c = sim::simulate(cfg, 43);
    ASSERT_EQ(a.dataset.steps.size(), 120u);
    ASSERT_EQ(a.truth.size(), 121u);
    for (size_t k = 0; k < a.dataset.steps.size(); ++k)
    {
        EXPECT_EQ(velocityOf(a.dataset.steps[k]).v, velocityOf(b.dataset.steps[k]).v);
        ASSERT_EQ(a.dataset.steps[k].ranges.size(), 4u);
        for (size_t j = 0; j < 4; ++j) EXPECT_EQ(a.dataset.steps[k].ranges[j].range_m, b.dataset.steps[k].ranges[j].range_m);
        EXPECT_EQ(a.truth[k + 1].x, b.truth[k + 1].x);
        EXPECT_EQ(a.truth[k + 1].yaw, b.truth[k + 1].yaw);
    }
    EXPECT_NE(a.truth.back().x, c.truth.back().x);
    // Another seed changes every random part: motion and ranges.
    EXPECT_NE(a.true_velocities[0].V, c.true_velocities[0].V);
    EXPECT_NE(a.dataset.steps[0].ranges[0].range_m, c.dataset.steps[0].ranges[0].range_m);
    EXPECT_EQ(a.seed, 42u);
    EXPECT_EQ(c.seed, 43u);

    motion::registerClasses();
    const fs::path d1 = tempDir("det1"), d2 = tempDir("det2");
    for (const auto& d : {d1, d2})
    {
        io::OutputDir out(d.string());
        sim::writeOutputs(cfg, sim::simulate(cfg, 42), out);
        out.commit();
    }
    for (const char* f : {"simulation.rawlog", "ground_truth.tum", "map.ini", "true_params.csv"})
    {
        const std::string x = slurp(d1 / f), y = slurp(d2 / f);
        EXPECT_FALSE(x.empty()) << f;
        EXPECT_EQ(x, y) << f;
    }
    fs::remove_all(d1);
    fs::remove_all(d2);
}

TEST(Simulator, ScheduleIsInEffectFromItsStep)
{
    const auto cfg = simConfig("[simulation]\nsteps = 100\n[changes]\nchange_1 = 60 set a_Vv 0.5\nchange_2 = 70 range_std 5\n"
                            "change_3 = 80 drift_additive 0.5 0.02\nchange_4 = 90 drift_multiplicative 1.2 0.9\n");
    const auto r = sim::simulate(cfg, 1);
    EXPECT_EQ(param(r.true_params[58], "a_Vv"), 0.05);  // step 59
    EXPECT_EQ(param(r.true_params[59], "a_Vv"), 0.5);   // step 60
    EXPECT_EQ(r.true_range_std[68], 2.0);
    EXPECT_EQ(r.true_range_std[69], 5.0);
    EXPECT_EQ(r.dataset.steps[69].range_std_m, 5.0);
    EXPECT_EQ(r.true_drift[78].add_V, 0.0);
    EXPECT_EQ(r.true_drift[79].add_V, 0.5);
    EXPECT_EQ(r.true_drift[79].add_W, 0.02);
    EXPECT_EQ(r.true_drift[89].mul_V, 1.2);
    EXPECT_EQ(r.true_drift[89].add_V, 0.5);  // additive stays
    EXPECT_EQ(r.dataset.steps[9].t, 10.0);

    const std::string csv = sim::formatTrueParamsCsv(r);
    EXPECT_EQ(csv.substr(0, csv.find('\n')),
              "step,a_Vv,a_Vw,a_V1,a_Wv,a_Ww,a_W1,a_Gv,a_Gw,a_G1,b_V,b_W,b_G,drift_add_V,drift_add_W,drift_mul_V,"
              "drift_mul_W,range_std");
    EXPECT_NE(csv.find("\n60,0.5,0.05,0.05,0.05,0.05,0.05,0,0,1e-04,0,0,0,0,0,1,1,2\n"), std::string::npos);
    EXPECT_NE(csv.find("\n100,0.5,0.05,0.05,0.05,0.05,0.05,0,0,1e-04,0,0,0,0.5,0.02,1.2,0.9,5\n"), std::string::npos);
}

TEST(Simulator, MotionVarianceBeforeAndAfterASetChange)
{
    const int T = 40000, K = 20001;
    const auto cfg = simConfig("[simulation]\nsteps = 40000\n[changes]\nchange_1 = 20001 set a_Vv 0.5\n"
                            "change_2 = 20001 set a_Ww 2\n");
    const auto r = sim::simulate(cfg, 7);
    const double v = 3, w = 0.1;
    const double sV0 = v * v * 0.05 + w * w * 0.05 + 0.05, sV1 = v * v * 0.5 + w * w * 0.05 + 0.05;
    const double sW0 = v * v * 0.05 + w * w * 0.05 + 0.05, sW1 = v * v * 0.05 + w * w * 2 + 0.05;
    const auto b = errors(r, 1, K - 1, false, true), a = errors(r, K, T, false, true);
    EXPECT_NEAR(b.var / sV0, 1.0, chi2RelTol(b.n));
    EXPECT_NEAR(a.var / sV1, 1.0, chi2RelTol(a.n));
    const auto bw = errors(r, 1, K - 1, true, true), aw = errors(r, K, T, true, true);
    EXPECT_NEAR(bw.var / sW0, 1.0, chi2RelTol(bw.n));
    EXPECT_NEAR(aw.var / sW1, 1.0, chi2RelTol(aw.n));
    // The errors are also recoverable from the poses alone (inverse of the model).
    const auto inv = motion::VelocityModel::inverse(r.truth[5], r.truth[6], 1.0);
    const bool fwd = r.true_velocities[5].V > 0;
    EXPECT_NEAR((fwd ? inv.forward : inv.backward).vel.V, r.true_velocities[5].V, 1e-6);
}

TEST(Simulator, DriftShiftsTheMean)
{
    const int T = 20000, K = 10001;
    const auto add = sim::simulate(
        simConfig("[simulation]\nsteps = 20000\n[changes]\nchange_1 = 10001 drift_additive 0.5 0.02\n"), 3);
    const double sV = 9 * 0.05 + 0.01 * 0.05 + 0.05, sW = sV;
    auto tolV = [&](size_t n) { return 4.5 * std::sqrt(sV / n); };
    auto tolW = [&](size_t n) { return 4.5 * std::sqrt(sW / n); };
    const auto b = errors(add, 1, K - 1, false, false), a = errors(add, K, T, false, false);
    EXPECT_NEAR(b.mean, 0.0, tolV(b.n));
    EXPECT_NEAR(a.mean, -0.5, tolV(a.n));
    EXPECT_NEAR(a.var / sV, 1.0, chi2RelTol(a.n));  // variance unchanged
    const auto aw = errors(add, K, T, true, false);
    EXPECT_NEAR(aw.mean, -0.02, tolW(aw.n));

    const auto mul = sim::simulate(
        simConfig("[simulation]\nsteps = 20000\n[changes]\nchange_1 = 10001 drift_multiplicative 1.2 0.5\n"), 4);
    const auto m = errors(mul, K, T, false, false), mw = errors(mul, K, T, true, false);
    EXPECT_NEAR(m.mean, 3 * 0.2, tolV(m.n));       // E[V] − v = v·(1.2 − 1)
    EXPECT_NEAR(mw.mean, 0.1 * -0.5, tolW(mw.n));  // E[W] − w = w·(0.5 − 1)
    EXPECT_NEAR(m.var / sV, 1.0, chi2RelTol(m.n));
}

TEST(Simulator, RangeNoiseHasTheConfiguredStd)
{
    const auto r = sim::simulate(
        simConfig("[simulation]\nsteps = 10000\n[changes]\nchange_1 = 5001 range_std 5\n"), 11);
    for (const auto& [k0, k1, sd] : {std::tuple{1, 5000, 2.0}, std::tuple{5001, 10000, 5.0}})
    {
        double s = 0, s2 = 0;
        size_t n = 0;
        for (int k = k0; k <= k1; ++k)
            for (const auto& m : r.dataset.steps[k - 1].ranges)
            {
                const auto& b = r.map.beacons[r.map.indexOf(m.beacon_id)];
                const double e = m.range_m - std::hypot(b.x - r.truth[k].x, b.y - r.truth[k].y);
                s += e;
                s2 += e * e;
                ++n;
            }
        EXPECT_NEAR(s / n, 0.0, 4.5 * sd / std::sqrt(n));
        EXPECT_NEAR(s2 / n / (sd * sd), 1.0, chi2RelTol(n));
    }
}

// sensor = range_bearing: every beacon's range and bearing (robot frame) at
// every step, with the configured stds and a bearing change from its step on.
// A bearing measured from the world frame (yaw not subtracted) or with the
// wrong sign gives residuals of tens of degrees and fails the χ² bound.
TEST(Simulator, RangeBearingNoiseHasTheConfiguredStds)
{
    const auto r = sim::simulate(simConfig("[simulation]\nsteps = 10000\nsensor = range_bearing\nbearing_std_deg = 2\n"
                                           "[changes]\nchange_1 = 5001 bearing_std 5\n"
                                           "[controls]\nprofile = sinusoidal\namp_w = 0.3\n"),
                                 12);
    ASSERT_EQ(r.true_bearing_std.size(), 10000u);
    EXPECT_EQ(r.true_bearing_std[4999], 2.0);
    EXPECT_EQ(r.true_bearing_std[5000], 5.0);
    for (const auto& [k0, k1, sd_deg] : {std::tuple{1, 5000, 2.0}, std::tuple{5001, 10000, 5.0}})
    {
        double sb = 0, sb2 = 0, sr2 = 0;
        size_t n = 0;
        for (int k = k0; k <= k1; ++k)
        {
            const auto& st = r.dataset.steps[k - 1];
            EXPECT_TRUE(st.ranges.empty());
            ASSERT_EQ(st.bearings.size(), 4u);
            for (const auto& m : st.bearings)
            {
                const auto& b = r.map.beacons[r.map.indexOf(m.landmark_id)];
                const auto& x = r.truth[k];
                const double er = m.range_m - std::hypot(b.x - x.x, b.y - x.y);
                const double eb = motion::wrapToPi(m.yaw_rad - (std::atan2(b.y - x.y, b.x - x.x) - x.yaw)) * 180 / kPi;
                sb += eb;
                sb2 += eb * eb;
                sr2 += er * er;
                ++n;
            }
        }
        EXPECT_NEAR(sb / n, 0.0, 4.5 * sd_deg / std::sqrt(n));
        EXPECT_NEAR(sb2 / n / (sd_deg * sd_deg), 1.0, chi2RelTol(n));
        EXPECT_NEAR(sr2 / n / 4.0, 1.0, chi2RelTol(n));  // range std 2 m throughout
    }
}

// The rawlog of a range-bearing world holds one CObservationBearingRange per
// step with the stated stds, reads back as the dataset, and true_params.csv
// gains the bearing_std column.
TEST(Simulator, RangeBearingRawlogReadsBackAsTheDataset)
{
    motion::registerClasses();
    const auto cfg = simConfig("[simulation]\nsteps = 30\nsensor = range_bearing\nbearing_std_deg = 1.5\n"
                               "[changes]\nchange_1 = 20 bearing_std 4\n");
    const auto r = sim::simulate(cfg, 6);
    const fs::path d = tempDir("rawlog_bearing");
    {
        io::OutputDir out(d.string());
        sim::writeOutputs(cfg, r, out);
        out.commit();
    }
    const auto objs = io::readRawlog((d / "simulation.rawlog").string());
    ASSERT_EQ(objs.size(), 60u);
    for (size_t i = 1; i < objs.size(); i += 2)
    {
        auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(objs[i]);
        ASSERT_TRUE(sf);
        ASSERT_EQ(sf->size(), 1u);
        auto o = sf->getObservationByClass<mrpt::obs::CObservationBearingRange>();
        ASSERT_TRUE(o);
        EXPECT_EQ(o->sensorLabel, "LANDMARKS");
        EXPECT_EQ(o->sensedData.size(), 4u);
        EXPECT_FLOAT_EQ(o->sensor_std_range, 2.0f);
        EXPECT_FLOAT_EQ(o->sensor_std_yaw, static_cast<float>((i / 2 + 1 < 20 ? 1.5 : 4.0) * kPi / 180));
    }
    const auto loaded = data::loadRawlog((d / "simulation.rawlog").string());
    ASSERT_EQ(loaded.steps.size(), r.dataset.steps.size());
    for (size_t k = 0; k < loaded.steps.size(); ++k)
    {
        const auto &x = loaded.steps[k], &y = r.dataset.steps[k];
        EXPECT_TRUE(x.ranges.empty());
        ASSERT_EQ(x.bearings.size(), y.bearings.size());
        for (size_t j = 0; j < x.bearings.size(); ++j)
        {
            EXPECT_EQ(x.bearings[j].landmark_id, y.bearings[j].landmark_id);
            EXPECT_EQ(x.bearings[j].range_m, y.bearings[j].range_m);
            EXPECT_EQ(x.bearings[j].yaw_rad, y.bearings[j].yaw_rad);
        }
    }
    const std::string csv = slurp(d / "true_params.csv");
    EXPECT_NE(csv.find(",range_std,bearing_std\n"), std::string::npos);
    EXPECT_NE(csv.find("\n19,"), std::string::npos);
    const auto row = [&](int k) {
        const size_t a = csv.find("\n" + std::to_string(k) + ",") + 1;
        const std::string line = csv.substr(a, csv.find('\n', a) - a);
        return line.substr(line.rfind(',') + 1);
    };
    EXPECT_EQ(row(19), "1.5");
    EXPECT_EQ(row(20), "4");
    fs::remove_all(d);
}

TEST(Simulator, UniformInitialPoseIsInsideTheWorldAndSeeded)
{
    const auto cfg = simConfig("[simulation]\nsteps = 1\ninitial_pose = uniform\n");
    const auto a = sim::simulate(cfg, 1), b = sim::simulate(cfg, 2);
    for (const auto& r : {a, b})
    {
        EXPECT_GE(r.truth[0].x, 0.0);
        EXPECT_LE(r.truth[0].x, 400.0);
        EXPECT_GE(r.truth[0].y, 0.0);
        EXPECT_LE(r.truth[0].y, 400.0);
    }
    EXPECT_NE(a.truth[0].x, b.truth[0].x);
}

TEST(Simulator, RawlogReadsBackAsTheDataset)
{
    motion::registerClasses();
    const auto cfg = simConfig("[simulation]\nsteps = 50\n[changes]\nchange_1 = 20 range_std 3\n"
                            "[controls]\nprofile = sinusoidal\namp_v = 2\nperiod_v = 17\n");
    const auto r = sim::simulate(cfg, 5);
    const fs::path d = tempDir("rawlog");
    {
        io::OutputDir out(d.string());
        sim::writeOutputs(cfg, r, out);
        out.commit();
    }
    const auto objs = io::readRawlog((d / "simulation.rawlog").string());
    ASSERT_EQ(objs.size(), 100u);
    for (size_t i = 0; i < objs.size(); i += 2)
    {
        auto acts = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(objs[i]);
        auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(objs[i + 1]);
        ASSERT_TRUE(acts && sf) << i;
        ASSERT_EQ(acts->size(), 1u);
        auto vel = std::dynamic_pointer_cast<CActionVelocity>(acts->get(0));
        ASSERT_TRUE(vel);
        const auto& s = r.dataset.steps[i / 2];
        EXPECT_EQ(vel->v, velocityOf(s).v);
        EXPECT_EQ(vel->w, velocityOf(s).w);
        EXPECT_EQ(vel->dt, 1.0);
        EXPECT_EQ(mrpt::Clock::toDouble(vel->timestamp), s.t);
        ASSERT_EQ(sf->size(), 1u);
        auto br = sf->getObservationByClass<mrpt::obs::CObservationBeaconRanges>();
        ASSERT_TRUE(br);
        EXPECT_EQ(br->sensorLabel, "BEACON_RANGES");
        EXPECT_EQ(br->sensedData.size(), 4u);
        EXPECT_EQ(br->stdError, static_cast<float>(s.range_std_m));
        EXPECT_EQ(mrpt::Clock::toDouble(br->timestamp), s.t);
    }

    // The data module's loader gives back exactly the in-memory dataset.
    const auto loaded = data::loadRawlog((d / "simulation.rawlog").string());
    ASSERT_EQ(loaded.steps.size(), r.dataset.steps.size());
    for (size_t k = 0; k < loaded.steps.size(); ++k)
    {
        const auto &x = loaded.steps[k], &y = r.dataset.steps[k];
        ASSERT_TRUE(std::holds_alternative<VelocityControl>(x.u)) << data::motionInputName(x.u);
        EXPECT_EQ(velocityOf(x).v, velocityOf(y).v);
        EXPECT_EQ(velocityOf(x).w, velocityOf(y).w);
        EXPECT_EQ(velocityOf(x).dt, velocityOf(y).dt);
        EXPECT_NEAR(x.t, y.t, 1e-6);
        EXPECT_EQ(x.range_std_m, y.range_std_m);
        ASSERT_EQ(x.ranges.size(), y.ranges.size());
        for (size_t j = 0; j < x.ranges.size(); ++j)
        {
            EXPECT_EQ(x.ranges[j].beacon_id, y.ranges[j].beacon_id);
            EXPECT_EQ(x.ranges[j].range_m, y.ranges[j].range_m);
        }
    }

    const auto tum = io::readTum((d / "ground_truth.tum").string());
    ASSERT_EQ(tum.size(), 51u);
    EXPECT_EQ(tum[0].t, 0.0);
    EXPECT_NEAR(tum[50].x, r.truth[50].x, 1e-5);
    EXPECT_NEAR(tum[50].t, 50.0, 1e-9);

    auto ini = config::IniReader((d / "map.ini").string());
    io::BeaconMap map;
    map.fromIni(ini);
    ini.checkUnknown();
    ASSERT_EQ(map.beacons.size(), 4u);
    EXPECT_EQ(map.beacons[3].id, 4);
    EXPECT_EQ(map.beacons[3].x, 300.0);
    fs::remove_all(d);
}

// The issue "data and estimator are not independent": the simulator used to
// draw from the same generator and seed as the filter, so the filter's motion
// noise replayed the noise that made the data. Now it draws from its own stream.
TEST(Simulator, DrawsFromItsOwnStreamNotTheFilters)
{
    for (uint64_t seed : {1ull, 42ull, 12345ull})
    {
        SCOPED_TRACE(seed);
        // The streams of one seed differ from their first draw on.
        std::vector<uint64_t> first;
        for (Stream s : {Stream::Simulation, Stream::FilterInit, Stream::FilterMotion, Stream::FilterResampling,
                         Stream::Smoother, Stream::OnlineEm, Stream::BatchEm})
        {
            Rng r = Rng::stream(seed, s);
            first.push_back(r.next());
        }
        for (size_t i = 0; i < first.size(); ++i)
            for (size_t j = 0; j < i; ++j) EXPECT_NE(first[i], first[j]) << i << " " << j;
        Rng sim = Rng::stream(seed, Stream::Simulation), motion = Rng::stream(seed, Stream::FilterMotion);
        const double g1 = sim.gaussian(), g2 = motion.gaussian();
        EXPECT_NE(g1, g2);

        // The simulator's first move is the Simulation stream's first draws:
        // (V, W, Γ) ~ the true model at u_1, from Rng::stream(seed, Simulation).
        const auto cfg = simConfig("[simulation]\nsteps = 3\n");
        const auto r = sim::simulate(cfg, seed);
        Rng mine = Rng::stream(seed, Stream::Simulation);
        const auto u = cfg.controls.at(1, cfg.dt);
        const auto vel = motion::VelocityModel::sampleVelocities(u, cfg.true_motion, mine);
        EXPECT_EQ(r.true_velocities[0].V, vel.V);
        EXPECT_EQ(r.true_velocities[0].W, vel.W);
        EXPECT_EQ(r.true_velocities[0].G, vel.G);
        // ... and not what the filter's motion stream of the same seed would draw.
        Rng filter = Rng::stream(seed, Stream::FilterMotion);
        const auto fvel = motion::VelocityModel::sampleVelocities(u, cfg.true_motion, filter);
        EXPECT_NE(r.true_velocities[0].V, fvel.V);
        EXPECT_NE(r.true_velocities[0].W, fvel.W);
    }
}

TEST(Simulator, StandardisedMotionErrorsAreUncorrelatedWithTheFiltersStream)
{
    // Each step the simulator draws 3 normals (V, W, Γ) and one per beacon
    // (4 ranges). Replaying that pattern on a stream gives, at each step, the
    // normal the simulator would have used for V had it drawn from that stream.
    // On the Simulation stream this reproduces z_t = (V_t − v)/√s_V exactly
    // (correlation 1); on the filter's motion stream of the same seed the
    // correlation is within 4.5/√n of 0 (they are independent).
    const int T = 20000;
    const auto cfg = simConfig("[simulation]\nsteps = 20000\n");
    const auto r = sim::simulate(cfg, 9);
    const double sV = cfg.true_motion.variance(motion::VelocityModel::V, {3.0, 0.1});
    auto correlation = [&](Rng rng) {
        double sxy = 0, sxx = 0, syy = 0;
        for (int k = 0; k < T; ++k)
        {
            const double z = (r.true_velocities[k].V - 3.0) / std::sqrt(sV);
            const double y = rng.gaussian();
            for (int j = 0; j < 6; ++j) rng.gaussian();
            sxy += z * y, sxx += z * z, syy += y * y;
        }
        return sxy / std::sqrt(sxx * syy);
    };
    EXPECT_NEAR(correlation(Rng::stream(9, Stream::Simulation)), 1.0, 1e-9);
    for (Stream s : {Stream::FilterMotion, Stream::FilterInit, Stream::FilterResampling, Stream::Smoother})
        EXPECT_NEAR(correlation(Rng::stream(9, s)), 0.0, 4.5 / std::sqrt(T)) << static_cast<int>(s);
}
