// amm-calibrate and amm-localize on MRPT's own example datasets (Debian
// package mrpt-common): the odometry model learns known noise, beats MRPT's
// default noise in the same filter, and its learned_motion.ini is pasteable.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>

#include "E2e.h"
#include "amm/app/Cli.h"
#include "amm/app/ProjectConfig.h"
#include "amm/io/Rawlog.h"

namespace fs = std::filesystem;

namespace
{
const std::string kBin = std::string(AMM_BINARY_DIR) + "/bin/";
const std::string kSrc = std::string(AMM_SOURCE_DIR);
const std::string kData = std::string(AMM_MRPT_DATASETS);

using amm::e2e::read;
using amm::e2e::Result;

Result run(const std::string& cmd)
{
    return amm::e2e::run(cmd, fs::temp_directory_path() / ("amm_mrpt_err_" + std::to_string(::getpid())));
}

fs::path outDir(const std::string& name)
{
    const fs::path d = fs::path(AMM_BINARY_DIR) / "test_out" / ("mrpt_" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    return d;
}

nlohmann::json summary(const fs::path& d) { return nlohmann::json::parse(read(d / "summary.json")); }

bool haveDatasets() { return fs::exists(kData + "/kf-slam_demo.rawlog"); }
}  // namespace

namespace
{
/// The rawlog rewritten in MRPT's observations-only form: absolute
/// CObservationOdometry readings (the increments of its CActionRobotMovement2D
/// composed) instead of actions, each reading before its sensory frame's observations.
void writeObservationsOnly(const std::string& in, const fs::path& out)
{
    fs::create_directories(out.parent_path());
    amm::io::RawlogWriter w(out.string());
    mrpt::poses::CPose2D odo(0, 0, 0);
    for (const auto& o : amm::io::readRawlog(in))
    {
        if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(o))
        {
            for (const auto& a : *ac)
                if (auto m = dynamic_cast<const mrpt::obs::CActionRobotMovement2D*>(a.get()))
                    odo = odo + m->rawOdometryIncrementReading;
        }
        else if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(o))
        {
            auto reading = mrpt::obs::CObservationOdometry::Create();
            reading->odometry = odo;
            reading->sensorLabel = "ODOMETRY";
            if (sf->size() > 0) reading->timestamp = (*sf->begin())->timestamp;
            w.write(*reading);
            for (const auto& ob : *sf) w.write(*ob);
        }
    }
    w.close();
}

/// Mean of tr(cov) over pf-localization's "PDF estimation: (…), ESS (B.R.)= … tr(cov): T" lines.
double meanTraceOfCovariance(const std::string& log, size_t& lines)
{
    double sum = 0;
    lines = 0;
    for (size_t p = log.find("tr(cov): "); p != std::string::npos; p = log.find("tr(cov): ", p + 1))
    {
        sum += std::stod(log.substr(p + 9));
        ++lines;
    }
    return lines ? sum / static_cast<double>(lines) : 0.0;
}
}  // namespace

TEST(MrptDatasets, KfSlamDemoLearnsTheSimulatorsOdometryNoise)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    const fs::path out = outDir("kf");
    const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_kf_slam_demo.ini --rawlog " + kData +
                         "/kf-slam_demo.rawlog --ground-truth " + kData +
                         "/kf-slam_demo_ground_truth_robot_path.txt --out " + out.string() +
                         " --set filter.particles=1000 --set em.batch_iterations=12");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = summary(out);
    EXPECT_EQ(j["model"], "odometry");
    EXPECT_EQ(j["steps_with_truth"], 250);
    // The simulator's noise: N(0, 0.04²) on x and y of every moving step.
    for (const char* c : {"X", "Y"})
    {
        const double v = j["effective_variance"][c]["learned_mean_over_moving_steps"];
        EXPECT_NEAR(v / 0.0016, 1.0, 0.2) << c;
        EXPECT_LT(j["effective_variance"][c]["initial_mean_over_moving_steps"].get<double>() / 0.0016, 0.5) << c;
    }
    // The learned noise localises better than MRPT's default in the same filter.
    EXPECT_LT(j["rmse_xy"].get<double>(), 0.5 * j["noise"]["mrpt_default"]["rmse_xy"].get<double>());
    EXPECT_LT(j["rmse_yaw"].get<double>(), j["noise"]["mrpt_default"]["rmse_yaw"].get<double>());
    // MRPT's parameterisations are written and the file can be pasted whole.
    const std::string learned = read(out / "learned_motion.ini");
    for (const char* s : {"[motion]", "model = odometry", "[DummyOdometryParams]", "[mrpt_mmGaussian]", "[mrpt_mmThrun]"})
        EXPECT_NE(learned.find(s), std::string::npos) << s;
    const fs::path pasted = out / "pasted.ini";
    std::ofstream(pasted) << learned;
    EXPECT_NO_THROW(amm::app::loadProjectConfig(pasted.string(), {}));
    EXPECT_GT(j["mrpt"]["mmGaussian"]["minStdXY"].get<double>(), 0.0);
}

