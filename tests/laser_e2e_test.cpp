// Laser robots end to end: amm-localize on MRPT's pf-localization demo (both
// rawlog forms) converges where pf-localization does, and every bad laser
// input of issue 12 is one error line naming file and key or record, exit 2,
// no output.
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/poses/CPose3DPDF.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/serialization/CArchive.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <regex>
#include <sstream>

#include "E2e.h"
#include "amm/io/Rawlog.h"

namespace fs = std::filesystem;

namespace
{
const std::string kBin = std::string(AMM_BINARY_DIR) + "/bin/";
const std::string kSrc = AMM_SOURCE_DIR;
const std::string kData = AMM_MRPT_DATASETS;
const std::string kIni = kSrc + "/ini/laser_localization_demo.ini";
const std::string kRawlog = kData + "/localization_demo.rawlog";
const std::string kPfIni = kData + "/../config_files/pf-localization/localization_demo.ini";

using amm::e2e::read;
using amm::e2e::Result;

Result run(const std::string& cmd)
{
    return amm::e2e::run(cmd, fs::temp_directory_path() / ("amm_laser_err_" + std::to_string(::getpid())));
}

fs::path processDir() { return fs::path(AMM_BINARY_DIR) / "test_out" / ("laser_" + std::to_string(::getpid())); }

fs::path freshDir(const std::string& name)
{
    const fs::path d = processDir() / name;
    fs::remove_all(d);
    return d;
}

fs::path scratch(const std::string& name)
{
    const fs::path d = processDir() / "files";
    fs::create_directories(d);
    return d / name;
}

bool haveDemo() { return fs::exists(kRawlog) && fs::exists(kPfIni); }

struct XY
{
    double x, y;
};

std::vector<XY> readTum(const fs::path& p)
{
    std::vector<XY> out;
    std::istringstream is(read(p));
    for (std::string line; std::getline(is, line);)
    {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        double t, x, y;
        ls >> t >> x >> y;
        out.push_back({x, y});
    }
    return out;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
}

void expectCleanFailure(const Result& r, const fs::path& out, const std::vector<std::string>& mustMention)
{
    EXPECT_EQ(r.code, 2) << r.err;
    const std::string trimmed = r.err.substr(0, r.err.find_last_not_of('\n') + 1);
    const std::string last = trimmed.substr(trimmed.rfind('\n') == std::string::npos ? 0 : trimmed.rfind('\n') + 1);
    EXPECT_NE(last.find("error: "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("error"), r.err.rfind("error: ")) << "more than one error line: " << r.err;
    for (const auto& m : mustMention) EXPECT_NE(last.find(m), std::string::npos) << "missing '" << m << "' in: " << last;
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out)) << "partial output left in " << out;
}

std::string localizeCmd(const std::string& ini, const std::string& rawlog, const fs::path& out, const std::string& extra = "")
{
    return kBin + "amm-localize " + ini + " --rawlog '" + rawlog + "' --out " + out.string() + " " + extra;
}

/// localization_demo.rawlog in the observations-only form: absolute odometry
/// (CObservationOdometry, the sum of the actions' increments) before each scan.
fs::path observationsOnlyDemo()
{
    const fs::path p = scratch("localization_demo_obsonly.rawlog");
    amm::io::RawlogWriter w(p.string());
    mrpt::poses::CPose2D odo(0, 0, 0);
    auto writeOdo = [&](mrpt::Clock::time_point t) {
        auto o = mrpt::obs::CObservationOdometry::Create();
        o->odometry = odo;
        o->timestamp = t;
        o->sensorLabel = "ODOMETRY";
        w.write(*o);
    };
    bool first = true;
    for (const auto& obj : amm::io::readRawlog(kRawlog))
    {
        if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(obj))
        {
            if (auto a = ac->getBestMovementEstimation()) odo = odo + a->rawOdometryIncrementReading;
            continue;
        }
        if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(obj))
            for (const auto& o : *sf)
            {
                if (first) writeOdo(o->timestamp);  // the origin reading, before the first scan
                first = false;
                writeOdo(o->timestamp);
                w.write(*o);
            }
    }
    w.close();
    return p;
}

