// End-to-end tests of the sonar apps: run the binaries on the real Iver2 file
// and on broken copies of it (exit codes, outputs, no partial output).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../../sonar/tests/TestData.h"
#include "amm/sonar/SideScanIo.h"
#include "amm/sonar/XtfReader.h"
#include "amm/sonar/registerClasses.h"

namespace fs = std::filesystem;

namespace
{
const std::string& kXtf = amm::test::kIver2Xtf;
const std::string kBin = std::string(AMM_BINARY_DIR) + "/bin/";

fs::path scratch(const std::string& tag)
{
    const auto p = fs::temp_directory_path() / ("amm_sonar_e2e_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

/// Runs a command, returns its exit code; stderr goes to `err`.
int run(const std::string& cmd, const fs::path& err)
{
    const int rc = std::system((cmd + " > /dev/null 2> " + err.string()).c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

/// The Iver2 file the apps are run on, or a fatal failure naming it.
void requireXtf(std::vector<uint8_t>& bytes)
{
    ASSERT_NO_FATAL_FAILURE(amm::test::readDataFile(kXtf, bytes));
    ASSERT_GT(bytes.size(), 1000u) << kXtf << ": too short for the truncated copy";
}

/// The Iver2 file without its last 1000 bytes, in `dir`.
fs::path truncatedCopy(const fs::path& dir, const std::vector<uint8_t>& xtf)
{
    const auto p = dir / "truncated.xtf";
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(xtf.data()), static_cast<std::streamsize>(xtf.size() - 1000));
    return p;
}
}  // namespace

TEST(SonarAppsE2E, Xtf2RawlogIsLossless)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    amm::sonar::registerClasses();
    const auto d = scratch("x2r");
    const auto out = d / "iver2.rawlog";
    ASSERT_EQ(run(kBin + "amm-xtf2rawlog " + kXtf + " " + out.string() + " --pings-per-block 50", d / "err"), 0)
        << slurp(d / "err");
    const auto x = amm::sonar::readXtf(kXtf);
    const auto r = amm::sonar::loadSideScan(out.string(), 0);
    EXPECT_EQ(r.kind, "rawlog");
    ASSERT_EQ(r.pings.size(), 461u);
    ASSERT_EQ(r.blocks.size(), 10u);  // 9 × 50 + 11
    EXPECT_EQ(r.blocks.back().second - r.blocks.back().first, 11u);
    for (size_t i = 0; i < 461; ++i)
    {
        EXPECT_EQ(r.pings[i].port, x.pings[i].port);
        EXPECT_EQ(r.pings[i].stbd, x.pings[i].stbd);
        EXPECT_EQ(r.pings[i].timestamp, x.pings[i].timestamp);
        EXPECT_EQ(r.pings[i].lat_deg, x.pings[i].lat_deg);
    }
    for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().string().find(".partial"), std::string::npos);
    fs::remove_all(d);
}

TEST(SonarAppsE2E, Xtf2RawlogRefusesTruncatedInput)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("x2rbad");
    const auto in = truncatedCopy(d, xtf);
    const auto out = d / "out.rawlog";
    EXPECT_EQ(run(kBin + "amm-xtf2rawlog " + in.string() + " " + out.string(), d / "err"), 2);
    const std::string err = slurp(d / "err");
    EXPECT_EQ(lines(err), 1u) << err;
    EXPECT_NE(err.find("amm-xtf2rawlog: error: " + in.string() + ": byte "), std::string::npos) << err;
    EXPECT_NE(err.find("truncated"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(out));
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarViewOnRealXtf)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("view");
    const auto out = d / "out";
    ASSERT_EQ(run(kBin + "amm-sonar-view " + kXtf + " --out " + out.string(), d / "err"), 0) << slurp(d / "err");
    const std::string csv = slurp(out / "pings.csv");
    EXPECT_EQ(lines(csv), 462u);
    EXPECT_EQ(csv.substr(0, csv.find('\n')),
              "ping,time_unix,lat_deg,lon_deg,heading_deg,speed_mps,altitude_m,depth_m,samples_port,samples_stbd");
    EXPECT_NE(csv.find("\n0,1378847588.000,,,,,0.000,,1024,1024\n"), std::string::npos);
    EXPECT_NE(csv.find("\n1,1378847588.130,48.44545000,-68.82793500,354.180,0.8798,11.450,14.030,1024,1024\n"),
              std::string::npos);
    for (const char* f : {"waterfall_raw.png", "waterfall_processed.png", "landmarks.csv", "config.ini"})
        EXPECT_GT(fs::file_size(out / f), 0u) << f;
    // Waterfalls with axes at a size a screen shows (PNG width and height in
    // the IHDR chunk, big-endian at bytes 16 and 20), whatever the ping count.
    for (const char* f : {"waterfall_raw.png", "waterfall_processed.png"})
    {
        const std::string png = slurp(out / f);
        ASSERT_GT(png.size(), 24u) << f;
        auto be32 = [&](size_t at) {
            return (static_cast<uint32_t>(static_cast<uint8_t>(png[at])) << 24) |
                   (static_cast<uint32_t>(static_cast<uint8_t>(png[at + 1])) << 16) |
                   (static_cast<uint32_t>(static_cast<uint8_t>(png[at + 2])) << 8) | static_cast<uint8_t>(png[at + 3]);
        };
        EXPECT_LE(be32(16), 1600u) << f;
        EXPECT_LE(be32(20), 1600u) << f;
    }
    for (const auto& e : fs::directory_iterator(out))  // no scratch images left
        EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(j["pings"], 461);
    EXPECT_EQ(j["pings_with_nav"], 460);
    EXPECT_EQ(j["blocks"], 8);
    EXPECT_EQ(j["blocks_processed"], 8);
    EXPECT_EQ(j["warnings"]["altitude_substituted"], 1);
    for (const auto& n : j["landmarks_per_block"]) EXPECT_LE(n.get<int>(), 4);
    EXPECT_EQ(lines(slurp(out / "landmarks.csv")), 1u + j["landmarks"].get<size_t>());
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarViewReadsTheRawlogLikeTheXtf)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("viewrl");
    const auto rl = d / "iver2.rawlog";
    ASSERT_EQ(run(kBin + "amm-xtf2rawlog " + kXtf + " " + rl.string(), d / "err"), 0);
    ASSERT_EQ(run(kBin + "amm-sonar-view " + rl.string() + " --out " + (d / "a").string(), d / "err"), 0)
        << slurp(d / "err");
    ASSERT_EQ(run(kBin + "amm-sonar-view " + kXtf + " --out " + (d / "b").string(), d / "err"), 0);
    EXPECT_EQ(slurp(d / "a" / "pings.csv"), slurp(d / "b" / "pings.csv"));
    EXPECT_EQ(slurp(d / "a" / "landmarks.csv"), slurp(d / "b" / "landmarks.csv"));
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarViewBadInputLeavesNoOutput)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("viewbad");
    const auto in = truncatedCopy(d, xtf);
    const auto out = d / "out";
    EXPECT_EQ(run(kBin + "amm-sonar-view " + in.string() + " --out " + out.string(), d / "err"), 2);
    EXPECT_EQ(lines(slurp(d / "err")), 1u) << slurp(d / "err");
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
    // A typo in the configuration is an error too.
    EXPECT_EQ(run(kBin + "amm-sonar-view " + kXtf + " --out " + out.string() +
                      " --set sonar_processing.median_kernel=3",
                  d / "err"),
              2);
    EXPECT_NE(slurp(d / "err").find("median_kernel"), std::string::npos) << slurp(d / "err");
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
    // Not a side-scan file.
    const auto junk = d / "junk.rawlog";
    std::ofstream(junk) << "not a rawlog";
    EXPECT_EQ(run(kBin + "amm-sonar-view " + junk.string() + " --out " + out.string(), d / "err"), 2);
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarMotionOnRealXtf)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("motion");
    const auto out = d / "out";
    ASSERT_EQ(run(kBin + "amm-sonar-motion " + kXtf + " --out " + out.string() +
                      " --set sonar_motion.max_keypoints_per_block=200",
                  d / "err"),
              0)
        << slurp(d / "err");
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(j["blocks"], 14);  // starts every 32 pings
    EXPECT_EQ(j["overlapping_pairs"], 13);
    // Shared pings: the shift is the block offset by construction (docs/sonar.md).
    EXPECT_EQ(j["overlapping_pairs_fitted"], 13);
    EXPECT_EQ(j["overlapping_pairs_row_shift_equals_block_offset"], 13);
    EXPECT_LT(std::abs(j["median_dx_minus_nav_offset_m"].get<double>()), 0.01);
    EXPECT_GT(fs::file_size(out / "motion.png"), 1000u);
    EXPECT_EQ(lines(slurp(out / "blocks.csv")), 15u);
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarMotionShippedSettingsFitTheShippedFileAndAFailureSaysWhy)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    const auto d = scratch("motion_defaults");
    // The defaults (and ini/sonar.ini) fit the overlapping pairs of the Iver2 file.
    ASSERT_EQ(run(kBin + "amm-sonar-motion " + kXtf + " --out " + (d / "out").string(), d / "err"), 0)
        << slurp(d / "err");
    EXPECT_GE(nlohmann::json::parse(slurp(d / "out" / "summary.json"))["overlapping_pairs_fitted"].get<int>(), 10);
    // With the filter's 4 keypoints per block nothing fits, and stderr says why.
    ASSERT_EQ(run(kBin + "amm-sonar-motion " + kXtf + " --out " + (d / "few").string() +
                      " --set sonar_motion.max_keypoints_per_block=4",
                  d / "err4"),
              0);
    const std::string err = slurp(d / "err4");
    EXPECT_NE(err.find("no overlapping pair fitted"), std::string::npos) << err;
    EXPECT_NE(err.find("min_inliers = 3"), std::string::npos) << err;
    EXPECT_NE(err.find("max_keypoints_per_block = 4"), std::string::npos) << err;
    fs::remove_all(d);
}