// [em] learn_range_noise + learn_bearing_noise on MRPT's kf-slam_demo: its
// CObservationBearingRange states the simulator's σ_r = 0.01 m and σ_b = 0.1°
// (simul-landmarks' stdRange, stdYaw_deg). Started at twice both, online EM
// learned 0.0102–0.0105 m and 0.117–0.131° over seeds 1–8 (README). Bounds:
// σ_r within ±15 %, σ_b within −20 % / +40 % of the truth; a bearing residual
// taken in the world frame (yaw not subtracted) gives tens of degrees.
TEST(MrptDatasets, KfSlamDemoLearnsTheStatedRangeAndBearingStd)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    const fs::path out = outDir("kf_sensor");
    const Result r = run(kBin + "amm-localize " + kSrc + "/ini/mrpt_kf_slam_demo.ini --rawlog " + kData +
                         "/kf-slam_demo.rawlog --ground-truth " + kData +
                         "/kf-slam_demo_ground_truth_robot_path.txt --out " + out.string() +
                         " --mode adaptive --seed 1 --no-plots --set em.learn_range_noise=true"
                         " --set em.learn_bearing_noise=true --set em.range_std_min_m=0.001"
                         " --set em.bearing_std_min_deg=0.001");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = summary(out);
    std::printf("learned range std %.4f m, bearing std %.3f deg (stated 0.01, 0.1)\n",
                j["range_std_learned"].get<double>(), j["bearing_std_learned"].get<double>());
    EXPECT_NEAR(j["range_std_learned"].get<double>(), 0.01, 0.15 * 0.01);
    EXPECT_GT(j["bearing_std_learned"].get<double>(), 0.08);
    EXPECT_LT(j["bearing_std_learned"].get<double>(), 0.14);
}

TEST(MrptDatasets, UwbRealRobotLearnedNoiseBeatsMrptsDefault)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    const fs::path out = outDir("uwb");
    const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_uwb.ini --rawlog " + kData +
                         "/uwb_ro-localization_demo.rawlog --ground-truth " + kData +
                         "/uwb_ro-localization_demo_GT.txt --out " + out.string() + " --calibrated-rawlog");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = summary(out);
    EXPECT_EQ(j["steps_with_truth"], 342);
    // calibrated.rawlog: every action now carries the fitted mmGaussian noise.
    EXPECT_EQ(j["mrpt"]["calibrated_rawlog_actions"], 343);
    const auto objs = amm::io::readRawlog((out / "calibrated.rawlog").string());
    EXPECT_EQ(objs.size(), amm::io::readRawlog(kData + "/uwb_ro-localization_demo.rawlog").size());
    for (const auto& o : objs)
        if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(o))
            for (const auto& a : *ac)
                if (auto m = dynamic_cast<const mrpt::obs::CActionRobotMovement2D*>(a.get()))
                {
                    EXPECT_NEAR(m->motionModelConfiguration.gaussianModel.minStdXY /
                                    j["mrpt"]["mmGaussian"]["minStdXY"].get<double>(), 1.0, 1e-6);  // stored as float
                }
    EXPECT_LT(j["rmse_xy"].get<double>(), 0.5);  // ro-localization: 0.32–0.96 m when it converges
    EXPECT_LT(j["rmse_xy"].get<double>(), j["noise"]["mrpt_default"]["rmse_xy"].get<double>());
    EXPECT_LT(j["rmse_xy"].get<double>(), j["noise"]["mrpt_recorded"]["rmse_xy"].get<double>());

    // amm-localize runs unchanged with the learned file as its configuration.
    const fs::path loc = outDir("uwb_localize");
    const fs::path cfg = out / "learned_as_config.ini";
    std::ofstream(cfg) << read(kSrc + "/ini/mrpt_uwb.ini").substr(0, read(kSrc + "/ini/mrpt_uwb.ini").find("[motion]"))
                       << read(out / "learned_motion.ini")
                       << read(kSrc + "/ini/mrpt_uwb.ini").substr(read(kSrc + "/ini/mrpt_uwb.ini").find("[filter]"));
    const Result l = run(kBin + "amm-localize " + cfg.string() + " --rawlog " + kData +
                         "/uwb_ro-localization_demo.rawlog --ground-truth " + kData +
                         "/uwb_ro-localization_demo_GT.txt --out " + loc.string());
    ASSERT_EQ(l.code, 0) << l.err;
    EXPECT_TRUE(fs::exists(loc / "trajectory.tum"));
    EXPECT_NEAR(summary(loc)["rmse_xy"].get<double>(), j["rmse_xy"].get<double>(), 1e-9);
}