/// The demo with one range of the 3rd sensory frame replaced (record 5).
fs::path demoWithRange(float r)
{
    const std::string name = std::isnan(r) ? std::string("nan") : std::to_string(static_cast<int>(r));
    const fs::path p = scratch("demo_range_" + name + ".rawlog");
    amm::io::RawlogWriter w(p.string());
    size_t sfs = 0;
    for (const auto& obj : amm::io::readRawlog(kRawlog))
    {
        if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(obj); sf && sfs++ == 2)
            for (auto& o : *sf)
                if (auto s = std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(o)) s->setScanRange(100, r);
        w.write(*obj);
    }
    w.close();
    return p;
}

/// The final estimate pf-localization's demo converges to (its shipped
/// configuration: 40 000 particles over the free cells, KLD; 4 of 4 runs
/// ended within 5 cm of this in development).
constexpr XY kPfEnd{15.91, -10.01};
}  // namespace

TEST(LaserDemo, LocalizeConvergesWherePfLocalizationDoes)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("demo");
    const Result r = run(localizeCmd(kIni, kRawlog, out, "--seed 3"));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto ours = readTum(out / "trajectory.tum");
    ASSERT_EQ(ours.size(), 37u);
    EXPECT_LT(std::hypot(ours.back().x - kPfEnd.x, ours.back().y - kPfEnd.y), 0.2);
    const auto j = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_EQ(j["metric_map"]["scored_observations"], 37);
    EXPECT_NE(j["metric_map"]["likelihood"].get<std::string>().find("lmLikelihoodField_Thrun"), std::string::npos);

    // pf-localization itself on the same files, if installed (its shipped configuration, headless).
    if (std::system("command -v pf-localization >/dev/null 2>&1") != 0) return;
    const fs::path pfDir = freshDir("pf");
    fs::create_directories(pfDir);
    std::string ini = read(kPfIni);
    auto set = [&](const std::string& key, const std::string& value) {
        ini = std::regex_replace(ini, std::regex("\\n" + key + "\\s*=[^\\n]*"), "\n" + key + "=" + value);
    };
    set("map_file", kData + "/localization_demo.simplemap.gz");
    set("rawlog_file", kRawlog);
    set("logOutput_dir", (pfDir / "LOG").string());
    set("SHOW_PROGRESS_3D_REAL_TIME ", "false");
    set("SHOW_PROGRESS_3D_REAL_TIME", "false");
    set("3DSceneFrequency", "-1");
    std::ofstream(pfDir / "pf.ini") << ini;
    ASSERT_EQ(std::system(("cd " + pfDir.string() + " && pf-localization pf.ini > stdout.txt 2>&1").c_str()), 0);
    const std::regex est(R"(PDF estimation: \(([-0-9.e]+),([-0-9.e]+),)");
    const std::string text = read(pfDir / "stdout.txt");
    std::vector<XY> pf;
    for (std::sregex_iterator it(text.begin(), text.end(), est), end; it != end; ++it)
        pf.push_back({std::stod((*it)[1]), std::stod((*it)[2])});
    ASSERT_EQ(pf.size(), ours.size());
    std::vector<double> d;
    for (size_t k = 10; k < ours.size(); ++k) d.push_back(std::hypot(ours[k].x - pf[k].x, ours[k].y - pf[k].y));
    EXPECT_LT(median(d), 0.2) << "median distance to pf-localization's trajectory after step 10";
}

TEST(LaserDemo, ObservationsOnlyFormConvergesToo)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("obsonly");
    const Result r = run(localizeCmd(kIni, observationsOnlyDemo().string(), out, "--seed 3"));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto ours = readTum(out / "trajectory.tum");
    ASSERT_GE(ours.size(), 36u);
    EXPECT_LT(std::hypot(ours.back().x - kPfEnd.x, ours.back().y - kPfEnd.y), 0.2);
}

TEST(LaserBadInput, LaserRawlogWithNoMapConfigured)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("nomap");
    expectCleanFailure(run(localizeCmd(kSrc + "/ini/mrpt_kf_slam_demo.ini", kRawlog, out)), out,
                       {"localization_demo.rawlog: record 1: mrpt::obs::CObservation2DRangeScan", "no map is configured",
                        "[MetricMap]"});
}

