// The laser world: [laser] and an odometry truth read strictly; the robot
// moves with the true odometry noise (Monte Carlo against the model's
// variances, before and after a change); scans are MRPT's ray tracing plus our
// range noise from our own stream; the rawlog, truth, map and true_params.csv
// read back as the simulated dataset.
#include "amm/sim/LaserWorld.h"

#include <gtest/gtest.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/serialization/CArchive.h>
#include <unistd.h>

#include <algorithm>
#include <sstream>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Math.h"
#include "amm/data/Dataset.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Tum.h"
#include "amm/maps/MetricMap.h"

using namespace amm;
namespace fs = std::filesystem;

namespace
{
const std::string kOffice = std::string(AMM_DATASETS_DIR) + "/laser/office.png";

const char* kWorld = R"(
[simulation]
steps = 200
[true_motion]
model = odometry
[laser]
map_file = office.png
waypoints = 7.5 6.5  28.5 6.5  28.5 17.5  7.5 17.5
)";

/// kWorld with `extra`'s keys merged in ("KEY = VALUE" lines, under a "[SECTION]"
/// line or else [laser]): a key already there is replaced, a new one added to its
/// section, a new section appended (a file may hold each section and key once).
std::string withExtra(const std::string& extra)
{
    std::vector<std::pair<std::string, std::vector<std::string>>> sections;
    auto sectionOf = [&](const std::string& name) -> std::vector<std::string>& {
        for (auto& [n, lines] : sections)
            if (n == name) return lines;
        return sections.emplace_back(name, std::vector<std::string>{}).second;
    };
    auto add = [&](const std::string& text, std::string section) {
        std::istringstream is(text);
        for (std::string line; std::getline(is, line);)
        {
            if (line.empty()) continue;
            if (line.front() == '[')
            {
                section = line.substr(1, line.find(']') - 1);
                sectionOf(section);
                continue;
            }
            auto& lines = sectionOf(section);
            const std::string key = line.substr(0, line.find(" ="));
            lines.erase(std::remove_if(lines.begin(), lines.end(),
                                       [&](const std::string& l) { return l.substr(0, l.find(" =")) == key; }),
                        lines.end());
            lines.push_back(line);
        }
    };
    add(kWorld, "laser");
    add(extra, "laser");
    std::string out;
    for (const auto& [n, lines] : sections)
    {
        out += "[" + n + "]\n";
        for (const auto& l : lines) out += l + "\n";
    }
    return out;
}

config::IniReader iniOf(const std::string& extra = "") { return config::IniReader::fromText(withExtra(extra), "w.ini"); }

struct World
{
    sim::SimConfig sim;
    sim::LaserWorldConfig laser;
};

World worldOf(const std::string& extra = "")
{
    auto ini = iniOf(extra);
    World w;
    w.sim.fromIni(ini);
    w.laser.fromIni(ini);
    ini.checkUnknown();
    return w;
}

std::shared_ptr<const maps::MetricMap> office()
{
    static const auto m = [] {
        auto ini = config::IniReader::fromText(
            "[MetricMap]\noccupancyGrid_count=1\n[metric_map]\nimage_resolution_m=0.05\nimage_origin_px=0 0\n", "m.ini");
        maps::MetricMapConfig c;
        c.fromIni(ini);
        return maps::MetricMap::load(c, kOffice);
    }();
    return m;
}

template <class F>
std::string errorOf(F&& f)
{
    try
    {
        f();
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}

/// Σ z² / n of the normalised errors of channel c over steps [from, to).
double meanZ2(const sim::SimResult& r, int c, size_t from, size_t to)
{
    double s = 0;
    for (size_t k = from; k < to; ++k)
    {
        const auto& u = std::get<motion::OdometryControl>(r.dataset.steps[k].u);
        const auto d = motion::OdometryModel::inverse(r.truth[k], r.truth[k + 1]);
        const auto e = motion::OdometryModel::errors(d, u, r.true_odometry[k]);
        const double ec = c == 0 ? e.x : c == 1 ? e.y : e.yaw;
        s += ec * ec / r.true_odometry[k].variance(c, motion::OdometryModel::regressor(u));
    }
    return s / static_cast<double>(to - from);
}
}  // namespace

