// MRPT text ground truth: the real files shipped with MRPT's datasets, and
// malformed input, which must end in InputError naming file and line.
#include "amm/io/MrptText.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

using namespace amm;
namespace fs = std::filesystem;

namespace
{
const std::string kDatasets = AMM_MRPT_DATASETS;
const std::string kConfigs = std::string(AMM_MRPT_DATASETS) + "/../config_files";

std::string errorOf(const std::function<void()>& f)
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

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const fs::path kTempDir = fs::temp_directory_path() / ("amm_mrpttext_test_" + std::to_string(::getpid()));
struct RemoveTempDir
{
    ~RemoveTempDir()
    {
        std::error_code ec;
        fs::remove_all(kTempDir, ec);
    }
} removeTempDirAtExit;

/// A file with `text` in a per-process temporary directory.
std::string writeTemp(const std::string& name, const std::string& text)
{
    const fs::path d = kTempDir;
    fs::create_directories(d);
    const fs::path p = d / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
}

#define REQUIRE_FILE(p) \
    ASSERT_TRUE(fs::is_regular_file(p)) << (p) << " missing: install mrpt-common (scripts/install-deps.sh)"
}  // namespace

TEST(MrptText, UwbGroundTruthIsStepXYPhiWithCrlf)
{
    const std::string p = kDatasets + "/uwb_ro-localization_demo_GT.txt";
    REQUIRE_FILE(p);
    io::PathForm form = io::PathForm::Tum;
    const auto gt = io::readGroundTruthPath(p, &form);
    EXPECT_EQ(form, io::PathForm::TimeXYPhi);
    ASSERT_EQ(gt.size(), 342u);
    EXPECT_EQ(gt[0].t, 0.0);
    EXPECT_EQ(gt[341].t, 341.0);
    EXPECT_DOUBLE_EQ(gt[1].x, 0.002535);
    EXPECT_DOUBLE_EQ(gt[1].y, -0.007280);
    EXPECT_DOUBLE_EQ(gt[1].yaw, 0.001317);
    EXPECT_DOUBLE_EQ(gt[341].x, 4.714952);
    EXPECT_DOUBLE_EQ(gt[341].yaw, 0.451180);
    // readMrptPath agrees.
    const auto same = io::readMrptPath(p);
    ASSERT_EQ(same.size(), gt.size());
    EXPECT_EQ(same[200].x, gt[200].x);
}

TEST(MrptText, KfSlamRobotPathIsRowIndexedXYZYawPitchRoll)
{
    const std::string p = kDatasets + "/kf-slam_demo_ground_truth_robot_path.txt";
    REQUIRE_FILE(p);
    io::PathForm form = io::PathForm::Tum;
    const auto gt = io::readGroundTruthPath(p, &form);  // '%' header lines and a blank line skipped
    EXPECT_EQ(form, io::PathForm::XYZYawPitchRoll);
    ASSERT_EQ(gt.size(), 250u);
    EXPECT_EQ(gt[0].t, 0.0);
    EXPECT_EQ(gt[249].t, 249.0);
    EXPECT_EQ(gt[0].x, 0.0);
    EXPECT_NEAR(gt[249].x, 8.4000009294592317, 1e-12);
    EXPECT_NEAR(gt[249].yaw, 1.1780974527252748, 1e-12);
}

TEST(MrptText, RoSlamBeaconsMatchTheShippedIni)
{
    const std::string p = kDatasets + "/RO-SLAM_demo_ground_truth.txt";
    REQUIRE_FILE(p);
    io::LandmarkForm form = io::LandmarkForm::XYZ;
    const io::BeaconMap map = io::readLandmarkMap(p, &form);
    EXPECT_EQ(form, io::LandmarkForm::BeaconMapText);
    ASSERT_EQ(map.beacons.size(), 15u);
    for (int i = 0; i < 15; ++i) EXPECT_EQ(map.beacons[i].id, i);
    EXPECT_DOUBLE_EQ(map.beacons[0].x, -0.456624);
    EXPECT_DOUBLE_EQ(map.beacons[0].y, 3.616688);
    EXPECT_EQ(map.beacons[0].z, 0.0);

    // The same 15 beacons as pf-localization's ro-localization-demo.ini.
    const std::string ini = kConfigs + "/pf-localization/ro-localization-demo.ini";
    REQUIRE_FILE(ini);
    config::IniReader r(ini);
    io::BeaconMap fromIni;
    fromIni.fromIni(r);
    ASSERT_EQ(fromIni.beacons.size(), map.beacons.size());
    for (const io::Beacon& b : fromIni.beacons)
    {
        const int k = map.indexOf(b.id);
        ASSERT_GE(k, 0) << b.id;
        EXPECT_NEAR(map.beacons[k].x, b.x, 1e-9) << b.id;
        EXPECT_NEAR(map.beacons[k].y, b.y, 1e-9) << b.id;
        EXPECT_NEAR(map.beacons[k].z, b.z, 1e-9) << b.id;
    }
}