TEST(LaserBadInput, MapFileThatIsNotAGridOrSimplemap)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path txt = scratch("beacons.txt");
    std::ofstream(txt) << "1 0 0 0\n";
    const fs::path junk = scratch("junk.gridmap.gz");
    std::ofstream(junk) << "not a grid";
    const fs::path out = freshDir("badmap");
    expectCleanFailure(run(localizeCmd(kIni, kRawlog, out, "--map " + txt.string())), out,
                       {"beacons.txt: not a grid or simplemap file"});
    expectCleanFailure(run(localizeCmd(kIni, kRawlog, out, "--map " + junk.string())), out,
                       {"junk.gridmap.gz: not a readable COccupancyGridMap2D"});
    // A grid without MRPT's map sections.
    expectCleanFailure(run(localizeCmd(kSrc + "/ini/mrpt_kf_slam_demo.ini",
                                       kData + "/kf-slam_demo.rawlog", out,
                                       "--map " + kData + "/2006-MalagaCampus.gridmap.gz")),
                       out, {"2006-MalagaCampus.gridmap.gz: a gridmap map needs MRPT's map sections", "[MetricMap]"});
}

TEST(LaserBadInput, SimplemapWithNoScans)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path sm = scratch("noscans.simplemap.gz");
    {
        mrpt::maps::CSimpleMap m;
        auto sf = mrpt::obs::CSensoryFrame::Create();
        sf->insert(mrpt::obs::CObservationOdometry::Create());
        m.insert(mrpt::poses::CPose3DPDFGaussian::Create(), sf);
        mrpt::io::CFileGZOutputStream f(sm.string());
        mrpt::serialization::archiveFrom(f) << m;
    }
    const fs::path out = freshDir("noscans");
    expectCleanFailure(run(localizeCmd(kIni, kRawlog, out, "--map " + sm.string())), out,
                       {"noscans.simplemap.gz: the simplemap (1 frames, 1 observations, 0 laser scans) inserted nothing"});
}

TEST(LaserBadInput, ScansWithNanOrNegativeRanges)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("nanscan");
    expectCleanFailure(run(localizeCmd(kIni, demoWithRange(NAN).string(), out)), out,
                       {"record 5: CObservation2DRangeScan '' ray 100: range = nan: must be finite and >= 0"});
    expectCleanFailure(run(localizeCmd(kIni, demoWithRange(-2).string(), out)), out,
                       {"record 5: CObservation2DRangeScan '' ray 100: range = -2: must be finite and >= 0"});
}

TEST(LaserBadInput, SensorLabelTheMapSectionsDoNotCover)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("label");
    expectCleanFailure(run(localizeCmd(kIni, kRawlog, out, "--set metric_map.sensor_labels=FRONT_LASER")), out,
                       {"localization_demo.rawlog: record 1: mrpt::obs::CObservation2DRangeScan '': sensor label not covered by "
                        "[metric_map] sensor_labels = FRONT_LASER"});
}

TEST(LaserBadInput, TypoInAMapSectionOfThePfLocalizationIni)
{
    if (!haveDemo()) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("typo");
    expectCleanFailure(run(localizeCmd(kIni, kRawlog, out, "--set MetricMap_occupancyGrid_00_likelihoodOpts.LF_decimaton=5")),
                       out, {"--set MetricMap_occupancyGrid_00_likelihoodOpts.LF_decimaton=5: unknown key in section "
                            "[MetricMap_occupancyGrid_00_likelihoodOpts]"});
}

namespace
{
const std::string kWorldIni = kSrc + "/ini/laser_world.ini";

/// A short laser world, simulated once per test process.
const fs::path& laserSim()
{
    static const fs::path d = [] {
        const fs::path p = freshDir("laser_sim");
        const Result r = run(kBin + "amm-simulate " + kWorldIni + " --out " + p.string() +
                             " --seed 11 --set simulation.steps=120");
        if (r.code != 0) throw std::runtime_error("amm-simulate failed: " + r.err);
        return p;
    }();
    return d;
}

/// The variance of channel c ("X", "P") at (d, dphi) under the coefficients `j` (name → value).
double variance(const nlohmann::json& j, const std::string& c, double d, double dphi)
{
    return j["a_" + c + "t"].get<double>() * d * d + j["a_" + c + "r"].get<double>() * dphi * dphi +
           j["a_" + c + "1"].get<double>();
}
}  // namespace

