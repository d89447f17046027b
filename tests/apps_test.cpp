// End-to-end tests of amm-simulate and amm-localize: outputs, determinism, and
// every class of bad input (one clear message naming file/key/record, exit 2,
// no partial output).
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "E2e.h"
#include "amm/app/Cli.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/Sweep.h"
#include "amm/motion/CActionVelocity.h"

namespace fs = std::filesystem;

namespace
{
const std::string kBin = std::string(AMM_BINARY_DIR) + "/bin/";
const std::string kIni = std::string(AMM_SOURCE_DIR) + "/ini/thesis.ini";

using amm::e2e::read;
using amm::e2e::Result;

/// Runs a command; returns its exit code and stderr.
Result run(const std::string& cmd)
{
    return amm::e2e::run(cmd, fs::temp_directory_path() / ("amm_e2e_err_" + std::to_string(::getpid())));
}

/// This test process's folder (ctest runs the tests in parallel processes).
fs::path processDir() { return fs::path(AMM_BINARY_DIR) / "test_out" / ("apps_" + std::to_string(::getpid())); }

fs::path freshDir(const std::string& name)
{
    const fs::path d = processDir() / name;
    fs::remove_all(d);
    return d;
}

/// A scratch file path of this test process (folder created, not wiped).
fs::path scratch(const std::string& name)
{
    const fs::path d = processDir() / "files";
    fs::create_directories(d);
    return d / name;
}

bool emptyOrAbsent(const fs::path& d) { return !fs::exists(d) || fs::is_empty(d); }

/// A simulated mission shared by the tests (simulated once).
const fs::path& simDir()
{
    static const fs::path d = [] {
        const fs::path p = freshDir("sim");
        const Result r = run(kBin + "amm-simulate " + kIni + " --out " + p.string() + " --seed 11");
        if (r.code != 0) throw std::runtime_error("amm-simulate failed: " + r.err);
        return p;
    }();
    return d;
}

std::string localizeCmd(const std::string& rawlog, const fs::path& out, const std::string& extra = "")
{
    return kBin + "amm-localize " + kIni + " --rawlog " + rawlog + " --map " + (simDir() / "map.ini").string() +
           " --out " + out.string() + " " + extra;
}

/// Writes a small rawlog: velocity actions and beacon ranges (value `range`).
void writeRawlog(const fs::path& p, int steps, float range, bool observations = true)
{
    amm::app::registerAllClasses();
    mrpt::io::CFileGZOutputStream f(p.string());
    auto ar = mrpt::serialization::archiveFrom(f);
    for (int k = 1; k <= steps; ++k)
    {
        mrpt::obs::CActionCollection acts;
        acts.insertPtr(amm::CActionVelocity::Create(3.0, 0.1, 1.0));
        ar << acts;
        mrpt::obs::CSensoryFrame sf;
        if (observations)
        {
            auto o = mrpt::obs::CObservationBeaconRanges::Create();
            o->sensedData.resize(1);
            o->sensedData[0].beaconID = 1;
            o->sensedData[0].sensedDistance = range;
            sf.insert(o);
        }
        ar << sf;
    }
}

void expectCleanFailure(const Result& r, const fs::path& out, const std::vector<std::string>& mustMention)
{
    EXPECT_EQ(r.code, 2) << r.err;
    // one clear error line, the last thing printed (progress lines may precede it)
    const std::string trimmed = r.err.substr(0, r.err.find_last_not_of('\n') + 1);
    const std::string last = trimmed.substr(trimmed.rfind('\n') == std::string::npos ? 0 : trimmed.rfind('\n') + 1);
    EXPECT_NE(last.find("error: "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("error"), r.err.rfind("error: ")) << "more than one error line: " << r.err;
    for (const auto& m : mustMention) EXPECT_NE(r.err.find(m), std::string::npos) << "missing '" << m << "' in: " << r.err;
    EXPECT_TRUE(emptyOrAbsent(out)) << "partial output left in " << out;
}
}  // namespace

TEST(Apps, SimulateThenLocalizeWritesEveryOutput)
{
    for (const char* f : {"simulation.rawlog", "ground_truth.tum", "map.ini", "true_params.csv", "config.ini", "summary.json"})
        EXPECT_TRUE(fs::exists(simDir() / f)) << f;
    const fs::path out = freshDir("loc");
    const Result r = run(localizeCmd((simDir() / "simulation.rawlog").string(), out,
                                     "--ground-truth " + (simDir() / "ground_truth.tum").string()));
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"trajectory.tum", "steps.csv", "summary.json", "config.ini", "trajectory.png", "error.png"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    for (const char* f : {"trajectory.png", "error.png"})  // real PNGs, not empty files
        EXPECT_EQ(read(out / f).substr(1, 3), "PNG") << f;
    for (const auto& e : fs::directory_iterator(out))  // no scratch files left
        EXPECT_EQ(e.path().filename().string().rfind('.', 0), std::string::npos) << e.path();
    const auto j = nlohmann::json::parse(read(out / "summary.json"));
    for (const char* k : {"seed", "steps", "particles", "wall_seconds", "rmse_xy", "mean_err_xy", "params"})
        EXPECT_TRUE(j.contains(k)) << k;
    EXPECT_EQ(j["steps"], 400);
    EXPECT_LT(j["rmse_xy"].get<double>(), 10.0);
    EXPECT_EQ(j["params"]["a_Vv"], 0.05);
    // steps.csv: header + 400 rows with the documented columns
    const std::string csv = read(out / "steps.csv");
    EXPECT_EQ(csv.rfind("step,true_x,true_y,true_yaw,est_x,est_y,est_yaw,err_xy,ess,a_Vv,a_Vw,a_V1,a_Wv,a_Ww,a_W1\n", 0), 0u);
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 401);
    // the effective config is itself a valid input
    const fs::path again = freshDir("loc_again");
    EXPECT_EQ(run(kBin + "amm-localize " + (out / "config.ini").string() + " --rawlog " +
                  (simDir() / "simulation.rawlog").string() + " --out " + again.string())
                  .code,
              0);
}

