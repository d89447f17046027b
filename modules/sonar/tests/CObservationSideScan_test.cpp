#include "amm/sonar/CObservationSideScan.h"

#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileInputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>

#include "amm/sonar/registerClasses.h"

namespace
{
const std::string kGolden =
    std::string(AMM_SOURCE_DIR) + "/modules/sonar/tests/golden/CObservationSideScan_v1.bin";

amm::sonar::SideScanPing makePing(double t, int seed, bool nav)
{
    amm::sonar::SideScanPing p;
    p.timestamp = mrpt::Clock::fromDouble(t);
    for (int i = 0; i < 7; ++i) p.port.push_back(static_cast<uint16_t>(seed * 100 + i));
    for (int i = 0; i < 5; ++i) p.stbd.push_back(static_cast<uint16_t>(65535 - seed * 10 - i));
    p.slant_range_m = 30.0 + 0.5 * seed;
    p.altitude_m = 11.5 - seed;
    p.has_nav = nav;
    if (nav)
    {
        p.lat_deg = 48.44545 + 1e-5 * seed;
        p.lon_deg = -68.827935 - 1e-5 * seed;
        p.heading_rad = 6.1817 - 0.01 * seed;
        p.speed_mps = 0.8797 + 0.01 * seed;
        p.depth_m = 14.03 + seed;
        p.pitch_rad = -0.3613;
        p.roll_rad = 0.068;
    }
    return p;
}

amm::CObservationSideScan goldenObject()
{
    amm::CObservationSideScan o;
    o.sensorLabel = "SIDESCAN";
    o.pings = {makePing(1378847588.0, 0, false), makePing(1378847588.13, 1, true),
               makePing(1378847588.26, 2, true)};
    o.updateTimestamp();
    o.sensorPose = mrpt::poses::CPose3D(0.1, -0.2, 0.3, 0.01, 0.02, 0.03);
    return o;
}

void expectSamePing(const amm::sonar::SideScanPing& a, const amm::sonar::SideScanPing& b)
{
    EXPECT_EQ(a.timestamp, b.timestamp);
    EXPECT_EQ(a.port, b.port);
    EXPECT_EQ(a.stbd, b.stbd);
    EXPECT_EQ(a.slant_range_m, b.slant_range_m);
    EXPECT_EQ(a.altitude_m, b.altitude_m);
    EXPECT_EQ(a.has_nav, b.has_nav);
    EXPECT_EQ(a.lat_deg, b.lat_deg);
    EXPECT_EQ(a.lon_deg, b.lon_deg);
    EXPECT_EQ(a.heading_rad, b.heading_rad);
    EXPECT_EQ(a.speed_mps, b.speed_mps);
    EXPECT_EQ(a.depth_m, b.depth_m);
    EXPECT_EQ(a.pitch_rad, b.pitch_rad);
    EXPECT_EQ(a.roll_rad, b.roll_rad);
}

void expectSame(const amm::CObservationSideScan& a, const amm::CObservationSideScan& b)
{
    EXPECT_EQ(a.sensorLabel, b.sensorLabel);
    EXPECT_EQ(a.timestamp, b.timestamp);
    EXPECT_EQ(a.sensorPose, b.sensorPose);
    ASSERT_EQ(a.pings.size(), b.pings.size());
    for (size_t i = 0; i < a.pings.size(); ++i) expectSamePing(a.pings[i], b.pings[i]);
}
}  // namespace

TEST(CObservationSideScan, RoundTrip)
{
    amm::sonar::registerClasses();
    const auto a = goldenObject();
    mrpt::io::CMemoryStream buf;
    auto ar = mrpt::serialization::archiveFrom(buf);
    ar << a;
    buf.Seek(0);
    auto b = std::dynamic_pointer_cast<amm::CObservationSideScan>(ar.ReadObject());
    ASSERT_TRUE(b);
    expectSame(a, *b);
}