TEST(MrptDatasets, RoSlamDemoRunsWithTheDerivedGroundTruth)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    const fs::path out = outDir("roslam");
    const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_ro_slam_demo.ini --rawlog " + kData +
                         "/RO-SLAM_demo.rawlog --ground-truth " + kSrc +
                         "/datasets/mrpt/RO-SLAM_demo_ground_truth_robot_path.txt --out " + out.string() +
                         " --set em.batch_iterations=6");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = summary(out);
    EXPECT_EQ(j["steps_with_truth"], 100);
    EXPECT_LT(j["rmse_xy"].get<double>(), 0.01);
    // From MRPT's default (≈ 1e-4 m² per step) toward the simulator's 1e-6 m².
    EXPECT_LT(j["effective_variance"]["X"]["learned_mean_over_moving_steps"].get<double>(),
              0.3 * j["effective_variance"]["X"]["initial_mean_over_moving_steps"].get<double>());
}

TEST(MrptDatasets, PfLocalizationReadsTheDummyOdometryParamsItIsHanded)
{
    // The MRPT hand-off, checked with MRPT's own app: pf-localization reads
    // [DummyOdometryParams] for observations-only rawlogs. On RO-SLAM_demo in that
    // form, with the section amm-calibrate wrote (std 2 mm, 0.05 deg per step) and
    // with a far wider one (1 m, 30 deg), the particle cloud (mean trace of the
    // covariance pf-localization logs) must follow the section: a change the app
    // could only make if it read it. Measured: 0.13 vs 1.45 (x11, three runs within
    // 7 %); the ranges bound the cloud, so the ratio is far below the noise ratio.
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    const std::string shipped = "/usr/share/mrpt/config_files/pf-localization/ro-localization-demo.ini";
    if (std::system("command -v pf-localization >/dev/null") != 0 || !fs::exists(shipped))
        GTEST_SKIP() << "pf-localization (mrpt-apps) not installed";
    amm::app::registerAllClasses();
    const fs::path dir = outDir("pf_handoff");
    fs::create_directories(dir);
    const fs::path obsOnly = dir / "roslam_obsonly.rawlog";
    writeObservationsOnly(kData + "/RO-SLAM_demo.rawlog", obsOnly);
    const fs::path cal = dir / "calibrated";
    const Result c = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_ro_slam_demo.ini --rawlog " + obsOnly.string() +
                         " --out " + cal.string() + " --no-plots --set em.batch_iterations=4");
    ASSERT_EQ(c.code, 0) << c.err;
    const std::string learned = read(cal / "learned_motion.ini");
    const auto at = learned.find("[DummyOdometryParams]");
    ASSERT_NE(at, std::string::npos) << learned;
    const std::string section = learned.substr(at, learned.find("\n\n", at) - at) + "\n";
    auto pfRun = [&](const std::string& name, const std::string& dummy) {
        std::ifstream in(shipped);
        std::ofstream o(dir / (name + ".ini"));
        for (std::string line; std::getline(in, line);)
        {
            auto starts = [&](const char* k) { return line.rfind(k, 0) == 0; };
            if (starts("rawlog_file")) line = "rawlog_file=" + obsOnly.string();
            else if (starts("logOutput_dir")) line = "logOutput_dir=" + (dir / ("LOG_" + name)).string();
            else if (starts("SHOW_PROGRESS_3D_REAL_TIME ") || starts("SHOW_PROGRESS_3D_REAL_TIME=")) line = "SHOW_PROGRESS_3D_REAL_TIME=false";
            else if (starts("init_PDF_min_x")) line = "init_PDF_min_x=-1";  // around the true start (0, 0)
            else if (starts("init_PDF_max_x")) line = "init_PDF_max_x=1";
            else if (starts("init_PDF_min_y")) line = "init_PDF_min_y=-1";
            else if (starts("init_PDF_max_y")) line = "init_PDF_max_y=1";
            o << line << "\n";
        }
        o << "\n" << dummy;
        o.close();
        const Result r = run("(cd " + dir.string() + " && pf-localization " + name + ".ini </dev/null >" + name + ".log)");
        EXPECT_EQ(r.code, 0) << r.err;
        size_t lines = 0;
        const double tr = meanTraceOfCovariance(read(dir / (name + ".log")), lines);
        EXPECT_GT(lines, 50u) << name << ": pf-localization's output format changed?";
        return tr;
    };
    const double trLearned = pfRun("learned", section);
    std::string wide = "[DummyOdometryParams]\nminStdXY = 1.0\nminStdPHI = 30\n";
    const double trWide = pfRun("wide", wide);
    std::printf("pf-localization mean tr(cov): learned section %.3g, wide section %.3g\n", trLearned, trWide);
    EXPECT_GT(trWide, 4 * trLearned);
}

