// Regression found by fuzz/fuzz_rawlog.cpp: a side-scan block whose sample
// count is corrupt allocated gigabytes before reading; now it is a truncated
// record, reported at once.
#include <gtest/gtest.h>

#include <chrono>

#include "amm/io/InputError.h"
#include "amm/io/Rawlog.h"
#include "amm/sonar/registerClasses.h"

using namespace amm;

TEST(SonarRobustness, HugeSampleCountInSideScanBlockIsAnInputErrorAtOnce)
{
    sonar::registerClasses();
    const auto t0 = std::chrono::steady_clock::now();
    try
    {
        io::readRawlog(std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/rawlog/sidescan-huge-sample-count.rawlog");
        FAIL() << "expected InputError";
    }
    catch (const io::InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("record"), std::string::npos) << e.what();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 2.0);
}
