#include "amm/sonar/XtfReader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "TestData.h"
#include "amm/config/InputError.h"

namespace
{
const std::string& kXtf = amm::test::kIver2Xtf;
constexpr size_t kXtfBytes = 2066304;

/// The bytes of the Iver2 file, or a fatal failure naming it (missing, or not
/// the file whose packet offsets the tests below use).
void fileBytes(std::vector<uint8_t>& b)
{
    ASSERT_NO_FATAL_FAILURE(amm::test::readDataFile(kXtf, b));
    ASSERT_EQ(b.size(), kXtfBytes) << kXtf << ": not the Iver2 file these tests index into";
}

std::string tempPath(const std::string& tag)
{
    return (std::filesystem::temp_directory_path() /
            ("amm_xtf_" + tag + "_" + std::to_string(::getpid()) + ".xtf"))
        .string();
}

void writeFile(const std::string& path, const std::vector<uint8_t>& b)
{
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// The message of the InputError that reading `path` raises ("" if none).
std::string errorOf(const std::string& path)
{
    try
    {
        amm::sonar::readXtf(path);
    }
    catch (const amm::InputError& e)
    {
        return e.what();
    }
    return "";
}

/// The Iver2 file as readXtf reads it (once), or a fatal failure naming it.
void realFile(const amm::sonar::XtfFile*& x)
{
    static std::optional<amm::sonar::XtfFile> parsed;
    if (!parsed)
    {
        std::vector<uint8_t> b;
        ASSERT_NO_FATAL_FAILURE(fileBytes(b));
        parsed = amm::sonar::readXtf(kXtf);
    }
    x = &*parsed;
}
}  // namespace

TEST(XtfReader, RealFileCounts)
{
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& x = *f;
    EXPECT_EQ(x.packets, 461u);
    EXPECT_EQ(x.skipped(), 0u);
    ASSERT_EQ(x.pings.size(), 461u);
    EXPECT_EQ(x.nav_units, 3);
    ASSERT_EQ(x.channels.size(), 2u);
    EXPECT_EQ(x.channels[0].type, 1);
    EXPECT_EQ(x.channels[1].type, 2);
    EXPECT_EQ(x.channels[0].bytes_per_sample, 2);
    EXPECT_EQ(x.channels[0].name, "PORT");
    EXPECT_EQ(x.channels[1].name, "STARBOARD");
    EXPECT_NEAR(x.channels[0].frequency_khz, 600.0, 1e-9);
    for (const auto& p : x.pings)
    {
        ASSERT_EQ(p.port.size(), 1024u);
        ASSERT_EQ(p.stbd.size(), 1024u);
        EXPECT_NEAR(p.slant_range_m, 29.9835, 1e-3);
    }
    EXPECT_EQ(x.pings_without_nav, 1u);
}

TEST(XtfReader, RealFileFirstPingHasNoNavigation)
{
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& p = f->pings.front();
    EXPECT_FALSE(p.has_nav);
    EXPECT_EQ(p.altitude_m, 0.0);
    // 2013-09-10 21:13:08.00 UTC
    EXPECT_NEAR(mrpt::Clock::toDouble(p.timestamp), 1378847588.00, 1e-6);
}

TEST(XtfReader, RealFileFirstNavigation)
{
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& p = f->pings[1];
    ASSERT_TRUE(p.has_nav);
    EXPECT_NEAR(p.lat_deg, 48.44545, 1e-9);
    EXPECT_NEAR(p.lon_deg, -68.827935, 1e-9);
    EXPECT_NEAR(p.heading_rad * 180 / M_PI, 354.18, 1e-3);
    EXPECT_NEAR(p.speed_mps, 1.7101368 * 1852.0 / 3600.0, 1e-6);
    EXPECT_NEAR(p.depth_m, 14.03, 1e-5);
    EXPECT_NEAR(p.altitude_m, 11.45, 1e-5);
    EXPECT_NEAR(p.pitch_rad * 180 / M_PI, -20.7, 1e-5);
    EXPECT_NEAR(p.roll_rad * 180 / M_PI, 3.9, 1e-5);
    EXPECT_NEAR(mrpt::Clock::toDouble(p.timestamp), 1378847588.13, 1e-6);
}

TEST(XtfReader, RealFileLastNavigation)
{
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& x = *f;
    const auto& p = x.pings.back();
    ASSERT_TRUE(p.has_nav);
    EXPECT_NEAR(p.lat_deg, 48.445863333333335, 1e-9);
    EXPECT_NEAR(p.lon_deg, -68.82833666666667, 1e-9);
    EXPECT_NEAR(p.heading_rad * 180 / M_PI, 336.7, 1e-3);
    EXPECT_NEAR(p.speed_mps, 2.2001760 * 1852.0 / 3600.0, 1e-6);
    EXPECT_NEAR(p.depth_m, 22.96, 1e-5);
    EXPECT_NEAR(p.altitude_m, 2.68, 1e-5);
    EXPECT_NEAR(p.pitch_rad * 180 / M_PI, 3.1, 1e-5);
    EXPECT_NEAR(p.roll_rad * 180 / M_PI, 0.1, 1e-5);
    // 21:14:00.23, about 52 s after the first ping
    EXPECT_NEAR(mrpt::Clock::toDouble(p.timestamp), 1378847640.23, 1e-6);
}

TEST(XtfReader, RealFileRowsAreNearRangeFirst)
{
    // Near nadir the Iver2 saturates (32767) on both sides; the far range is
    // weak. Port is stored far range first in the file and must come out reversed.
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& p = f->pings[1];
    EXPECT_EQ(p.port.front(), 32767);
    EXPECT_EQ(p.stbd.front(), 32767);
    EXPECT_EQ(p.port.back(), 92);  // first port sample in the file
    EXPECT_EQ(p.stbd.back(), 110);
    for (const auto& q : f->pings)
    {
        EXPECT_GE(q.port.front(), q.port.back());
        EXPECT_GE(q.stbd.front(), q.stbd.back());
    }
}

TEST(XtfReader, RealFileTimesIncrease)
{
    const amm::sonar::XtfFile* f = nullptr;
    ASSERT_NO_FATAL_FAILURE(realFile(f));
    const auto& x = *f;
    for (size_t i = 1; i < x.pings.size(); ++i)
        EXPECT_GT(x.pings[i].timestamp, x.pings[i - 1].timestamp) << i;
}

TEST(XtfReader, TruncatedFileNamesOffset)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    ASSERT_EQ(b.size(), 2066304u);
    b.resize(b.size() - 100);  // the last packet (at byte 2061824) is cut
    const std::string path = tempPath("trunc");
    writeFile(path, b);
    const std::string msg = errorOf(path);
    std::filesystem::remove(path);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("byte 2061824"), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

TEST(XtfReader, TruncatedHeaderNamesOffset)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    b.resize(500);
    const std::string path = tempPath("trunchdr");
    writeFile(path, b);
    const std::string msg = errorOf(path);
    std::filesystem::remove(path);
    EXPECT_NE(msg.find("byte 0: XTFFILEHEADER"), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

TEST(XtfReader, CorruptPacketMagicNamesOffset)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    const size_t off = 1024 + 10 * 4480;  // packet 10
    b[off] = 0xAD;
    b[off + 1] = 0xDE;
    const std::string path = tempPath("magic");
    writeFile(path, b);
    const std::string msg = errorOf(path);
    std::filesystem::remove(path);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("byte " + std::to_string(off)), std::string::npos) << msg;
    EXPECT_NE(msg.find("0xDEAD"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0xFACE"), std::string::npos) << msg;
}

TEST(XtfReader, CorruptFileFormatByte)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    b[0] = 0x7C;
    const std::string path = tempPath("format");
    writeFile(path, b);
    const std::string msg = errorOf(path);
    std::filesystem::remove(path);
    EXPECT_NE(msg.find("byte 0: FileFormat 0x7C is not XTF"), std::string::npos) << msg;
}

TEST(XtfReader, OversizedSampleCountNamesOffset)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    const size_t chan = 1024 + 256;  // first channel header of packet 0
    const uint32_t ns = 5000;
    std::memcpy(&b[chan + 42], &ns, 4);
    const auto x = [&] {
        try
        {
            amm::sonar::parseXtf(b, "mem.xtf");
        }
        catch (const amm::InputError& e)
        {
            return std::string(e.what());
        }
        return std::string();
    }();
    EXPECT_NE(x.find("mem.xtf: byte " + std::to_string(chan + 42) + ": NumSamples = 5000"), std::string::npos)
        << x;
}

