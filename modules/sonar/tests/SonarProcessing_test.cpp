#include "amm/sonar/SonarProcessing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "TestData.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sonar/XtfReader.h"

using amm::sonar::BlockResult;
using amm::sonar::ProcessingParams;
using amm::sonar::SideScanPing;

namespace
{
constexpr double kRange = 30.0, kAlt = 5.0, kSpeed = 1.0, kDt = 0.1;
constexpr int kN = 1024;

/// Ground range → sample index of a near-range-first row (inverse of the correction).
double sampleOf(double g, double h) { return std::sqrt(g * g + h * h) / (kRange / kN) - 0.5; }

/// A block of `n` pings, background noise, with Gaussian blobs at (ping, ground
/// range) on each side. Speed 1 m/s, 0.1 s between pings: 0.1 m per ping.
struct Blob
{
    bool port;
    double ping, g_m, amp;
};
std::vector<SideScanPing> syntheticBlock(int n, const std::vector<Blob>& blobs, unsigned seed = 7)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> noise(-20, 20);
    std::vector<SideScanPing> v(n);
    for (int r = 0; r < n; ++r)
    {
        auto& p = v[r];
        p.timestamp = mrpt::Clock::fromDouble(1000.0 + r * kDt);
        p.slant_range_m = kRange;
        p.altitude_m = kAlt;
        p.has_nav = true;
        p.speed_mps = kSpeed;
        p.port.resize(kN);
        p.stbd.resize(kN);
        for (int i = 0; i < kN; ++i)
        {
            const double s = (i + 0.5) * kRange / kN;
            const double g = s > kAlt ? std::sqrt(s * s - kAlt * kAlt) : 0.0;
            double vp = 1000 + noise(rng), vs = 1000 + noise(rng);
            for (const auto& b : blobs)
            {
                const double d2 = std::pow((r - b.ping) * kSpeed * kDt, 2) + std::pow(g - b.g_m, 2);
                const double a = b.amp * std::exp(-d2 / (2 * 0.35 * 0.35));
                (b.port ? vp : vs) += a;
            }
            p.port[i] = static_cast<uint16_t>(std::clamp(vp, 0.0, 65535.0));
            p.stbd[i] = static_cast<uint16_t>(std::clamp(vs, 0.0, 65535.0));
        }
    }
    return v;
}

ProcessingParams params()
{
    ProcessingParams p;
    p.column_gain_normalisation = false;  // flat synthetic background
    return p;
}
}  // namespace

TEST(SlantToGround, FollowsPythagorasAndDropsWaterColumn)
{
    std::vector<uint16_t> row(kN);
    for (int i = 0; i < kN; ++i) row[i] = static_cast<uint16_t>(i);
    const double res = 0.1;
    const auto g = amm::sonar::slantToGround(row, kRange, kAlt, res, 250);
    for (int j : {0, 10, 100, 249})
    {
        const double gj = (j + 0.5) * res;
        EXPECT_NEAR(g[j], sampleOf(gj, kAlt), 1e-3) << j;
    }
    // The first ground cell is at slant ≈ altitude: the water column (samples
    // 0 .. h/r_s ≈ 170) is gone.
    EXPECT_GT(g[0], 169.0);
    // Beyond the slant range: 0.
    const auto far = amm::sonar::slantToGround(row, kRange, kAlt, res, 400);
    EXPECT_EQ(far[399], 0.0f);
    EXPECT_GT(far[290], 0.0f);
}

TEST(AlongTrackMedian, RemovesOnePingLineKeepsFeatures)
{
    amm::sonar::GroundImage img;
    img.rows = 20;
    img.cols = 10;
    img.data.assign(200, 1.0f);
    for (int c = 0; c < 10; ++c) img.at(5, c) = 100.0f;             // electrical noise line
    for (int r = 10; r < 14; ++r) img.at(r, 3) = 50.0f;              // a 4-ping seabed feature
    amm::sonar::alongTrackMedian(img, 3);
    for (int c = 0; c < 10; ++c) EXPECT_EQ(img.at(5, c), 1.0f) << c;
    for (int r = 10; r < 14; ++r) EXPECT_EQ(img.at(r, 3), 50.0f) << r;
    EXPECT_EQ(img.at(9, 3), 1.0f);
}

TEST(AlongTrackOffsets, SpeedTimesDtOrConfiguredSpacing)
{
    auto v = syntheticBlock(4, {});
    v[2].has_nav = false;
    const auto x = amm::sonar::alongTrackOffsets(v, 0, 4, 0.5);
    ASSERT_EQ(x.size(), 4u);
    EXPECT_NEAR(x[0], 0.0, 1e-12);
    EXPECT_NEAR(x[1], 0.1, 1e-6);
    EXPECT_NEAR(x[2], 0.6, 1e-6);  // no navigation: 0.5 m
    EXPECT_NEAR(x[3], 0.7, 1e-6);
}