TEST(Apps, CalibrateSaysWhetherItHelpedAndWhenItDidNotConverge)
{
    // Batch EM on the simulated thesis world, stopped after 2 iterations: it
    // says it did not converge (a warning, exit 0, a key in the summary), keeps
    // the iterate with the highest log-evidence, and compares the noises by
    // name: the starting noise, the learned one, each with its log-evidence and
    // RMSE against the truth.
    const fs::path out = freshDir("calibrate_report");
    const std::string rawlog = (simDir() / "simulation.rawlog").string();
    const Result r = run(kBin + "amm-calibrate " + kIni + " --rawlog " + rawlog + " --map " +
                         (simDir() / "map.ini").string() + " --ground-truth " + (simDir() / "ground_truth.tum").string() +
                         " --out " + out.string() + " --set em.batch_iterations=2 --set em.batch_tolerance=1e-12");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("EM iterate 1/2: log-evidence"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("warning: batch EM did not converge after 2 iterations"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("the log-evidence over the starting noise"), std::string::npos) << r.err;
    const auto j = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_FALSE(j["converged"].get<bool>());
    EXPECT_TRUE(j["warnings"].contains("not_converged"));
    for (const char* k : {"initial", "learned"})
    {
        ASSERT_TRUE(j["noise"].contains(k)) << k;
        EXPECT_TRUE(j["noise"][k]["log_evidence"].is_number()) << k;
        EXPECT_TRUE(j["noise"][k]["rmse_xy"].is_number()) << k;
    }
    EXPECT_EQ(j["helped"]["log_evidence"].get<bool>(),
              j["noise"]["learned"]["log_evidence"].get<double>() > j["noise"]["initial"]["log_evidence"].get<double>());
    // The learned noise is the trace's row with the highest log-evidence.
    std::istringstream trace(read(out / "em_trace.csv"));
    std::string line;
    std::getline(trace, line);
    double best = -1e300;
    int bestRow = -1;
    for (int row = 0; std::getline(trace, line); ++row)
    {
        const double ev = std::stod(line.substr(line.find(',') + 1));
        if (ev > best) best = ev, bestRow = row;
    }
    EXPECT_EQ(j["best_iteration"].get<int>(), bestRow);
    // The progress lines number the iterates as the trace and the summary do.
    EXPECT_NE(r.err.find("EM iterate 0/2 (the starting noise): log-evidence"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("EM iterate 2/2 (the last M-step's noise): log-evidence"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("iterate " + std::to_string(bestRow) + " kept"), std::string::npos) << r.err;
    EXPECT_NE(read(out / "learned_motion.ini").find("iterate " + std::to_string(bestRow) + " kept"), std::string::npos);
    for (const char* f : {"trajectory.png", "error.png", "em_trace.png"})
        EXPECT_EQ(read(out / f).substr(1, 3), "PNG") << f;
    // The thesis world's controls are constant (v = 3, w = 0.1): no single
    // coefficient is determined, the variance at the operating point is, and
    // the summary says which motion would determine the others.
    for (const char* ch : {"V", "W"})
    {
        const auto& id = j["identifiability"][ch];
        ASSERT_TRUE(id.is_object()) << j["identifiability"].dump(1);
        EXPECT_EQ(id["undetermined"].size(), 3u) << id.dump(1);
        EXPECT_TRUE(id["operating_point"]["determined"].get<bool>()) << id.dump(1);
        EXPECT_TRUE(id["operating_point"]["std_error"].is_number()) << id.dump(1);
        const std::string advice = id["advice"];
        for (const char* what : {"several speeds", "several turn rates", "little motion"})
            EXPECT_NE(advice.find(what), std::string::npos) << advice;
        // Observed information of the extra pass's trajectories; the complete-data
        // standard error beside it ignores what the smoothing leaves uncertain.
        EXPECT_NE(id["standard_errors"].get<std::string>().find("observed (Louis) information of 200 trajectories"),
                  std::string::npos)
            << id.dump(1);
        const auto& op = id["operating_point"];
        EXPECT_GT(op["std_error"].get<double>(), op["complete_data_std_error"].get<double>()) << id.dump(1);
        // A conditional standard error names the held coefficients, all undetermined.
        ASSERT_TRUE(op["std_error_conditional_on"].is_array()) << id.dump(1);
        for (const auto& held : op["std_error_conditional_on"])
            EXPECT_NE(std::find(id["undetermined"].begin(), id["undetermined"].end(), held), id["undetermined"].end())
                << id.dump(1);
        // So does a coefficient's, never itself: a held coefficient has no standard error.
        // (The thesis world holds nothing; Identifiability_test covers the held cases.)
        for (const auto& [name, c] : id["coefficients"].items())
        {
            ASSERT_TRUE(c["std_error_conditional_on"].is_array()) << id.dump(1);
            for (const auto& held : c["std_error_conditional_on"])
            {
                EXPECT_NE(held.get<std::string>(), name) << id.dump(1);
                EXPECT_TRUE(id["coefficients"][held.get<std::string>()]["std_error"].is_null()) << id.dump(1);
            }
        }
        EXPECT_EQ(id["information"].size(), 3u) << id.dump(1);
    }
    // Every pass's standard errors in the trace, one column per parameter.
    EXPECT_NE(read(out / "em_trace.csv").find(",se_a_Vv,"), std::string::npos);
    EXPECT_NE(read(out / "em_trace.csv").find(",held_for_se\n"), std::string::npos);
    EXPECT_NE(read(out / "learned_motion.ini").find("(not determined by this log)"), std::string::npos);
    // ... and the variance at the operating point, which this log determines.
    const std::string learned = read(out / "learned_motion.ini");
    const auto sv = learned.find("#   s_V(v=");
    ASSERT_NE(sv, std::string::npos) << learned;
    EXPECT_EQ(learned.substr(sv, learned.find('\n', sv) - sv).find("not determined"), std::string::npos) << learned;
}

TEST(Apps, SameSeedGivesByteIdenticalOutputs)
{
    const fs::path a = freshDir("det_a"), b = freshDir("det_b");
    const std::string rawlog = (simDir() / "simulation.rawlog").string();
    const std::string gt = "--seed 5 --ground-truth " + (simDir() / "ground_truth.tum").string();
    ASSERT_EQ(run(localizeCmd(rawlog, a, gt)).code, 0);
    ASSERT_EQ(run(localizeCmd(rawlog, b, gt)).code, 0);
    EXPECT_EQ(read(a / "steps.csv"), read(b / "steps.csv"));
    EXPECT_EQ(read(a / "trajectory.tum"), read(b / "trajectory.tum"));
    const fs::path c = freshDir("det_c");
    ASSERT_EQ(run(localizeCmd(rawlog, c, "--seed 6")).code, 0);
    EXPECT_NE(read(a / "trajectory.tum"), read(c / "trajectory.tum"));
}

TEST(BadInput, MissingConfigFile)
{
    const fs::path out = freshDir("bad_cfg");
    expectCleanFailure(run(kBin + "amm-localize /nonexistent/x.ini --rawlog r --out " + out.string()), out,
                       {"/nonexistent/x.ini", "cannot open"});
}

TEST(BadInput, MissingRawlog)
{
    const fs::path out = freshDir("bad_rawlog");
    expectCleanFailure(run(localizeCmd("/nonexistent/r.rawlog", out)), out, {"/nonexistent/r.rawlog", "not found"});
}

TEST(BadInput, UnknownKey)
{
    const fs::path out = freshDir("bad_key");
    expectCleanFailure(run(localizeCmd((simDir() / "simulation.rawlog").string(), out, "--set filter.particels=10")),
                       out, {"--set filter.particels=10", "unknown key in section [filter]"});
}

TEST(BadInput, NonNumericValue)
{
    const fs::path out = freshDir("bad_num");
    expectCleanFailure(run(localizeCmd((simDir() / "simulation.rawlog").string(), out, "--set motion.a_Vv=abc")), out,
                       {"--set motion.a_Vv=abc", "expected a finite number"});
}

TEST(BadInput, OutOfRangeValues)
{
    const std::string rawlog = (simDir() / "simulation.rawlog").string();
    const std::array<std::array<std::string, 2>, 4> cases{{{"motion.a_Vv=-0.5", "--set motion.a_Vv=-0.5: must be >= 0"},
                                                           {"filter.particles=0", "--set filter.particles=0: must be >= 1"},
                                                           {"filter.resample_beta=1.5", "must be in (0, 1]"},
                                                           {"filter.resample_beta=0", "must be in (0, 1]"}}};
    for (const auto& [set, msg] : cases)
    {
        const fs::path out = freshDir("bad_range");
        expectCleanFailure(run(localizeCmd(rawlog, out, "--set " + set)), out, {msg});
    }
    const fs::path out = freshDir("bad_range_sim");
    expectCleanFailure(run(kBin + "amm-simulate " + kIni + " --out " + out.string() + " --set simulation.steps=0"),
                       out, {"--set simulation.steps=0"});
}

TEST(BadInput, LearnRangeNoiseNeedsTheGaussianRangeModelAndBeacons)
{
    const std::string rawlog = (simDir() / "simulation.rawlog").string();
    const std::array<std::array<std::string, 2>, 2> cases{
        {{"--set em.learn_range_noise=true --set sensors.range_outlier_probability=0.1",
          "[em] learn_range_noise = true needs [sensors] range_outlier_probability = 0"},
         {"--set em.learn_range_noise=true --set sensors.range_std_from_observation=true",
          "[em] learn_range_noise = true needs [sensors] range_std_from_observation = false"}}};
    for (const auto& [set, msg] : cases)
    {
        const fs::path out = freshDir("bad_learn_range");
        expectCleanFailure(run(localizeCmd(rawlog, out, set + " --mode adaptive")), out, {msg});
    }
    // A bearing std cannot be learned from ranges alone.
    const fs::path out = freshDir("bad_learn_bearing");
    expectCleanFailure(run(localizeCmd(rawlog, out, "--set em.learn_bearing_noise=true --mode adaptive")), out,
                       {"[em] learn_bearing_noise = true, but", "has no range-bearing measurements (CObservationBearingRange)"});
}


TEST(BadInput, TruncatedRawlog)
{
    const fs::path plain = scratch("plain.rawlog");
    writeRawlog(plain, 10, 5.0f);
    const fs::path cut = scratch("truncated.rawlog");
    {
        std::string gz = read(plain);
        std::ofstream(cut, std::ios::binary) << gz.substr(0, gz.size() / 2);
    }
    const fs::path out = freshDir("bad_trunc");
    const Result r = run(localizeCmd(cut.string(), out));
    expectCleanFailure(r, out, {"truncated.rawlog"});
    EXPECT_TRUE(r.err.find("truncated") != std::string::npos || r.err.find("corrupt") != std::string::npos) << r.err;
}

TEST(BadInput, UnknownClassInRawlog)
{
    // The classes are known to this test but the rawlog is then edited so that
    // a class name becomes one no library defines.
    const fs::path p = scratch("unknown_plain.rawlog");
    writeRawlog(p, 3, 5.0f);
    // decompress to edit the class name; rawlogs may be plain or gz
    const fs::path edited = scratch("unknown.rawlog");
    ASSERT_EQ(std::system(("gzip -dc < " + p.string() + " > " + edited.string()).c_str()), 0);
    std::string bytes = read(edited);
    const auto pos = bytes.find("amm::CActionVelocity");
    ASSERT_NE(pos, std::string::npos);
    bytes.replace(pos, 20, "amm::CActionVelocitX");
    std::ofstream(edited, std::ios::binary | std::ios::trunc) << bytes;
    const fs::path out = freshDir("bad_class");
    expectCleanFailure(run(localizeCmd(edited.string(), out)), out,
                       {"unknown.rawlog", "record 0", "amm::CActionVelocitX", "unknown to this program"});
}

TEST(BadInput, RawlogWithoutObservations)
{
    const fs::path p = scratch("noobs.rawlog");
    writeRawlog(p, 5, 0.0f, false);
    const fs::path out = freshDir("bad_noobs");
    expectCleanFailure(run(localizeCmd(p.string(), out)), out, {"noobs.rawlog", "no usable observations"});
}

TEST(BadInput, CorruptCountsInMrptRecordsAreRefusedAtOnce)
{
    // MRPT sizes containers from counts in the file before reading them: these
    // fuzzer inputs made amm-localize take 5 GB for 48 s, 15.7 GB for 157 s
    // (CActionCollection, CSensoryFrame) and GBs for the beacon ranges of a
    // CObservationBeaconRanges before its error. The reader checks the two
    // containers' counts against the bytes left and caps the address space
    // while MRPT reads (io/Rawlog.cpp), so each is now a one-line error.
    const std::string dir = std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/rawlog/";
    for (const auto& [file, message] :
         {std::pair{"mrpt-actioncollection-huge-count.rawlog", "corrupt count"},
          {"mrpt-sensoryframe-huge-count.rawlog", "corrupt count"},
          {"mrpt-beaconranges-huge-count.mrpt-oom", "asks for more memory"}})
    {
        const fs::path out = freshDir(std::string("corrupt_count_") + file);
        expectCleanFailure(run(localizeCmd(dir + file, out)), out, {file, message});
    }
}

TEST(BadInput, NanAndInfInData)
{
    const fs::path p = scratch("nan.rawlog");
    writeRawlog(p, 5, std::nanf(""));
    const fs::path out = freshDir("bad_nan");
    expectCleanFailure(run(localizeCmd(p.string(), out)), out, {"nan.rawlog", "record 1", "range = nan"});

    const fs::path pinf = scratch("inf.rawlog");
    writeRawlog(pinf, 5, INFINITY);
    expectCleanFailure(run(localizeCmd(pinf.string(), out)), out, {"inf.rawlog", "range = inf"});

    const fs::path gt = scratch("nan_gt.tum");
    std::ofstream(gt) << "0 1 2 0 0 0 0 1\n1 nan 2 0 0 0 0 1\n";
    expectCleanFailure(run(localizeCmd((simDir() / "simulation.rawlog").string(), out, "--ground-truth " + gt.string())),
                       out, {"nan_gt.tum", "line 2", "field 2 = nan"});
}

TEST(BadInput, BadCommandLine)
{
    const fs::path out = freshDir("bad_cli");
    expectCleanFailure(run(kBin + "amm-localize " + kIni + " --rawlog x --out " + out.string() + " --bogus 1"), out,
                       {"unknown option --bogus"});
    expectCleanFailure(run(kBin + "amm-localize " + kIni + " --out " + out.string()), out, {"--rawlog"});
}

TEST(ShippedConfigs, EveryIniLoadsStrictly)
{
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(fs::path(AMM_SOURCE_DIR) / "ini"))
    {
        if (e.path().extension() != ".ini" || e.path().filename() == "sonar.ini") continue;
        if (e.path().filename().string().rfind("sweep", 0) == 0)  // an amm-sweep file, not a configuration
            EXPECT_NO_THROW(amm::app::readSweep(e.path().string())) << e.path();
        else
            EXPECT_NO_THROW(amm::app::loadProjectConfig(e.path().string(), {})) << e.path();
        ++n;
    }
    EXPECT_GE(n, 7u);
}

namespace
{
/// Columns of a CSV with a header line, by name.
std::map<std::string, std::vector<double>> readCsv(const fs::path& p)
{
    std::ifstream in(p);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::stringstream hs(line);
    for (std::string f; std::getline(hs, f, ',');) names.push_back(f);
    std::map<std::string, std::vector<double>> cols;
    while (std::getline(in, line))
    {
        std::stringstream ls(line);
        size_t i = 0;
        for (std::string f; std::getline(ls, f, ',') && i < names.size(); ++i)
            cols[names[i]].push_back(f.empty() ? NAN : std::stod(f));
    }
    return cols;
}
}  // namespace

// ini/thesis_bearing_noise_change.ini end to end: amm-simulate names the
// sensor, the rawlog holds bearings, and amm-experiment learns the bearing std
// (2° → 6° at step 100) into summary.json beside the range std. Bound (seed 3,
// 200 steps, not a seed the INI was chosen on): the learned bearing std within
// ±25 % of 6°, the range std within ±25 % of 2 m.
TEST(Apps, ExperimentLearnsTheBearingStdOfRangeBearingData)
{
    const std::string ini = std::string(AMM_SOURCE_DIR) + "/ini/thesis_bearing_noise_change.ini";
    const fs::path sim = freshDir("bearing_sim");
    const Result s = run(kBin + "amm-simulate " + ini + " --out " + sim.string() + " --set simulation.steps=120");
    ASSERT_EQ(s.code, 0) << s.err;
    EXPECT_NE(s.err.find("120 steps, sensor: 4 landmarks (range and bearing), changes: 100 bearing_std 6"),
              std::string::npos)
        << s.err;
    EXPECT_NE(read(sim / "true_params.csv").find(",range_std,bearing_std\n"), std::string::npos);

    const fs::path out = freshDir("bearing_exp");
    const Result r = run(kBin + "amm-experiment " + ini + " --out " + out.string() +
                         " --seeds 1 --seed 3 --no-plots --set simulation.steps=200");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto top = nlohmann::json::parse(read(out / "summary.json"));
    const auto js = nlohmann::json::parse(read(out / "seed_3" / "summary.json"));
    EXPECT_EQ(js["bearing_std"]["true"].get<double>(), 6.0);
    EXPECT_NEAR(js["bearing_std"]["learned"].get<double>(), 6.0, 0.25 * 6.0);
    EXPECT_NEAR(js["range_std"]["learned"].get<double>(), 2.0, 0.25 * 2.0);
    EXPECT_EQ(top["bearing_std"]["learned"].get<double>(), js["bearing_std"]["learned"].get<double>());
    // steps_adaptive.csv: the stds each step was weighed with, 2 and 2° at the start,
    // the learned ones at the end.
    const auto steps = readCsv(out / "seed_3" / "steps_adaptive.csv");
    ASSERT_EQ(steps.at("bearing_std").size(), 200u);
    EXPECT_EQ(steps.at("bearing_std").front(), 2.0);
    EXPECT_EQ(steps.at("range_std").front(), 2.0);
    EXPECT_NEAR(steps.at("bearing_std").back(), js["bearing_std"]["learned"].get<double>(), 1e-6);
    EXPECT_NEAR(steps.at("range_std").back(), js["range_std"]["learned"].get<double>(), 1e-6);
    EXPECT_EQ(readCsv(out / "seed_3" / "steps_static.csv").count("bearing_std"), 0u);
    EXPECT_NE(r.err.find("learned / true bearing std at the end, median (quartiles): "), std::string::npos) << r.err;
}

// amm-experiment's adaptation figures, recomputed here from the seed's CSVs
// (docs/em.md#adaptation-metrics): rise_steps from the first step after the
// change, settled_error over the second half, at the operating point it reports.
TEST(Experiment, AdaptationFiguresFollowFromTheStepsCsv)
{
    const fs::path out = freshDir("exp_adaptation");
    const Result r = run(kBin + "amm-experiment " + kIni + " --out " + out.string() +
                         " --seeds 1 --seed 2 --no-plots --set simulation.steps=160");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto top = nlohmann::json::parse(read(out / "summary.json"));
    const auto js = nlohmann::json::parse(read(out / "seed_2" / "summary.json"));
    const auto est = readCsv(out / "seed_2" / "steps_adaptive.csv"), tru = readCsv(out / "seed_2" / "true_params.csv");
    const double v = js["operating_point"]["v"], w = js["operating_point"]["w"];
    const size_t change = top["change_step"].get<size_t>(), T = 160;
    ASSERT_EQ(est.at("step").size(), T);
    ASSERT_EQ(tru.at("step").size(), T);
    for (const std::string c : {"V", "W"})
    {
        auto s = [&](const std::map<std::string, std::vector<double>>& m, size_t k) {
            return v * v * m.at("a_" + c + "v")[k] + w * w * m.at("a_" + c + "w")[k] + m.at("a_" + c + "1")[k];
        };
        size_t rise = T - (change - 1);
        bool reached = false;
        for (size_t k = change - 1; k < T && !reached; ++k)
            if (std::abs(s(est, k) / s(tru, k) - 1.0) <= 0.25) rise = k - (change - 1), reached = true;
        std::vector<double> err;
        for (size_t k = T / 2; k < T; ++k) err.push_back(std::abs(std::log(s(est, k) / s(tru, k))));
        std::sort(err.begin(), err.end());
        const double settled = 0.5 * (err[err.size() / 2 - 1] + err[err.size() / 2]);  // 80 values
        const auto& a = js["adaptation"][c];
        EXPECT_EQ(a["rise_steps"].get<size_t>(), rise) << c;
        EXPECT_EQ(a["reached"].get<bool>(), reached) << c;
        EXPECT_NEAR(a["settled_error"].get<double>(), settled, 1e-4) << c;  // the CSV rounds
        EXPECT_EQ(top["adaptation"][c]["rise_steps"]["median"].get<double>(), static_cast<double>(rise)) << c;
        EXPECT_EQ(top["adaptation"][c]["seeds_never_within_25pct"].get<int>(), reached ? 0 : 1) << c;
    }
    EXPECT_TRUE(top["modes"]["adaptive"].contains("rmse_before_change"));
    // Each change alarm names the channel it blamed.
    ASSERT_EQ(js["em_change_alarm_channels"].size(), js["em_change_alarms"].size());
    for (const auto& c : js["em_change_alarm_channels"])
        EXPECT_TRUE(c == "V" || c == "W") << c;
}

TEST(Apps, ExperimentSaysWhenEachSeedIsFinalAndClosesWithATable)
{
    const fs::path out = freshDir("closing_table");
    const Result r = run(kBin + "amm-experiment " + std::string(AMM_SOURCE_DIR) +
                         "/ini/thesis_4_2_case1.ini --seeds 2 --set simulation.steps=80 --no-plots --jobs 1 --out " +
                         out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    // Each seed's folder is final as soon as the seed ends, and the line says so.
    for (const char* s : {"seed 1 (1/2) done in ", "seed 2 (2/2) done in "})
        EXPECT_NE(r.err.find(s), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("seed_1/ is final"), std::string::npos) << r.err;
    // The closing table: per mode the median with quartiles and the ratio to
    // static, then the learned / true variances; no 16-digit numbers.
    EXPECT_NE(r.err.find("2 seed(s), 80 steps; RMSE after the change at step 60 [m], median (quartiles):"),
              std::string::npos)
        << r.err;
    for (const char* mode : {"static", "adaptive", "oracle", "dead_reckoning"})
    {
        const size_t at = r.err.find(std::string("amm-experiment:   ") + mode + " ");
        ASSERT_NE(at, std::string::npos) << mode << ": " << r.err;
        const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
        EXPECT_NE(line.find(" x static"), std::string::npos) << line;
        EXPECT_NE(line.find(" - "), std::string::npos) << line;  // the quartiles
    }
    EXPECT_NE(r.err.find("amm-experiment:   static              "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("1.000 x static"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("learned / true effective variance, median (quartiles): V "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("0000000"), std::string::npos) << "unrounded numbers: " << r.err;
}

TEST(Apps, SimulateNamesTheSensorAndTheScheduledChanges)
{
    const fs::path out = freshDir("sim_message");
    const Result r = run(kBin + "amm-simulate " + std::string(AMM_SOURCE_DIR) + "/ini/thesis_4_2_case1.ini --out " +
                         out.string() + " --set simulation.steps=70");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("amm-simulate: 70 steps, sensor: 4 beacons (ranges), changes: 60 set a_Vv 0.5, seed "),
              std::string::npos)
        << r.err;
    // The sonar mission: no beacon is seen, and the DVL's change is named.
    const fs::path sonar = freshDir("sim_message_sonar");
    const Result s = run(kBin + "amm-simulate " + std::string(AMM_SOURCE_DIR) + "/ini/sonar_circle.ini --out " +
                         sonar.string() + " --set simulation.steps=3");
    ASSERT_EQ(s.code, 0) << s.err;
    EXPECT_NE(s.err.find("3 steps, sensor: side-scan sonar (no beacon ranges), changes: 200 DVL std 0.3 m/s, 0.03 rad/s"),
              std::string::npos)
        << s.err;
}