TEST(MrptText, KfSlamLandmarksAreLandmarksMapText)
{
    const std::string p = kDatasets + "/kf-slam_demo_ground_truth.txt";
    REQUIRE_FILE(p);
    io::LandmarkForm form = io::LandmarkForm::XYZ;
    const io::BeaconMap map = io::readLandmarkMap(p, &form);
    EXPECT_EQ(form, io::LandmarkForm::LandmarksMapText);
    ASSERT_EQ(map.beacons.size(), 70u);
    EXPECT_EQ(map.beacons[0].id, 1);
    EXPECT_DOUBLE_EQ(map.beacons[0].x, 0.578229);
    EXPECT_DOUBLE_EQ(map.beacons[0].y, 7.694330);
    EXPECT_EQ(map.beacons[69].id, 70);
    EXPECT_DOUBLE_EQ(map.beacons[69].x, 3.363815);
}

TEST(MrptText, TumThroughGroundTruthPath)
{
    const std::vector<io::TimedPose2> poses = {{0.5, 1, 2, 0.3}, {1.5, 1.5, 2.5, -0.4}};
    const std::string p = writeTemp("traj.tum", io::formatTum(poses));
    io::PathForm form = io::PathForm::XYPhi;
    const auto back = io::readGroundTruthPath(p, &form);
    EXPECT_EQ(form, io::PathForm::Tum);
    ASSERT_EQ(back.size(), 2u);
    EXPECT_NEAR(back[1].yaw, -0.4, 1e-8);
    // An MRPT-only reader refuses TUM, and says what to use.
    EXPECT_TRUE(contains(errorOf([&] { io::readMrptPath(p); }), "readGroundTruthPath"))
        << errorOf([&] { io::readMrptPath(p); });
    // A TUM error says which layout the file was read as.
    const std::string bad = writeTemp("bad.tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 nan 1\n");
    const std::string e = errorOf([&] { io::readGroundTruthPath(bad); });
    EXPECT_TRUE(contains(e, bad + ": line 2")) << e;
    EXPECT_TRUE(contains(e, "TUM")) << e;
}

TEST(MrptText, OtherPathLayouts)
{
    io::PathForm form = io::PathForm::Tum;
    auto a = io::readGroundTruthPath(writeTemp("xyphi.txt", "# x y phi\n0 0 0\n0.1 0 0.05\n"), &form);
    EXPECT_EQ(form, io::PathForm::XYPhi);
    ASSERT_EQ(a.size(), 2u);
    EXPECT_EQ(a[1].t, 1.0);
    EXPECT_EQ(a[1].yaw, 0.05);
    auto b = io::readGroundTruthPath(
        writeTemp("t3d.txt", "% t x y z yaw pitch roll\n10.25 1 2 0 0.7 0 0\n10.5 1 2 0 0.8 0 0\n"), &form);
    EXPECT_EQ(form, io::PathForm::TimeXYZYawPitchRoll);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(b[0].t, 10.25);
    EXPECT_EQ(b[1].yaw, 0.8);
}

TEST(MrptText, MalformedPathsNameFileLineAndLayout)
{
    // Truncated line.
    const std::string trunc = writeTemp("trunc.txt", "0 0 0 0\n1 0.1 0\n");
    std::string e = errorOf([&] { io::readGroundTruthPath(trunc); });
    EXPECT_EQ(e, trunc + ": line 2: 3 fields, expected 4 as on line 1 (reading MRPT 'time x y phi' (4 columns))");
    // NaN.
    const std::string nan = writeTemp("nan.txt", "0 0 0 0\r\n1 nan 0 0\r\n");
    e = errorOf([&] { io::readGroundTruthPath(nan); });
    EXPECT_EQ(e, nan + ": line 2: field 2 = nan: expected a finite number (reading MRPT 'time x y phi' (4 columns))");
    // Junk and inf, also in ignored columns.
    EXPECT_TRUE(
        contains(errorOf([&] { io::readGroundTruthPath(writeTemp("junk.txt", "0 0 0 0 0 1x\n")); }), "field 6 = 1x"));
    EXPECT_TRUE(
        contains(errorOf([&] { io::readGroundTruthPath(writeTemp("inf.txt", "0 0 inf\n")); }), "field 3 = inf"));
    // Time going back.
    const std::string back = writeTemp("back.txt", "0 0 0 0\n2 0 0 0\n2 0 0 0\n");
    e = errorOf([&] { io::readGroundTruthPath(back); });
    EXPECT_TRUE(contains(e, back + ": line 3: field 1 = 2: not after 2 on line 2")) << e;
    // Empty file, and a file of comments only.
    const std::string empty = writeTemp("empty.txt", "");
    EXPECT_EQ(errorOf([&] { io::readGroundTruthPath(empty); }),
              empty + ": no data lines (empty, or only comments and blank lines): expected a ground-truth path");
    EXPECT_TRUE(contains(errorOf([&] { io::readMrptPath(writeTemp("comments.txt", "% only\n\n# comments\n")); }),
                         "no data lines"));
    // Unknown layout.
    const std::string five = writeTemp("five.txt", "1 2 3 4 5\n");
    e = errorOf([&] { io::readGroundTruthPath(five); });
    EXPECT_TRUE(contains(e, five + ": line 1: 5 columns: not a ground-truth path layout")) << e;
    // A binary file (a rawlog given by mistake).
    const std::string bin = writeTemp("bin.rawlog", std::string("0 0 0\n\x01\x02\0\x7f", 10));
    EXPECT_EQ(errorOf([&] { io::readGroundTruthPath(bin); }),
              bin + ": line 2: binary data (control character), not a text ground-truth path file");
    // Missing file.
    EXPECT_EQ(errorOf([&] { io::readGroundTruthPath("/nonexistent/gt.txt"); }),
              "/nonexistent/gt.txt: cannot open ground-truth path file");
}