TEST(AcrossTrack, PortPositiveStarboardNegative)
{
    const int P = 100;
    EXPECT_NEAR(amm::sonar::acrossTrack(0, P, 0.1), 9.95, 1e-12);     // far port
    EXPECT_NEAR(amm::sonar::acrossTrack(99, P, 0.1), 0.05, 1e-12);    // port, next to nadir
    EXPECT_NEAR(amm::sonar::acrossTrack(100, P, 0.1), -0.05, 1e-12);  // starboard, next to nadir
    EXPECT_NEAR(amm::sonar::acrossTrack(199, P, 0.1), -9.95, 1e-12);  // far starboard
}

TEST(ProcessBlock, LandmarksLandOnTheBlobs)
{
    // Starboard blob 10 m out at ping 32 (x = 3.2 m); port blob 6 m out at ping 20 (x = 2.0 m).
    const auto v = syntheticBlock(64, {{false, 32, 10.0, 3000}, {true, 20, 6.0, 3000}});
    const BlockResult b = amm::sonar::processBlock(v, 0, 64, params());
    ASSERT_TRUE(b.ok) << b.skip_reason;
    ASSERT_GE(b.landmarks.size(), 2u);
    EXPECT_LE(b.landmarks.size(), 4u);
    bool stbd = false, port = false;
    for (const auto& L : b.landmarks)
    {
        if (std::abs(L.x_m - 3.2) < 0.3 && std::abs(L.y_m + 10.0) < 0.3) stbd = true;
        if (std::abs(L.x_m - 2.0) < 0.3 && std::abs(L.y_m - 6.0) < 0.3) port = true;
    }
    std::string all;
    for (const auto& L : b.landmarks) all += "(" + std::to_string(L.x_m) + ", " + std::to_string(L.y_m) + ") ";
    EXPECT_TRUE(stbd && port) << all;
    // Strongest first, descriptors filled.
    for (size_t k = 1; k < b.landmarks.size(); ++k)
        EXPECT_GE(b.landmarks[k - 1].response, b.landmarks[k].response);
    double norm = 0;
    for (float d : b.landmarks[0].descriptor) norm += d * d;
    EXPECT_GT(norm, 0.0);
    EXPECT_EQ(b.ground.port_cols, static_cast<int>(std::floor(std::sqrt(kRange * kRange - kAlt * kAlt) / 0.1)));
}

TEST(ProcessBlock, CapKeepsStrongest)
{
    std::vector<Blob> blobs;
    for (int k = 0; k < 8; ++k) blobs.push_back({k % 2 == 0, 10.0 + 6 * k, 4.0 + 2.5 * k, 1500.0 + 300 * k});
    const auto v = syntheticBlock(64, blobs);
    auto p = params();
    p.max_keypoints_per_block = 1000;
    const auto all = amm::sonar::processBlock(v, 0, 64, p);
    ASSERT_TRUE(all.ok);
    ASSERT_GT(all.landmarks.size(), 4u);
    p.max_keypoints_per_block = 4;
    const auto capped = amm::sonar::processBlock(v, 0, 64, p);
    ASSERT_EQ(capped.landmarks.size(), 4u);
    EXPECT_EQ(capped.keypoints_detected, all.keypoints_detected);
    for (size_t i = 0; i < all.landmarks.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            EXPECT_GT(std::hypot(all.landmarks[i].row - all.landmarks[j].row, all.landmarks[i].col - all.landmarks[j].col), 1.0);
    for (size_t k = 0; k < 4; ++k) EXPECT_EQ(capped.landmarks[k].response, all.landmarks[k].response);
}

TEST(ProcessBlockBadInput, EmptyBlock)
{
    const auto b = amm::sonar::processBlock({}, 0, 0, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("empty_block"), 1u);
}

TEST(ProcessBlockBadInput, AllBlack)
{
    auto v = syntheticBlock(32, {});
    for (auto& p : v) std::fill(p.port.begin(), p.port.end(), 0), std::fill(p.stbd.begin(), p.stbd.end(), 0);
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("no_contrast"), 1u);
    EXPECT_NE(b.skip_reason.find("all-black or all-saturated"), std::string::npos) << b.skip_reason;
}

TEST(ProcessBlockBadInput, AllSaturated)
{
    auto v = syntheticBlock(32, {});
    for (auto& p : v)
        std::fill(p.port.begin(), p.port.end(), 65535), std::fill(p.stbd.begin(), p.stbd.end(), 65535);
    auto prm = params();
    prm.column_gain_normalisation = true;
    const auto b = amm::sonar::processBlock(v, 0, 32, prm);
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("no_contrast"), 1u);
}

TEST(ProcessBlockBadInput, NoKeypointsIsAWarningNotAFailure)
{
    auto v = syntheticBlock(32, {});
    for (size_t r = 0; r < v.size(); ++r)  // smooth along-track ramp, no blobs
        for (int i = 0; i < kN; ++i) v[r].port[i] = v[r].stbd[i] = static_cast<uint16_t>(1000 + 10 * r);
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    ASSERT_TRUE(b.ok) << b.skip_reason;
    EXPECT_TRUE(b.landmarks.empty());
    EXPECT_EQ(b.warning_counts.at("no_keypoints"), 1u);
}

