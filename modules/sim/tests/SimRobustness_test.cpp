// Regression found by fuzz/fuzz_ini.cpp: a world smaller than the default
// initial pose was accepted, and the effective config.ini written for such a
// run did not load again.
#include <gtest/gtest.h>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/SimConfig.h"

using namespace amm;

TEST(SimRobustness, WorldSmallerThanDefaultInitialPoseIsAnInputError)
{
    auto ini = config::IniReader(std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/ini/world-smaller-than-default-initial-pose.ini");
    sim::SimConfig c;
    try
    {
        c.fromIni(ini);
        FAIL() << "expected InputError";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("[simulation] world_size_x = 4: must be >= initial_x = 200"),
                  std::string::npos)
            << e.what();
    }
    // Given explicitly inside the small world, it loads.
    auto ok = config::IniReader::fromText("[simulation]\nworld_size_x = 4\ninitial_x = 2\n", "text");
    EXPECT_NO_THROW(c.fromIni(ok));
    EXPECT_EQ(c.initial_x, 2);
}

TEST(SimRobustness, StepsBeyondIntAreRefusedNotWrapped)
{
    // Found by fuzz_ini: steps = 4444444444444444 was narrowed to int before
    // its bound was checked, loaded as -598358244, and the config.ini written
    // from it did not load again.
    auto ini = config::IniReader(std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/ini/steps-overflowing-int-found-by-fuzzer.ini");
    sim::SimConfig c;
    try
    {
        c.fromIni(ini);
        FAIL() << "expected InputError, got steps = " << c.steps;
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("[simulation] steps = 4444444444444444"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("100000000"), std::string::npos) << e.what();
    }
}