TEST(LaserWorld, SimulateThenLocalizeInEveryMode)
{
    for (const char* f : {"simulation.rawlog", "ground_truth.tum", "map.gridmap.gz", "true_params.csv", "config.ini", "summary.json"})
        EXPECT_TRUE(fs::exists(laserSim() / f)) << f;
    const auto sim = nlohmann::json::parse(read(laserSim() / "summary.json"));
    EXPECT_EQ(sim["laser"]["scans"], 120);
    EXPECT_EQ(sim["laser"]["off_free_steps"], 0);
    // config.ini reproduces the world (the map as an absolute path).
    const fs::path again = freshDir("laser_sim_again");
    ASSERT_EQ(run(kBin + "amm-simulate " + (laserSim() / "config.ini").string() + " --out " + again.string()).code, 0);
    EXPECT_EQ(read(again / "ground_truth.tum"), read(laserSim() / "ground_truth.tum"));
    for (const char* mode : {"static", "adaptive", "oracle"})
    {
        const fs::path out = freshDir(std::string("laser_loc_") + mode);
        const Result r = run(localizeCmd(kWorldIni, (laserSim() / "simulation.rawlog").string(), out,
                                         "--ground-truth " + (laserSim() / "ground_truth.tum").string() +
                                             " --mode " + mode));
        ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
        const auto j = nlohmann::json::parse(read(out / "summary.json"));
        EXPECT_LT(j["rmse_xy"].get<double>(), 0.1) << mode;
        EXPECT_EQ(j["metric_map"]["scored_observations"], 120) << mode;
    }
}

TEST(LaserWorld, CalibrateLearnsTheOdometryNoise)
{
    // 150 steps at the initial noise (the changes moved to step 1 keep it), EM
    // started at a quarter of the true variances. The learned variance of the
    // translation (X) and heading (P) channels at the mission's operating point
    // is within [0.4, 1.6] × the truth on seeds 1 and 2. Measured with this
    // procedure: seeds 101–110 (tuning) X 0.54–1.05, P 0.78–1.15; seeds 1–20
    // X 0.54–0.94 (median 0.74), P 0.77–1.39 (median 0.99): batch EM from below
    // stays short on the along-track channel (README "Measured figures").
    const std::string keep = " --set simulation.steps=150 --set 'changes.change_1=1 set a_Xt 0.0025'"
                             " --set 'changes.change_2=1 set a_Pt 0.0012184'";
    const std::string start = " --set motion.a_Xt=0.000625 --set motion.a_X1=0.000025 --set motion.a_Pt=0.0003046"
                              " --set motion.a_Pr=0.000625 --set motion.a_P1=0.000019";
    const auto truth = nlohmann::json::parse(read(laserSim() / "summary.json"))["true_motion"];
    for (int seed : {1, 2})
    {
        const fs::path sim = freshDir("cal_sim_" + std::to_string(seed)), out = freshDir("cal_" + std::to_string(seed));
        ASSERT_EQ(run(kBin + "amm-simulate " + kWorldIni + " --out " + sim.string() + " --seed " + std::to_string(seed) + keep).code, 0);
        const Result r = run(kBin + "amm-calibrate " + kWorldIni + " --rawlog " + (sim / "simulation.rawlog").string() +
                             " --ground-truth " + (sim / "ground_truth.tum").string() + " --out " + out.string() +
                             " --seed " + std::to_string(seed) + keep + start);
        ASSERT_EQ(r.code, 0) << r.err;
        const auto j = nlohmann::json::parse(read(out / "summary.json"));
        for (const char* c : {"X", "P"})
        {
            const auto& ev = j["effective_variance"][c];
            const double d = ev["d"].get<double>(), dphi = ev["dphi"].get<double>();
            const double ratio = ev["learned"].get<double>() / variance(truth, c, d, dphi);
            EXPECT_GT(ratio, 0.4) << "seed " << seed << " channel " << c;
            EXPECT_LT(ratio, 1.6) << "seed " << seed << " channel " << c;
        }
        EXPECT_NE(read(out / "learned_motion.ini").find("[mrpt_mmGaussian]"), std::string::npos);
    }
}

