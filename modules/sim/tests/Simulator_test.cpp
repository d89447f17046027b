#include "amm/sim/Simulator.h"

#include <gtest/gtest.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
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
#include "amm/motion/CActionVelocity.h"
#include "amm/motion/registerClasses.h"

namespace fs = std::filesystem;
using namespace amm;

namespace
{
sim::SimConfig config(const std::string& text)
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
        const auto& u = r.dataset.steps[k - 1].u;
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
    const auto cfg = config("[simulation]\nsteps = 120\n[changes]\nchange_1 = 60 set a_Vv 0.5\nchange_2 = 90 range_std 5\n");
    const auto a = sim::simulate(cfg, 42), b = sim::simulate(cfg, 42), c = sim::simulate(cfg, 43);
    ASSERT_EQ(a.dataset.steps.size(), 120u);
    ASSERT_EQ(a.truth.size(), 121u);
    for (size_t k = 0; k < a.dataset.steps.size(); ++k)
    {
        EXPECT_EQ(a.dataset.steps[k].u.v, b.dataset.steps[k].u.v);
        ASSERT_EQ(a.dataset.steps[k].ranges.size(), 4u);
        for (size_t j = 0; j < 4; ++j) EXPECT_EQ(a.dataset.steps[k].ranges[j].range_m, b.dataset.steps[k].ranges[j].range_m);
        EXPECT_EQ(a.truth[k + 1].x, b.truth[k + 1].x);
        EXPECT_EQ(a.truth[k + 1].yaw, b.truth[k + 1].yaw);
    }
    EXPECT_NE(a.truth.back().x, c.truth.back().x);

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
    const auto cfg = config("[simulation]\nsteps = 100\n[changes]\nchange_1 = 60 set a_Vv 0.5\nchange_2 = 70 range_std 5\n"
                            "change_3 = 80 drift_additive 0.5 0.02\nchange_4 = 90 drift_multiplicative 1.2 0.9\n");
    const auto r = sim::simulate(cfg, 1);
    EXPECT_EQ(r.true_params[58].get("a_Vv"), 0.05);  // step 59
    EXPECT_EQ(r.true_params[59].get("a_Vv"), 0.5);   // step 60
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
    const auto cfg = config("[simulation]\nsteps = 40000\n[changes]\nchange_1 = 20001 set a_Vv 0.5\n"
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
        config("[simulation]\nsteps = 20000\n[changes]\nchange_1 = 10001 drift_additive 0.5 0.02\n"), 3);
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
        config("[simulation]\nsteps = 20000\n[changes]\nchange_1 = 10001 drift_multiplicative 1.2 0.5\n"), 4);
    const auto m = errors(mul, K, T, false, false), mw = errors(mul, K, T, true, false);
    EXPECT_NEAR(m.mean, 3 * 0.2, tolV(m.n));       // E[V] − v = v·(1.2 − 1)
    EXPECT_NEAR(mw.mean, 0.1 * -0.5, tolW(mw.n));  // E[W] − w = w·(0.5 − 1)
    EXPECT_NEAR(m.var / sV, 1.0, chi2RelTol(m.n));
}

TEST(Simulator, RangeNoiseHasTheConfiguredStd)
{
    const auto r = sim::simulate(
        config("[simulation]\nsteps = 10000\n[changes]\nchange_1 = 5001 range_std 5\n"), 11);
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

TEST(Simulator, UniformInitialPoseIsInsideTheWorldAndSeeded)
{
    const auto cfg = config("[simulation]\nsteps = 1\ninitial_pose = uniform\n");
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
    const auto cfg = config("[simulation]\nsteps = 50\n[changes]\nchange_1 = 20 range_std 3\n"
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
        EXPECT_EQ(vel->v, s.u.v);
        EXPECT_EQ(vel->w, s.u.w);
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
        EXPECT_EQ(x.motion_kind, data::Step::Motion::Velocity);
        EXPECT_EQ(x.u.v, y.u.v);
        EXPECT_EQ(x.u.w, y.u.w);
        EXPECT_EQ(x.u.dt, y.u.dt);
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
