#include "amm/data/Dataset.h"

#include <gtest/gtest.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <filesystem>
#include <fstream>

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
    EXPECT_EQ(ds.steps[2].u.v, 3.0);
    EXPECT_EQ(ds.steps[2].u.w, 0.1);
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