TEST(LaserWorld, ConfigRoundTripsAndRefusesBadValues)
{
    const World w = worldOf("sensor_label = FRONT\nrays = 91\nrecorded_noise = true_initial\n");
    EXPECT_EQ(w.laser.sensor_label, "FRONT");
    EXPECT_EQ(w.laser.rays, 91);
    EXPECT_EQ(w.laser.recorded_noise, sim::LaserWorldConfig::Recorded::TrueInitial);
    config::IniWriter out;
    w.laser.toIni(out);
    auto again = config::IniReader::fromText(out.str(), "again.ini");
    sim::LaserWorldConfig l;
    l.fromIni(again);
    EXPECT_EQ(l.waypoints, w.laser.waypoints);
    EXPECT_EQ(l.rays, 91);

    const std::vector<std::pair<std::string, std::string>> bad = {
        {"rays = 1\n", "w.ini: [laser] rays = 1: must be >= 2"},
        {"decimation = 500\n", "[laser] decimation = 500: must be >= 1 and <= 271"},
        {"waypoints = 1 2 3\n", "[laser] waypoints = 1 2 3: expected at least two points"},
        {"recorded_noise = recorded\n", "[laser] recorded_noise = recorded: must be one of: mrpt_default, true_initial"},
        {"range_std_m = -1\n", "[laser] range_std_m = -1: must be >= 0"},
        {"speed_mps = 0\n", "[laser] speed_mps = 0: must be > 0"},
    };
    for (const auto& [extra, want] : bad)
    {
        auto ini = iniOf(extra);
        sim::LaserWorldConfig c;
        const std::string e = errorOf([&] { c.fromIni(ini); });
        EXPECT_NE(e.find(want), std::string::npos) << extra << " -> " << e;
    }
}

TEST(LaserWorld, OdometryTruthIsReadWithItsOwnNamesAndChanges)
{
    const World w = worldOf("[changes]\nchange_1 = 60 set a_Xt 0.025\nchange_2 = 80 range_std 0.1\n"
                            "[true_motion]\na_Pt = 0.01\n");
    EXPECT_TRUE(w.sim.odometryTruth());
    EXPECT_EQ(w.sim.true_odometry.a[2][0], 0.01);
    EXPECT_EQ(w.sim.true_odometry.a[0][0], sim::SimConfig::defaultTrueOdometry().a[0][0]);
    ASSERT_EQ(w.sim.changes.size(), 2u);
    config::IniWriter out;
    w.sim.toIni(out);
    EXPECT_NE(out.str().find("model = odometry"), std::string::npos);

    const std::vector<std::pair<std::string, std::string>> bad = {
        {"[true_motion]\na_Vv = 0.1\n", "[true_motion] a_Vv = 0.1: unknown key"},
        {"[changes]\nchange_1 = 10 set a_Vv 0.5\n", "unknown parameter 'a_Vv' (one of: a_Xt"},
        {"[changes]\nchange_1 = 10 drift_additive 0.5 0.1\n", "drift_additive drifts the velocity model's V and W"},
        {"[true_motion]\nmodel = ackermann\n", "[true_motion] model = ackermann: must be one of: velocity, odometry"},
    };
    for (const auto& [extra, want] : bad)
    {
        const std::string text = extra;  // clang 14 cannot capture a structured binding
        const std::string e = errorOf([&] { worldOf(text); });
        EXPECT_NE(e.find(want), std::string::npos) << extra << " -> " << e;
    }
}

TEST(LaserWorld, TheThesisWorldRefusesAnOdometryTruth)
{
    const World w = worldOf();
    EXPECT_NE(errorOf([&] { sim::simulate(w.sim, 1); }).find("[true_motion] model = odometry: the thesis world"),
              std::string::npos);
    sim::SimConfig velocity;
    EXPECT_NE(errorOf([&] { sim::simulateLaser(velocity, w.laser, office(), 1); }).find("[laser] needs [true_motion] model = odometry"),
              std::string::npos);
}

TEST(LaserWorld, TheRobotMovesWithTheTrueOdometryNoiseBeforeAndAfterTheChange)
{
    // 600 steps, σ_X, σ_P ×10 in variance from step 301: each half's mean z²
    // is 1 within 4.5 sd (sd = √(2/n) = 0.082 for n = 300).
    const World w = worldOf("[simulation]\nsteps = 600\n[changes]\nchange_1 = 301 set a_Xt 0.025\n"
                            "change_2 = 301 set a_Pt 0.012184\n");
    const auto r = sim::simulateLaser(w.sim, w.laser, office(), 7);
    ASSERT_EQ(r.truth.size(), 601u);
    EXPECT_DOUBLE_EQ(r.true_odometry[299].a[0][0], 0.0025);
    EXPECT_DOUBLE_EQ(r.true_odometry[300].a[0][0], 0.025);
    const double tol = 4.5 * std::sqrt(2.0 / 300);
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_NEAR(meanZ2(r, c, 0, 300), 1.0, tol) << "channel " << c << " before";
        EXPECT_NEAR(meanZ2(r, c, 300, 600), 1.0, tol) << "channel " << c << " after";
    }
}