TEST(XtfReader, SkipsAndCountsOtherPackets)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    b.resize(1024 + 3 * 4480);
    // Make packet 1 a notes packet (HeaderType 1): skipped and counted.
    b[1024 + 4480 + 2] = 1;
    const auto x = amm::sonar::parseXtf(b, "mem.xtf");
    EXPECT_EQ(x.packets, 3u);
    EXPECT_EQ(x.pings.size(), 2u);
    ASSERT_EQ(x.skipped_by_type.count(1), 1u);
    EXPECT_EQ(x.skipped_by_type.at(1), 1u);
    EXPECT_EQ(x.skipped(), 1u);
}

TEST(XtfReader, EightBitSamples)
{
    std::vector<uint8_t> b;
    ASSERT_NO_FATAL_FAILURE(fileBytes(b));
    b.resize(1024 + 4480);
    // Declare both channels 8-bit and rewrite packet 0's channels as 1024 bytes each.
    for (int c = 0; c < 2; ++c) b[256 + 128 * c + 6] = 1;
    std::vector<uint8_t> pkt(b.begin() + 1024, b.begin() + 1024 + 256);
    for (int c = 0; c < 2; ++c)
    {
        std::vector<uint8_t> ch(b.begin() + 1024 + 256 + c * 2112, b.begin() + 1024 + 256 + c * 2112 + 64);
        pkt.insert(pkt.end(), ch.begin(), ch.end());
        for (int i = 0; i < 1024; ++i) pkt.push_back(static_cast<uint8_t>(i % 256));
    }
    const uint32_t n = static_cast<uint32_t>(pkt.size());
    std::memcpy(&pkt[10], &n, 4);
    b.resize(1024);
    b.insert(b.end(), pkt.begin(), pkt.end());
    const auto x = amm::sonar::parseXtf(b, "mem.xtf");
    ASSERT_EQ(x.pings.size(), 1u);
    EXPECT_EQ(x.pings[0].stbd[5], 5);
    EXPECT_EQ(x.pings[0].port[0], 1023 % 256);  // reversed
}

TEST(XtfReader, MissingFile)
{
    const std::string msg = errorOf("/nonexistent/x.xtf");
    EXPECT_NE(msg.find("/nonexistent/x.xtf: cannot open"), std::string::npos) << msg;
}