TEST(MrptDatasets, RawlogsThatGiveTheConfigurationNothingAreRefused)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    // Laser scans only, with a beacon configuration: nothing to learn from.
    // (It used to print "225 steps … learned", exit 0, and call a_X1 determined.)
    for (const std::string& f : {std::string("2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog"),
                                 std::string("localization_demo.rawlog")})
    {
        const fs::path out = outDir("nothing_" + f.substr(0, 8));
        const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_uwb.ini --rawlog '" + kData + "/" + f +
                             "' --out " + out.string());
        EXPECT_EQ(r.code, 2) << f << ": " << r.err;
        // Named by record and class, with what to add to weigh the scans.
        EXPECT_NE(r.err.find("mrpt::obs::CObservation2DRangeScan '': no map is configured for it: add MRPT's [MetricMap]"),
                  std::string::npos)
            << r.err;
        EXPECT_FALSE(fs::exists(out / "summary.json")) << f;
    }
    // Range-bearing to 70 landmarks with the uwb map of 3 beacons: almost every
    // measurement is to an ID the map does not have.
    const fs::path out = outDir("unknown_ids");
    const Result r = run(kBin + "amm-localize " + kSrc + "/ini/mrpt_uwb.ini --rawlog " + kData +
                         "/kf-slam_demo.rawlog --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("are to IDs the map does not have"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
}