TEST(LaserWorld, ScansAreMrptsRayTracingPlusOurRangeNoise)
{
    const World exact = worldOf("range_std_m = 0\n");
    const World noisy = worldOf("range_std_m = 0.05\n");
    const auto a = sim::simulateLaser(exact.sim, exact.laser, office(), 3);
    const auto b = sim::simulateLaser(noisy.sim, noisy.laser, office(), 3);  // the same motion: separate streams
    double s2 = 0;
    size_t n = 0;
    for (size_t k : {0u, 50u, 120u, 199u})
    {
        const auto& sa = dynamic_cast<const mrpt::obs::CObservation2DRangeScan&>(*a.dataset.steps[k].observations[0].obs);
        const auto& sb = dynamic_cast<const mrpt::obs::CObservation2DRangeScan&>(*b.dataset.steps[k].observations[0].obs);
        EXPECT_EQ(sa.sensorLabel, "LASER");
        EXPECT_EQ(sa.sensorPose, mrpt::poses::CPose3D(0.2, 0, 0.3, 0, 0, 0));
        EXPECT_EQ(a.truth[k + 1].x, b.truth[k + 1].x);
        // MRPT's own ray tracing from the true pose, with no noise.
        mrpt::obs::CObservation2DRangeScan ref = sa;
        office()->grid()->laserScanSimulator(ref, {a.truth[k + 1].x, a.truth[k + 1].y, a.truth[k + 1].yaw}, 0.6f, 271);
        for (size_t i = 0; i < sa.getScanSize(); ++i)
        {
            ASSERT_EQ(sa.getScanRangeValidity(i), ref.getScanRangeValidity(i));
            if (!sa.getScanRangeValidity(i)) continue;
            EXPECT_FLOAT_EQ(sa.getScanRange(i), ref.getScanRange(i));
            const double e = sb.getScanRange(i) - sa.getScanRange(i);
            s2 += e * e;
            ++n;
        }
    }
    ASSERT_GT(n, 500u);
    EXPECT_NEAR(std::sqrt(s2 / static_cast<double>(n)), 0.05, 0.05 * 4.5 / std::sqrt(2.0 * static_cast<double>(n)));
}

TEST(LaserWorld, SameSeedSameWorldOtherSeedAnother)
{
    const World w = worldOf();
    const auto a = sim::simulateLaser(w.sim, w.laser, office(), 5), b = sim::simulateLaser(w.sim, w.laser, office(), 5),
               c = sim::simulateLaser(w.sim, w.laser, office(), 6);
    EXPECT_EQ(a.truth.back().x, b.truth.back().x);
    EXPECT_NE(a.truth.back().x, c.truth.back().x);
    sim::LaserSimStats st;
    sim::simulateLaser(w.sim, w.laser, office(), 5, &st);
    EXPECT_EQ(st.off_free, 0u);
    EXPECT_EQ(st.scans, 200u);
    EXPECT_GT(st.valid_rays, st.rays * 9 / 10);
}

TEST(LaserWorld, OutputsReadBackAsTheSimulatedMission)
{
    const World w = worldOf("[changes]\nchange_1 = 20 set a_Xt 0.01\n");
    const auto r = sim::simulateLaser(w.sim, w.laser, office(), 9);
    const fs::path dir = fs::path(AMM_BINARY_DIR) / "test_out" / ("laser_world_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    {
        io::OutputDir out(dir.string());
        sim::writeLaserOutputs(w.sim, r, *office(), out);
        out.commit();
    }
    const auto ds = data::loadRawlog((dir / "simulation.rawlog").string());
    ASSERT_EQ(ds.steps.size(), r.dataset.steps.size());
    for (size_t k = 0; k < ds.steps.size(); ++k)
    {
        const auto& u = std::get<motion::OdometryControl>(ds.steps[k].u);
        const auto& v = std::get<motion::OdometryControl>(r.dataset.steps[k].u);
        EXPECT_EQ(u.dx, v.dx);
        EXPECT_EQ(u.dyaw, v.dyaw) << u.dyaw - v.dyaw;
        EXPECT_EQ(ds.steps[k].t, r.dataset.steps[k].t);
        ASSERT_EQ(ds.steps[k].observations.size(), 1u);
        EXPECT_EQ(ds.steps[k].observations[0].record, r.dataset.steps[k].observations[0].record);
        ASSERT_NE(ds.steps[k].odometry_action, nullptr);
    }
    const auto truth = io::readTum((dir / "ground_truth.tum").string());
    ASSERT_EQ(truth.size(), r.truth.size());
    EXPECT_NEAR(truth.back().x, r.truth.back().x, 1e-6);
    mrpt::maps::COccupancyGridMap2D g;
    mrpt::io::CFileGZInputStream f((dir / "map.gridmap.gz").string());
    mrpt::serialization::archiveFrom(f) >> g;
    EXPECT_EQ(g.getSizeX(), office()->grid()->getSizeX());
    std::ifstream tp(dir / "true_params.csv");
    std::string header, row20;
    std::getline(tp, header);
    EXPECT_EQ(header, sim::laserTrueParamsCsvHeader());
    for (int i = 0; i < 20; ++i) std::getline(tp, row20);
    EXPECT_EQ(row20.rfind("20,0.01,", 0), 0u) << row20;
}