TEST(MrptText, LandmarkLayoutsAndBadLandmarks)
{
    io::LandmarkForm form = io::LandmarkForm::XYZ;
    auto m = io::readLandmarkMap(writeTemp("idxyz.txt", "% ID x y z\n7 1 2 0.5\n3 -1 0 0\n"), &form);
    EXPECT_EQ(form, io::LandmarkForm::IdXYZ);
    ASSERT_EQ(m.beacons.size(), 2u);
    EXPECT_EQ(m.beacons[0].id, 7);
    EXPECT_EQ(m.beacons[0].z, 0.5);
    EXPECT_EQ(m.indexOf(3), 1);

    // x y z rows: only with an explicit first ID.
    const std::string xyz = writeTemp("xyz.txt", "1 2 3\n4 5 6\n");
    EXPECT_TRUE(contains(errorOf([&] { io::readLandmarkMap(xyz); }),
                         xyz + ": line 1: 3 columns (x y z) carry no landmark IDs"));
    m = io::readLandmarkMap(xyz, &form, 0);
    EXPECT_EQ(form, io::LandmarkForm::XYZ);
    ASSERT_EQ(m.beacons.size(), 2u);
    EXPECT_EQ(m.beacons[1].id, 1);
    EXPECT_EQ(m.beacons[1].x, 4.0);

    // Duplicate ID.
    const std::string dup = writeTemp("dup.txt", "1 0 0 0\n2 1 1 0\n1 2 2 0\n");
    EXPECT_EQ(
        errorOf([&] { io::readLandmarkMap(dup); }),
        dup + ": line 3: landmark ID 1 already on line 1: duplicate ID (reading landmarks 'ID x y z' (4 columns))");
    // Non-integer and negative IDs.
    EXPECT_TRUE(contains(errorOf([&] { io::readLandmarkMap(writeTemp("fid.txt", "1.5 0 0 0\n")); }),
                         "field 1 = 1.5: expected an integer landmark ID >= 0"));
    EXPECT_TRUE(
        contains(errorOf([&] { io::readLandmarkMap(writeTemp("nid.txt", "-1 0 0 0\n")); }), "INVALID_BEACON_ID"));
    // NaN coordinate, also in a covariance column of the CBeaconMap form.
    const std::string nan = writeTemp("lnan.txt", "1 0 nan 0\n");
    EXPECT_EQ(errorOf([&] { io::readLandmarkMap(nan); }),
              nan + ": line 1: field 3 = nan: expected a finite number (reading landmarks 'ID x y z' (4 columns))");
    EXPECT_TRUE(contains(errorOf([&] { io::readLandmarkMap(writeTemp("cnan.txt", "0 1 2 0 0 0 0 0 nan 0 0 0\n")); }),
                         "field 9 = nan"));
    // Truncated line.
    const std::string trunc = writeTemp("ltrunc.txt", "1 0 0 0\n2 1 1\n");
    EXPECT_EQ(errorOf([&] { io::readLandmarkMap(trunc); }),
              trunc + ": line 2: 3 fields, expected 4 as on line 1 (reading landmarks 'ID x y z' (4 columns))");
    // CLandmarksMap text with a type other than featBeacon.
    EXPECT_TRUE(contains(errorOf([&] { io::readLandmarkMap(writeTemp("type.txt", "1 2 0 4 0 0 1\n")); }),
                         "field 4 = 4: expected 5 (featBeacon"));
    // Empty, unknown layout, missing file.
    const std::string empty = writeTemp("lempty.txt", "\n\n");
    EXPECT_EQ(errorOf([&] { io::readLandmarkMap(empty); }),
              empty + ": no data lines (empty, or only comments and blank lines): expected a landmark map");
    EXPECT_TRUE(contains(errorOf([&] { io::readLandmarkMap(writeTemp("l5.txt", "1 2 3 4 5\n")); }),
                         "5 columns: not a landmark map layout"));
    EXPECT_EQ(errorOf([&] { io::readLandmarkMap("/nonexistent/lm.txt"); }),
              "/nonexistent/lm.txt: cannot open landmark map file");
}