TEST(CObservationSideScan, RoundTripEmptyBlock)
{
    amm::sonar::registerClasses();
    amm::CObservationSideScan a;
    mrpt::io::CMemoryStream buf;
    auto ar = mrpt::serialization::archiveFrom(buf);
    ar << a;
    buf.Seek(0);
    auto b = std::dynamic_pointer_cast<amm::CObservationSideScan>(ar.ReadObject());
    ASSERT_TRUE(b);
    EXPECT_TRUE(b->pings.empty());
}

TEST(CObservationSideScan, ReadsGoldenVersion1)
{
    amm::sonar::registerClasses();
    if (std::getenv("AMM_WRITE_GOLDEN"))
    {
        mrpt::io::CFileOutputStream f(kGolden);
        auto ar = mrpt::serialization::archiveFrom(f);
        ar << goldenObject();
    }
    mrpt::io::CFileInputStream f;
    ASSERT_TRUE(f.open(kGolden)) << kGolden;
    auto ar = mrpt::serialization::archiveFrom(f);
    auto b = std::dynamic_pointer_cast<amm::CObservationSideScan>(ar.ReadObject());
    ASSERT_TRUE(b);
    expectSame(goldenObject(), *b);
}

TEST(CObservationSideScan, SensorPoseAccessors)
{
    amm::CObservationSideScan o;
    o.setSensorPose(mrpt::poses::CPose3D(1, 2, 3, 0, 0, 0));
    mrpt::poses::CPose3D p;
    o.getSensorPose(p);
    EXPECT_EQ(p.x(), 1);
    EXPECT_EQ(p.z(), 3);
}

TEST(CObservationSideScan, DescriptionNamesTheBlock)
{
    std::ostringstream os;
    goldenObject().getDescriptionAsText(os);
    const std::string s = os.str();
    EXPECT_NE(s.find("Side-scan sonar block: 3 pings"), std::string::npos) << s;
    EXPECT_NE(s.find("port 7, starboard 5"), std::string::npos) << s;
    EXPECT_NE(s.find("pings with navigation: 2"), std::string::npos) << s;
}

// Stock rawlog-edit loads the shared library with -p and sees the objects.
TEST(CObservationSideScan, StockRawlogEditReadsIt)
{
    const std::string tool = "/usr/bin/rawlog-edit";
    if (!std::filesystem::exists(tool)) GTEST_SKIP() << tool << " not installed";
#ifdef AMM_SANITIZE_BUILD
    GTEST_SKIP() << "sanitizer build: the stock rawlog-edit cannot load an instrumented library";
#endif
    amm::sonar::registerClasses();
    const std::string path =
        (std::filesystem::temp_directory_path() / ("amm_sonar_" + std::to_string(::getpid()) + ".rawlog")).string();
    {
        mrpt::io::CFileGZOutputStream f(path);
        auto ar = mrpt::serialization::archiveFrom(f);
        for (int k = 0; k < 3; ++k)
        {
            mrpt::obs::CActionCollection acts;
            mrpt::obs::CSensoryFrame sf;
            auto o = std::make_shared<amm::CObservationSideScan>(goldenObject());
            sf.insert(o);
            ar << acts << sf;
        }
    }
    const std::string lib = std::string(AMM_BINARY_DIR) + "/lib/libamm_sonar.so";
    const std::string cmd = tool + " --info -i " + path + " -p " + lib + " 2>&1";
    std::string out;
    {
        std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
        ASSERT_TRUE(pipe);
        std::array<char, 4096> buf{};
        while (fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
    }
    std::filesystem::remove(path);
    // rawlog-edit --info prints no class names; it reports the object count, the
    // format and the observations per sensor label (checked against 2.5.8).
    // Without the library it stops at the first unknown class (it then reports 1
    // object, the leading empty action collection).
    EXPECT_NE(out.find("Overall number of objects         : 6"), std::string::npos) << out;
    EXPECT_NE(out.find("Actions/SensoryFrame format       : Yes"), std::string::npos) << out;
    EXPECT_NE(out.find("SIDESCAN /      3"), std::string::npos) << out;
    EXPECT_NE(out.find("Earliest timestamp                : 1378847588.000000"), std::string::npos) << out;
}