TEST(SonarAppsE2E, SonarMotionRevisitOnASimulatedCircle)
{
    std::vector<uint8_t> xtf;
    ASSERT_NO_FATAL_FAILURE(requireXtf(xtf));
    // amm-simulate's rawlog (DVL velocity actions + side-scan blocks) with
    // ground_truth.tum beside it selects the revisit mode by itself.
    const auto d = scratch("revisit");
    const auto sim = d / "sim";
    ASSERT_EQ(run(kBin + "amm-simulate " + std::string(AMM_SOURCE_DIR) + "/ini/sonar_circle.ini --out " +
                      sim.string() + " --set simulation.steps=75",
                  d / "err"),
              0)
        << slurp(d / "err");
    const auto out = d / "out";
    ASSERT_EQ(run(kBin + "amm-sonar-motion " + (sim / "simulation.rawlog").string() + " --out " + out.string(),
                  d / "err"),
              0)
        << slurp(d / "err");
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(j["mode"], "revisit");
    EXPECT_EQ(j["seed"], 1);
    EXPECT_EQ(j["windows"], 15);
    EXPECT_GT(j["pairs_tried"].get<size_t>(), 0u);
    EXPECT_GT(j["pairs_fitted"].get<size_t>(), 0u);
    EXPECT_LT(j["sonar_error_m"]["median"].get<double>(), j["dvl_error_m"]["median"].get<double>());
    EXPECT_EQ(lines(slurp(out / "pairs.csv")), j["pairs_tried"].get<size_t>() + 1);
    EXPECT_EQ(lines(slurp(out / "windows.csv")), 16u);
    EXPECT_GT(fs::file_size(out / "revisit.png"), 1000u);
    EXPECT_NE(slurp(out / "config.ini").find("[sonar_revisit]"), std::string::npos);

    // No candidate pair: a counted warning, not a failure.
    const auto none = d / "none";
    ASSERT_EQ(run(kBin + "amm-sonar-motion " + (sim / "simulation.rawlog").string() + " --out " + none.string() +
                      " --set sonar_revisit.min_time_gap_s=1000",
                  d / "err"),
              0)
        << slurp(d / "err");
    const auto jn = nlohmann::json::parse(slurp(none / "summary.json"));
    EXPECT_EQ(jn["pairs_tried"], 0);
    EXPECT_EQ(jn["warnings"]["no_candidate_pairs"], 1);
    EXPECT_TRUE(jn["sonar_error_m"]["median"].is_null());

    // A side-scan rawlog without DVL actions in revisit mode: one clear line, exit 2, no output.
    const auto xr = d / "x.rawlog";
    ASSERT_EQ(run(kBin + "amm-xtf2rawlog " + kXtf + " " + xr.string(), d / "err"), 0) << slurp(d / "err");
    const auto bad = d / "bad";
    EXPECT_EQ(run(kBin + "amm-sonar-motion " + xr.string() + " --mode revisit --out " + bad.string(), d / "err"), 2);
    EXPECT_NE(slurp(d / "err").find("CActionVelocity"), std::string::npos) << slurp(d / "err");
    EXPECT_TRUE(!fs::exists(bad) || fs::is_empty(bad));
    // Unknown key of [sonar_revisit], unknown mode, missing truth file.
    EXPECT_EQ(run(kBin + "amm-sonar-motion " + (sim / "simulation.rawlog").string() + " --out " + bad.string() +
                      " --set sonar_revisit.window=3",
                  d / "err"),
              2);
    EXPECT_EQ(run(kBin + "amm-sonar-motion " + xr.string() + " --mode sideways --out " + bad.string(), d / "err"), 2);
    EXPECT_EQ(run(kBin + "amm-sonar-motion " + (sim / "simulation.rawlog").string() + " --ground-truth " +
                      (d / "missing.tum").string() + " --out " + bad.string(),
                  d / "err"),
              2);
    EXPECT_TRUE(!fs::exists(bad) || fs::is_empty(bad));
    fs::remove_all(d);
}
