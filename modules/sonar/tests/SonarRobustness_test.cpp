// Regression found by fuzz/fuzz_rawlog.cpp: a side-scan block whose sample
// count is corrupt allocated gigabytes before reading; now it is a truncated
// record, reported at once. Determinism of the sonar chain across OpenCV's
// thread counts (OpenCV may thread SIFT and the filters).
#include <gtest/gtest.h>

#include <chrono>

#include "TestData.h"
#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"
#include "amm/sonar/SonarProcessing.h"
#include "amm/sonar/XtfReader.h"
#include "amm/sonar/registerClasses.h"

using namespace amm;

TEST(SonarRobustness, HugeSampleCountInSideScanBlockIsAnInputErrorAtOnce)
{
    sonar::registerClasses();
    const std::string path = std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/rawlog/sidescan-huge-sample-count.rawlog";
    std::vector<uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(test::readDataFile(path, bytes));  // a missing file is not the error expected below
    const auto t0 = std::chrono::steady_clock::now();
    try
    {
        io::readRawlog(path);
        FAIL() << "expected InputError";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("record"), std::string::npos) << e.what();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 2.0);
}

TEST(SonarRobustness, RealBlockGivesIdenticalKeypointsWithOneAndTwoOpenCvThreads)
{
    std::vector<uint8_t> bytes;
    ASSERT_NO_FATAL_FAILURE(test::readDataFile(test::kIver2Xtf, bytes));
    const auto x = sonar::parseXtf(bytes, test::kIver2Xtf);
    ASSERT_GE(x.pings.size(), 192u);
    const sonar::ProcessingParams p;
    std::vector<sonar::BlockResult> runs;
    for (const int threads : {1, 2, 1, 2})
    {
        sonar::setOpenCvThreads(threads);
        runs.push_back(sonar::processBlock(x.pings, 64, 192, p));
    }
    sonar::setOpenCvThreads(-1);  // OpenCV's default again
    const auto& ref = runs[0];
    ASSERT_TRUE(ref.ok) << ref.skip_reason;
    ASSERT_GT(ref.keypoints_detected, 0u);
    ASSERT_FALSE(ref.landmarks.empty());
    for (size_t r = 1; r < runs.size(); ++r)
    {
        SCOPED_TRACE("run " + std::to_string(r) + " (" + (r % 2 ? "2" : "1") + " threads)");
        const auto& b = runs[r];
        ASSERT_TRUE(b.ok);
        EXPECT_EQ(b.image, ref.image);  // 8-bit image after the median filter, byte for byte
        EXPECT_EQ(b.keypoints_detected, ref.keypoints_detected);
        ASSERT_EQ(b.landmarks.size(), ref.landmarks.size());
        for (size_t i = 0; i < b.landmarks.size(); ++i)
        {
            const auto &L = b.landmarks[i], &R = ref.landmarks[i];
            EXPECT_EQ(L.row, R.row) << i;
            EXPECT_EQ(L.col, R.col) << i;
            EXPECT_EQ(L.response, R.response) << i;
            EXPECT_EQ(L.size_px, R.size_px) << i;
            EXPECT_EQ(L.x_m, R.x_m) << i;
            EXPECT_EQ(L.y_m, R.y_m) << i;
            EXPECT_TRUE(L.descriptor == R.descriptor) << i;
        }
    }
    std::printf("block [64, 192): %zu keypoints detected, %zu landmarks, identical at 1 and 2 threads\n",
                ref.keypoints_detected, ref.landmarks.size());
}