TEST(LaserWorld, ExperimentRunsEveryMode)
{
    const fs::path out = freshDir("laser_exp");
    const Result r = run(kBin + "amm-experiment " + kWorldIni + " --out " + out.string() +
                         " --seeds 1 --seed 3 --no-plots --set simulation.steps=100");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_TRUE(j["laser"].get<bool>());
    for (const char* m : {"static", "adaptive", "oracle", "dead_reckoning"}) EXPECT_TRUE(j["modes"].contains(m)) << m;
    for (const char* c : {"X", "Y", "P"}) EXPECT_TRUE(j["effective_variance"].contains(c)) << c;
    // The adaptation figures of the odometry channels: at most the steps after the change.
    for (const char* c : {"X", "Y", "P"})
    {
        ASSERT_TRUE(j["adaptation"].contains(c)) << c;
        const double rise = j["adaptation"][c]["rise_steps"]["median"].get<double>();
        EXPECT_GE(rise, 0.0) << c;
        EXPECT_LE(rise, 100.0 - (j["change_step"].get<double>() - 1)) << c;
        EXPECT_GE(j["adaptation"][c]["settled_error"]["median"].get<double>(), 0.0) << c;
        EXPECT_TRUE(j["per_seed"][0]["adaptation"][c].contains("reached")) << c;
    }
    EXPECT_LT(j["modes"]["oracle"]["rmse_xy"].get<double>(), 0.1);
    for (const char* f : {"steps_static.csv", "steps_adaptive.csv", "steps_oracle.csv", "true_params.csv", "summary.json"})
        EXPECT_TRUE(fs::exists(out / "seed_3" / f)) << f;
}

TEST(LaserDemo, SenaLoopFollowsTheSimplemapBuiltFromIt)
{
    // MRPT's malaga-cs-fac-building.simplemap.gz was built from this rawlog:
    // its frames carry the rawlog's timestamps and their poses (a SLAM
    // estimate) are a reference trajectory.
    const std::string rawlog = kData + "/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";
    const std::string smFile = kData + "/malaga-cs-fac-building.simplemap.gz";
    if (!fs::exists(rawlog) || !fs::exists(smFile)) GTEST_SKIP() << "mrpt-common not installed";
    const fs::path out = freshDir("sena");
    const Result r = run(localizeCmd(kSrc + "/ini/laser_sena.ini", rawlog, out, "--seed 1"));
    ASSERT_EQ(r.code, 0) << r.err;
    mrpt::maps::CSimpleMap sm;
    {
        mrpt::io::CFileGZInputStream f(smFile);
        mrpt::serialization::archiveFrom(f) >> sm;
    }
    // Our estimate at each step is the pose its scan was taken from; a step's
    // time is its action's, which precedes the scan by up to ~0.1 s here.
    std::vector<std::pair<double, XY>> ours;
    {
        std::istringstream is(read(out / "trajectory.tum"));
        for (std::string line; std::getline(is, line);)
        {
            if (line.empty() || line[0] == '#') continue;
            std::istringstream ls(line);
            double t, x, y;
            ls >> t >> x >> y;
            ours.push_back({t, {x, y}});
        }
    }
    std::vector<double> d;
    for (const auto& pair : sm)
    {
        const double t = mrpt::Clock::toDouble(pair.sf->getObservationByIndex(0)->timestamp);
        const auto p = pair.pose->getMeanVal();
        // The last step that started before the scan.
        const auto it = std::upper_bound(ours.begin(), ours.end(), t,
                                         [](double v, const std::pair<double, XY>& e) { return v < e.first; });
        if (it == ours.begin() || t - std::prev(it)->first > 0.2) continue;
        d.push_back(std::hypot(std::prev(it)->second.x - p.x(), std::prev(it)->second.y - p.y()));
    }
    ASSERT_GT(d.size(), 80u);  // the simplemap keeps 99 of the 224 frames
    std::sort(d.begin(), d.end());
    std::printf("SENA: %zu frames matched, distance to the simplemap's poses median %.3f m, max %.3f m\n", d.size(),
                d[d.size() / 2], d.back());
    // Measured (seed 1): median 0.21 m, max 0.36 m (localization_demo's likelihood: LF_stdHit 0.2 m,
    // every 20th ray; the reference is a SLAM estimate, not the truth).
    EXPECT_LT(d[d.size() / 2], 0.3);
    EXPECT_LT(d.back(), 0.6);
}