TEST(ProcessBlockBadInput, AltitudeZeroEverywhere)
{
    auto v = syntheticBlock(32, {});
    for (auto& p : v) p.altitude_m = 0;
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("bad_altitude"), 1u);
    EXPECT_NE(b.skip_reason.find("no ping has an altitude in (0, slant range)"), std::string::npos);
}

TEST(ProcessBlockBadInput, AltitudeBeyondRange)
{
    auto v = syntheticBlock(32, {});
    for (auto& p : v) p.altitude_m = 31;
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("bad_altitude"), 1u);
}

TEST(ProcessBlockBadInput, OnePingWithoutAltitudeBorrowsNeighbour)
{
    auto v = syntheticBlock(32, {{false, 16, 8.0, 3000}});
    v[0].altitude_m = 0;  // like ping 0 of the Iver2 file
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    ASSERT_TRUE(b.ok) << b.skip_reason;
    EXPECT_EQ(b.warning_counts.at("altitude_substituted"), 1u);
    EXPECT_NE(b.warnings[0].find("used 5 m from ping 1"), std::string::npos) << b.warnings[0];
}

TEST(ProcessBlockBadInput, MismatchedPortStarboardLengths)
{
    auto v = syntheticBlock(32, {});
    v[7].stbd.resize(512);
    const auto b = amm::sonar::processBlock(v, 0, 32, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("mismatched_rows"), 1u);
    EXPECT_NE(b.skip_reason.find("ping 7: port has 1024 samples, starboard 512"), std::string::npos) << b.skip_reason;
}

TEST(ProcessBlockBadInput, TooFewPings)
{
    const auto v = syntheticBlock(4, {});
    const auto b = amm::sonar::processBlock(v, 0, 4, params());
    EXPECT_FALSE(b.ok);
    EXPECT_EQ(b.warning_counts.at("short_block"), 1u);
}

TEST(ProcessingParams, IniIsStrict)
{
    auto ini = amm::config::IniReader::fromText("[sonar_processing]\nmedian_kernel_pings = 5\nmax_keypoints_per_block = 7\n", "t.ini");
    ProcessingParams p;
    p.fromIni(ini);
    EXPECT_EQ(p.median_kernel_pings, 5);
    EXPECT_EQ(p.max_keypoints_per_block, 7);
    EXPECT_NO_THROW(ini.checkUnknown());

    auto typo = amm::config::IniReader::fromText("[sonar_processing]\nmedian_kernel = 5\n", "t.ini");
    ProcessingParams q;
    q.fromIni(typo);
    EXPECT_THROW(typo.checkUnknown(), amm::InputError);

    auto even = amm::config::IniReader::fromText("[sonar_processing]\nmedian_kernel_pings = 4\n", "t.ini");
    try
    {
        ProcessingParams r;
        r.fromIni(even);
        FAIL() << "even kernel accepted";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("t.ini: [sonar_processing] median_kernel_pings = 4: must be odd"),
                  std::string::npos)
            << e.what();
    }
    auto junk = amm::config::IniReader::fromText("[sonar_processing]\nground_resolution_m = 0.1abc\n", "t.ini");
    ProcessingParams s;
    EXPECT_THROW(s.fromIni(junk), amm::InputError);
}

TEST(ProcessingParams, IniRoundTrip)
{
    ProcessingParams p;
    p.sift_contrast_threshold = 0.123;
    p.column_gain_normalisation = false;
    amm::config::IniWriter w;
    p.toIni(w);
    auto ini = amm::config::IniReader::fromText(w.str(), "rt.ini");
    ProcessingParams q;
    q.fromIni(ini);
    EXPECT_NO_THROW(ini.checkUnknown());
    EXPECT_EQ(q.sift_contrast_threshold, 0.123);
    EXPECT_FALSE(q.column_gain_normalisation);
}

TEST(ProcessBlockRealFile, CapRespectedAndLandmarksInsideSwath)
{
    std::vector<uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(amm::test::readDataFile(amm::test::kIver2Xtf, bytes));
    const auto x = amm::sonar::parseXtf(bytes, amm::test::kIver2Xtf);
    const ProcessingParams p;
    size_t blocks = 0, withLandmarks = 0;
    for (size_t b0 = 0; b0 + 64 <= x.pings.size(); b0 += 64)
    {
        const auto b = amm::sonar::processBlock(x.pings, b0, b0 + 64, p);
        ASSERT_TRUE(b.ok) << b.skip_reason;
        ++blocks;
        EXPECT_LE(b.landmarks.size(), 4u);
        withLandmarks += b.landmarks.empty() ? 0 : 1;
        const double swath = b.ground.port_cols * b.ground.resolution_m;
        for (const auto& L : b.landmarks)
        {
            EXPECT_LE(std::abs(L.y_m), swath);
            EXPECT_GE(L.x_m, 0.0);
            EXPECT_LE(L.x_m, b.along_m.back() + 1e-9);
        }
        // Along-track extent from the navigation: 63 intervals of ~0.12 m.
        EXPECT_GT(b.along_m.back(), 5.0);
        EXPECT_LT(b.along_m.back(), 10.0);
    }
    EXPECT_EQ(blocks, 7u);
    EXPECT_GE(withLandmarks, 5u);
}
