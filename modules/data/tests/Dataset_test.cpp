#include "amm/data/Dataset.h"

#include <gtest/gtest.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <variant>

#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"
#include "amm/motion/CActionVelocity.h"
#include "amm/motion/registerClasses.h"

namespace fs = std::filesystem;

namespace
{
/// Uncompressed rawlog bytes: `steps` × (velocity action, beacon ranges).
std::string rawlogBytes(int steps, float range = 10.0f, bool with_obs = true, bool with_motion = true)
{
    amm::motion::registerClasses();
    mrpt::io::CMemoryStream mem;
    auto ar = mrpt::serialization::archiveFrom(mem);
    for (int k = 1; k <= steps; ++k)
    {
        if (with_motion)
        {
            mrpt::obs::CActionCollection acts;
            auto a = amm::CActionVelocity::Create(3.0, 0.1, 1.0);
            a->timestamp = mrpt::Clock::fromDouble(k);
            acts.insertPtr(a);
            ar << acts;
        }
        mrpt::obs::CSensoryFrame sf;
        if (with_obs)
        {
            auto o = mrpt::obs::CObservationBeaconRanges::Create();
            o->timestamp = mrpt::Clock::fromDouble(k);
            o->stdError = 2.0f;
            mrpt::obs::CObservationBeaconRanges::TMeasurement m;
            m.beaconID = 7;
            m.sensedDistance = range;
            o->sensedData.push_back(m);
            sf.insert(o);
        }
        ar << sf;
    }
    return std::string(static_cast<const char*>(mem.getRawBufferData()), mem.getTotalBytesCount());
}

std::string writeTemp(const std::string& name, const std::string& bytes)
{
    const fs::path p = fs::temp_directory_path() / ("amm_dataset_test_" + name);
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
}

std::string errorOf(const std::string& path)
{
    try
    {
        amm::data::loadRawlog(path);
    }
    catch (const amm::InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Dataset, LoadsVelocityActionsAndBeaconRanges)
{
    const auto ds = amm::data::loadRawlog(writeTemp("ok.rawlog", rawlogBytes(5)));
    ASSERT_EQ(ds.steps.size(), 5u);
    ASSERT_TRUE(std::holds_alternative<amm::motion::VelocityControl>(ds.steps[2].u));
    const auto& u = std::get<amm::motion::VelocityControl>(ds.steps[2].u);
    EXPECT_EQ(u.v, 3.0);
    EXPECT_EQ(u.w, 0.1);
    EXPECT_EQ(u.dt, 1.0);
    EXPECT_STREQ(amm::data::motionInputName(ds.steps[2].u), "velocity");
    EXPECT_EQ(ds.steps[2].odometry_action, nullptr);
    ASSERT_EQ(ds.steps[2].ranges.size(), 1u);
    EXPECT_EQ(ds.steps[2].ranges[0].beacon_id, 7);
    EXPECT_EQ(ds.steps[2].range_std_m, 2.0);
    EXPECT_DOUBLE_EQ(ds.steps[4].t, 5.0);
}

TEST(Dataset, ReadsGzRawlogsWrittenByRawlogWriter)
{
    amm::motion::registerClasses();
    const fs::path p = fs::temp_directory_path() / "amm_dataset_test_gz.rawlog";
    {
        amm::io::RawlogWriter w(p.string());
        mrpt::obs::CActionCollection acts;
        acts.insertPtr(amm::CActionVelocity::Create(1.0, 0.0, 0.5));
        w.write(acts);
        mrpt::obs::CSensoryFrame sf;
        auto o = mrpt::obs::CObservationBeaconRanges::Create();
        o->sensedData.resize(1);
        o->sensedData[0].beaconID = 1;
        o->sensedData[0].sensedDistance = 4.0f;
        sf.insert(o);
        w.write(sf);
        w.close();
    }
    EXPECT_EQ(amm::data::loadRawlog(p.string()).steps.size(), 1u);
}

TEST(Dataset, TruncatedRawlogNamesRecordAndOffset)
{
    const std::string full = rawlogBytes(3);
    const std::string e = errorOf(writeTemp("trunc.rawlog", full.substr(0, full.size() - 7)));
    EXPECT_NE(e.find("record 5 at byte"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(Dataset, UnknownClassIsAnErrorNotASilentEnd)
{
    std::string bytes = rawlogBytes(3);
    const std::string name = "amm::CActionVelocity";
    const auto pos = bytes.find(name, bytes.size() / 2);
    ASSERT_NE(pos, std::string::npos);
    bytes.replace(pos, name.size(), "amm::CActionVelocitX");
    const std::string e = errorOf(writeTemp("unknown.rawlog", bytes));
    EXPECT_NE(e.find("unknown to this program"), std::string::npos) << e;
    EXPECT_NE(e.find("at byte"), std::string::npos) << e;
}

TEST(Dataset, GarbageAndEmptyFiles)
{
    EXPECT_NE(errorOf(writeTemp("empty.rawlog", "")).find("empty rawlog"), std::string::npos);
    EXPECT_NE(errorOf(writeTemp("garbage.rawlog", std::string(200, '\x5a'))).find("record 0 at byte 0"), std::string::npos);
    EXPECT_NE(errorOf("/nonexistent/file.rawlog").find("not found"), std::string::npos);
}

TEST(Dataset, NonFiniteValuesAreRejected)
{
    const std::string e = errorOf(writeTemp("nan.rawlog", rawlogBytes(2, std::nanf(""))));
    EXPECT_NE(e.find("range = nan"), std::string::npos) << e;
    EXPECT_NE(e.find("record 1"), std::string::npos) << e;
}

TEST(Dataset, NoObservationsOrNoMotionIsAnError)
{
    EXPECT_NE(errorOf(writeTemp("noobs.rawlog", rawlogBytes(3, 1.0f, false))).find("no usable observations"),
              std::string::npos);
    EXPECT_NE(errorOf(writeTemp("nomotion.rawlog", rawlogBytes(3, 1.0f, true, false))).find("no usable motion"),
              std::string::npos);
}

namespace
{
using amm::motion::OdometryControl;
using amm::motion::VelocityControl;

/// Rawlog bytes of odometry actions: `steps` × (CActionRobotMovement2D, beacon ranges).
std::string odometryRawlogBytes(int steps)
{
    mrpt::io::CMemoryStream mem;
    auto ar = mrpt::serialization::archiveFrom(mem);
    for (int k = 1; k <= steps; ++k)
    {
        mrpt::obs::CActionCollection acts;
        mrpt::obs::CActionRobotMovement2D a;
        a.computeFromOdometry(mrpt::poses::CPose2D(0.1 * k, 0.01, 0.05), mrpt::obs::CActionRobotMovement2D::TMotionModelOptions());
        a.timestamp = mrpt::Clock::fromDouble(k);
        acts.insert(a);
        ar << acts;
        mrpt::obs::CSensoryFrame sf;
        auto o = mrpt::obs::CObservationBeaconRanges::Create();
        o->timestamp = mrpt::Clock::fromDouble(k);
        mrpt::obs::CObservationBeaconRanges::TMeasurement m;
        m.beaconID = 2;
        m.sensedDistance = 5.0f;
        o->sensedData.push_back(m);
        sf.insert(o);
        ar << sf;
    }
    return std::string(static_cast<const char*>(mem.getRawBufferData()), mem.getTotalBytesCount());
}

amm::data::Dataset mixedDataset()
{
    amm::data::Dataset ds;
    ds.source = "mixed.rawlog";
    ds.steps.resize(4);
    ds.steps[1].u = VelocityControl{3.0, 0.1, 1.0};
    ds.steps[2].u = OdometryControl{0.2, 0.0, 0.1, 0.5};
    ds.steps[3].u = VelocityControl{2.0, -0.1, 2.0};
    return ds;
}

std::string controlError(const std::function<void()>& f)
{
    try
    {
        f();
    }
    catch (const amm::InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Dataset, LoadsOdometryActions)
{
    const auto ds = amm::data::loadRawlog(writeTemp("odo.rawlog", odometryRawlogBytes(4)));
    ASSERT_EQ(ds.steps.size(), 4u);
    for (size_t k = 0; k < 4; ++k)
    {
        const auto& s = ds.steps[k];
        ASSERT_TRUE(std::holds_alternative<OdometryControl>(s.u)) << amm::data::motionInputName(s.u);
        const auto& u = std::get<OdometryControl>(s.u);
        EXPECT_NEAR(u.dx, 0.1 * (k + 1), 1e-12);
        EXPECT_NEAR(u.dy, 0.01, 1e-12);
        EXPECT_NEAR(u.dyaw, 0.05, 1e-12);
        EXPECT_EQ(u.dt, 1.0);
        ASSERT_NE(s.odometry_action, nullptr);  // kept with the noise model it was recorded with
        EXPECT_NEAR(s.odometry_action->rawOdometryIncrementReading.x(), u.dx, 1e-12);
        EXPECT_STREQ(amm::data::motionInputName(s.u), "odometry");
        ASSERT_EQ(s.ranges.size(), 1u);
        EXPECT_EQ(s.ranges[0].beacon_id, 2);
    }
    EXPECT_EQ(amm::data::odometryControls(ds).size(), 4u);
    EXPECT_TRUE(amm::data::velocityControls(ds).empty());
}

TEST(Dataset, OdometryObservationsBecomeIncrements)
{
    // Observations-only rawlog: absolute odometry readings; each step's
    // control is the increment from the previous reading in its frame, over
    // the time between them. Ranges before the second reading form a step
    // without motion input.
    mrpt::io::CMemoryStream mem;
    auto ar = mrpt::serialization::archiveFrom(mem);
    auto odo = [&](double t, double x, double y, double phi) {
        auto o = mrpt::obs::CObservationOdometry::Create();
        o->timestamp = mrpt::Clock::fromDouble(t);
        o->odometry = mrpt::poses::CPose2D(x, y, phi);
        ar << *o;
    };
    auto ranges = [&](double t) {
        auto o = mrpt::obs::CObservationBeaconRanges::Create();
        o->timestamp = mrpt::Clock::fromDouble(t);
        o->sensedData.resize(1);
        o->sensedData[0].beaconID = 1;
        o->sensedData[0].sensedDistance = 3.0f;
        ar << *o;
    };
    odo(1.0, 1.0, 2.0, 0.5);
    ranges(1.0);
    odo(2.0, 1.0 + std::cos(0.5), 2.0 + std::sin(0.5), 0.6);  // 1 m ahead, +0.1 rad
    ranges(2.0);
    odo(3.5, 1.0 + std::cos(0.5) - 0.2 * std::sin(0.6), 2.0 + std::sin(0.5) + 0.2 * std::cos(0.6), 0.4);
    ranges(3.5);
    const auto ds = amm::data::loadRawlog(
        writeTemp("odo_obs.rawlog", std::string(static_cast<const char*>(mem.getRawBufferData()), mem.getTotalBytesCount())));
    ASSERT_EQ(ds.steps.size(), 3u);
    EXPECT_TRUE(std::holds_alternative<std::monostate>(ds.steps[0].u));
    EXPECT_STREQ(amm::data::motionInputName(ds.steps[0].u), "none");
    EXPECT_EQ(ds.steps[0].ranges.size(), 1u);
    const auto& a = std::get<OdometryControl>(ds.steps[1].u);
    EXPECT_NEAR(a.dx, 1.0, 1e-9);
    EXPECT_NEAR(a.dy, 0.0, 1e-9);
    EXPECT_NEAR(a.dyaw, 0.1, 1e-9);
    EXPECT_NEAR(a.dt, 1.0, 1e-6);
    const auto& b = std::get<OdometryControl>(ds.steps[2].u);
    EXPECT_NEAR(b.dx, 0.0, 1e-9);
    EXPECT_NEAR(b.dy, 0.2, 1e-9);  // sideways in the frame of the previous reading
    EXPECT_NEAR(b.dyaw, -0.2, 1e-9);
    EXPECT_NEAR(b.dt, 1.5, 1e-6);
    EXPECT_EQ(ds.steps[2].ranges.size(), 1u);
    EXPECT_EQ(ds.steps[1].odometry_action, nullptr);
}

TEST(Dataset, ControlOfGivesTheStepsControlForItsModel)
{
    const auto ds = mixedDataset();
    const auto v = amm::data::controlOf<VelocityControl>(ds.steps[1], 1, ds.source);
    EXPECT_EQ(v.v, 3.0);
    EXPECT_EQ(v.w, 0.1);
    const auto o = amm::data::controlOf<OdometryControl>(ds.steps[2], 2, ds.source);
    EXPECT_EQ(o.dx, 0.2);
    EXPECT_EQ(o.dyaw, 0.1);
    EXPECT_EQ(o.dt, 0.5);
    // A step without motion input is "no motion" for either model.
    const auto v0 = amm::data::controlOf<VelocityControl>(ds.steps[0], 0, ds.source);
    EXPECT_EQ(v0.v, 0.0);
    EXPECT_EQ(v0.w, 0.0);
    EXPECT_GT(v0.dt, 0.0);
    const auto o0 = amm::data::controlOf<OdometryControl>(ds.steps[0], 0, ds.source);
    EXPECT_EQ(o0.dx, 0.0);
    EXPECT_EQ(o0.dy, 0.0);
    EXPECT_EQ(o0.dyaw, 0.0);
    // The controls of one kind, in order.
    const auto vs = amm::data::velocityControls(ds);
    ASSERT_EQ(vs.size(), 2u);
    EXPECT_EQ(vs[0].v, 3.0);
    EXPECT_EQ(vs[1].v, 2.0);
    const auto os = amm::data::odometryControls(ds);
    ASSERT_EQ(os.size(), 1u);
    EXPECT_EQ(os[0].dx, 0.2);
    EXPECT_STREQ(amm::data::motionInputName(ds.steps[0].u), "none");
    EXPECT_STREQ(amm::data::motionInputName(ds.steps[1].u), "velocity");
    EXPECT_STREQ(amm::data::motionInputName(ds.steps[2].u), "odometry");
}

TEST(Dataset, ControlOfRefusesTheOtherModelsStepNamingStepAndModel)
{
    const auto ds = mixedDataset();
    // A velocity step for the odometry model.
    const std::string e =
        controlError([&] { amm::data::controlOf<OdometryControl>(ds.steps[3], 3, ds.source); });
    EXPECT_EQ(e.find("mixed.rawlog: step 3: "), 0u) << e;
    EXPECT_NE(e.find("velocity motion input"), std::string::npos) << e;
    EXPECT_NE(e.find("model = velocity"), std::string::npos) << e;
    EXPECT_NE(e.find("odometry"), std::string::npos) << e;  // what the configuration has
    // An odometry step for the velocity model.
    const std::string f =
        controlError([&] { amm::data::controlOf<VelocityControl>(ds.steps[2], 2, ds.source); });
    EXPECT_EQ(f.find("mixed.rawlog: step 2: "), 0u) << f;
    EXPECT_NE(f.find("odometry motion input"), std::string::npos) << f;
    EXPECT_NE(f.find("model = odometry"), std::string::npos) << f;
    EXPECT_NE(f.find("velocity"), std::string::npos) << f;
}

namespace
{
/// Rawlog bytes: `steps` × (odometry action, one 5-ray laser scan); ray 2 of
/// record `bad_record` has range `bad`.
std::string laserRawlogBytes(int steps, size_t bad_record = 999, float bad = 0)
{
    mrpt::io::CMemoryStream mem;
    auto ar = mrpt::serialization::archiveFrom(mem);
    size_t record = 0;
    for (int k = 1; k <= steps; ++k)
    {
        mrpt::obs::CActionCollection acts;
        mrpt::obs::CActionRobotMovement2D odo;
        odo.computeFromOdometry(mrpt::poses::CPose2D(0.1, 0, 0.01), {});
        odo.timestamp = mrpt::Clock::fromDouble(k);
        acts.insert(odo);
        ar << acts;
        ++record;
        mrpt::obs::CSensoryFrame sf;
        auto scan = mrpt::obs::CObservation2DRangeScan::Create();
        scan->sensorLabel = "LASER";
        scan->timestamp = mrpt::Clock::fromDouble(k);
        scan->resizeScan(5);
        for (size_t i = 0; i < 5; ++i) scan->setScanRange(i, record == bad_record && i == 2 ? bad : 1.5f);
        for (size_t i = 0; i < 5; ++i) scan->setScanRangeValidity(i, true);
        sf.insert(scan);
        ar << sf;
        ++record;
    }
    return std::string(static_cast<const char*>(mem.getRawBufferData()), mem.getTotalBytesCount());
}
}  // namespace

TEST(Dataset, LaserScansAreKeptAsMrptObjectsWithTheirRecord)
{
    const auto ds = amm::data::loadRawlog(writeTemp("laser.rawlog", laserRawlogBytes(3)));
    ASSERT_EQ(ds.steps.size(), 3u);
    for (size_t k = 0; k < 3; ++k)
    {
        ASSERT_EQ(ds.steps[k].observations.size(), 1u);
        EXPECT_EQ(ds.steps[k].observations[0].record, 2 * k + 1);
        const auto* scan = dynamic_cast<const mrpt::obs::CObservation2DRangeScan*>(ds.steps[k].observations[0].obs.get());
        ASSERT_NE(scan, nullptr);
        EXPECT_EQ(scan->sensorLabel, "LASER");
        EXPECT_EQ(scan->getScanSize(), 5u);
    }
}

TEST(Dataset, BeaconRangesAreAlsoKeptAsMrptObjects)
{
    const auto ds = amm::data::loadRawlog(writeTemp("ranges_obj.rawlog", rawlogBytes(2)));
    ASSERT_EQ(ds.steps[0].observations.size(), 1u);
    EXPECT_NE(dynamic_cast<const mrpt::obs::CObservationBeaconRanges*>(ds.steps[0].observations[0].obs.get()), nullptr);
    EXPECT_EQ(ds.steps[0].ranges.size(), 1u);
}

TEST(Dataset, NanOrNegativeLaserRangesAreAnInputErrorNamingTheRecordAndRay)
{
    EXPECT_NE(errorOf(writeTemp("nanscan.rawlog", laserRawlogBytes(3, 3, NAN)))
                  .find("record 3: CObservation2DRangeScan 'LASER' ray 2: range = nan: must be finite and >= 0"),
              std::string::npos);
    EXPECT_NE(errorOf(writeTemp("negscan.rawlog", laserRawlogBytes(3, 5, -0.5f)))
                  .find("record 5: CObservation2DRangeScan 'LASER' ray 2: range = -0.5: must be finite and >= 0"),
              std::string::npos);
    EXPECT_NE(errorOf(writeTemp("infscan.rawlog", laserRawlogBytes(2, 1, INFINITY))).find("ray 2: range = inf"),
              std::string::npos);
}