TEST(MrptDatasets, BadInputNamesTheProblem)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    // A velocity-model configuration on an odometry rawlog.
    const fs::path out = outDir("bad1");
    Result r = run(kBin + "amm-localize " + kSrc + "/ini/thesis.ini --rawlog " + kData +
                   "/uwb_ro-localization_demo.rawlog --map " + kData + "/RO-SLAM_demo_ground_truth.txt --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("model = odometry"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
    // A malformed ground-truth file: file and line named.
    const fs::path gt = fs::path(AMM_BINARY_DIR) / "test_out" / ("bad_gt_" + std::to_string(::getpid()) + ".txt");
    fs::create_directories(gt.parent_path());
    std::ofstream(gt) << "0 0 0 0\n1 0.1 nan 0\n";
    r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_uwb.ini --rawlog " + kData +
            "/uwb_ro-localization_demo.rawlog --ground-truth " + gt.string() + " --out " + outDir("bad2").string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(gt.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
}

TEST(MrptDatasets, ObservationsOnlyFormGivesTheSameRun)
{
    if (!haveDatasets()) GTEST_SKIP() << "mrpt-common datasets not installed";
    // The uwb rawlog rewritten in MRPT's observations-only form: absolute
    // CObservationOdometry readings instead of CActionRobotMovement2D increments.
    amm::app::registerAllClasses();
    const fs::path obsOnly = fs::path(AMM_BINARY_DIR) / "test_out" / ("uwb_obsonly_" + std::to_string(::getpid()) + ".rawlog");
    writeObservationsOnly(kData + "/uwb_ro-localization_demo.rawlog", obsOnly);
    const fs::path a = outDir("uwb_actions"), b = outDir("uwb_obsonly");
    const std::string common = " --ground-truth " + kData + "/uwb_ro-localization_demo_GT.txt --set em.batch_iterations=3";
    ASSERT_EQ(run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_uwb.ini --rawlog " + kData +
                  "/uwb_ro-localization_demo.rawlog --out " + a.string() + common).code, 0);
    const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_uwb.ini --rawlog " + obsOnly.string() +
                         " --out " + b.string() + common);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto ja = summary(a), jb = summary(b);
    // The rawlog ends with an action after its last sensory frame: one step more.
    EXPECT_EQ(ja["steps"].get<int>(), jb["steps"].get<int>() + 1);
    // Same increments up to the rounding of composing and differencing poses.
    EXPECT_NEAR(ja["rmse_xy"].get<double>(), jb["rmse_xy"].get<double>(), 0.02);
    EXPECT_FALSE(jb["noise"].contains("mrpt_recorded"));  // no recorded noise in that form
}

TEST(MrptDatasets, FreshSimulLandmarksDataWithKnownNoise)
{
    // Data generated here by MRPT's own simulator with odometry noise 0.02 m
    // (a different noise and seed from kf-slam_demo's 0.04 m, seed 123).
    const std::string cfg = "/usr/share/mrpt/config_files/simul-landmarks/simul_landmarks_demo_EKF-SLAM.ini";
    if (std::system("command -v simul-landmarks >/dev/null") != 0 || !fs::exists(cfg))
        GTEST_SKIP() << "simul-landmarks (mrpt-apps) not installed";
    const fs::path dir = outDir("simul_landmarks");
    fs::create_directories(dir);
    {
        std::ifstream in(cfg);
        std::ofstream o(dir / "simul.ini");
        for (std::string line; std::getline(in, line);)
        {
            auto starts = [&](const char* k) { return line.rfind(k, 0) == 0; };
            if (starts("random_seed")) line = "random_seed = 7";
            else if (starts("odometryNoiseXY_std")) line = "odometryNoiseXY_std=0.02";
            else if (starts("outFile")) line = "outFile=simul.rawlog";
            else if (starts("outDir")) line = "outDir=" + (dir / "sim").string();
            else if (starts("show_in_3d")) line = "show_in_3d = false";
            o << line << "\n";
        }
    }
    ASSERT_EQ(run("cd " + dir.string() + " && simul-landmarks simul.ini </dev/null").code, 0);
    const fs::path sim = dir / "sim";
    const fs::path out = dir / "calibrated";
    const Result r = run(kBin + "amm-calibrate " + kSrc + "/ini/mrpt_kf_slam_demo.ini --rawlog " + (sim / "simul.rawlog").string() +
                         " --ground-truth " + (sim / "simul.rawlog_ground_truth_robot_path.txt").string() + " --map " +
                         (sim / "simul.rawlog_ground_truth.txt").string() + " --out " + out.string() +
                         " --set filter.particles=1000 --set em.batch_iterations=12");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = summary(out);
    for (const char* c : {"X", "Y"})
        EXPECT_NEAR(j["effective_variance"][c]["learned_mean_over_moving_steps"].get<double>() / (0.02 * 0.02), 1.0, 0.2) << c;
    EXPECT_LT(j["rmse_xy"].get<double>(), j["noise"]["mrpt_default"]["rmse_xy"].get<double>());
}
