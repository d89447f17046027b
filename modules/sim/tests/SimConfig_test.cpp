#include "amm/sim/SimConfig.h"

#include <gtest/gtest.h>

#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

using namespace amm;

namespace
{
sim::SimConfig parse(const std::string& text)
{
    auto ini = config::IniReader::fromText(text, "test.ini");
    sim::SimConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    return c;
}

/// The InputError message of parsing `text`, or "" if it parses.
std::string errorOf(const std::string& text)
{
    try
    {
        parse(text);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(SimConfig, DefaultsAreTheThesisWorld)
{
    const auto c = parse("");
    EXPECT_EQ(c.steps, 400);
    EXPECT_EQ(c.dt, 1.0);
    EXPECT_EQ(c.numLandmarks(), 4u);
    EXPECT_EQ(c.controls.profile, sim::ControlProfile::Constant);
    EXPECT_EQ(c.controls.v, 3.0);
    EXPECT_EQ(c.controls.w, 0.1);
    EXPECT_EQ(c.range_std, 2.0);
    EXPECT_EQ(c.initial_x, 200.0);
    EXPECT_EQ(c.initial_y, 170.0);
    EXPECT_EQ(c.seed, 1u);
    for (const char* n : {"a_Vv", "a_Vw", "a_V1", "a_Wv", "a_Ww", "a_W1"})
        EXPECT_EQ(c.true_motion.get(n), 0.05) << n;
    EXPECT_EQ(c.true_motion.get("a_G1"), 1e-4);
    EXPECT_TRUE(c.changes.empty());
}

TEST(SimConfig, StepsZeroIsRejectedWithTheKey)
{
    EXPECT_EQ(errorOf("[simulation]\nsteps = 0\n"), "test.ini: [simulation] steps = 0: must be >= 1");
    EXPECT_NE(errorOf("[simulation]\nsteps = 4x\n").find("[simulation] steps = 4x"), std::string::npos);
}

TEST(SimConfig, ParsesTheChangeGrammar)
{
    const auto c = parse(
        "[changes]\n"
        "change_2 = 100 range_std 5\n"
        "change_1 = 60 set a_Vv 0.5\n"
        "change_3 = 60 drift_additive 0.5 0.02\n"
        "change_4 = 80 drift_multiplicative 1.2 0.9  # comment\n");
    ASSERT_EQ(c.changes.size(), 4u);
    // Sorted by step, then N.
    EXPECT_EQ(c.changes[0].key, "change_1");
    EXPECT_EQ(c.changes[0].kind, sim::Change::Kind::Set);
    EXPECT_EQ(c.changes[0].param, "a_Vv");
    EXPECT_EQ(c.changes[0].a, 0.5);
    EXPECT_EQ(c.changes[1].key, "change_3");
    EXPECT_EQ(c.changes[1].kind, sim::Change::Kind::DriftAdditive);
    EXPECT_EQ(c.changes[1].b, 0.02);
    EXPECT_EQ(c.changes[2].kind, sim::Change::Kind::DriftMultiplicative);
    EXPECT_EQ(c.changes[2].step, 80);
    EXPECT_EQ(c.changes[3].kind, sim::Change::Kind::RangeStd);
    EXPECT_EQ(c.changes[3].text(), "100 range_std 5");
}

TEST(SimConfig, ChangeErrorsNameTheKey)
{
    struct Case
    {
        std::string value, expect;
    };
    const std::vector<Case> cases{
        {"60 set a_Vx 0.5", "unknown parameter 'a_Vx'"},
        {"60 set a_Vv -1", "a_Vv -1: must be >= 0"},
        {"60 set a_V1 0", "a_V1 0: must be > 0"},
        {"60 set a_Vv", "expected 'STEP set PARAM VALUE'"},
        {"60 set a_Vv abc", "'abc' is not a finite number"},
        {"0 range_std 5", "out of range: must be in [1, 400]"},
        {"401 range_std 5", "out of range"},
        {"x range_std 5", "is not an integer"},
        {"60 range_std 0", "must be > 0"},
        {"60 drift_additive 0.5", "expected 'STEP drift_additive A B'"},
        {"60 wobble 1", "unknown action 'wobble'"},
        {"60", "expected 'STEP set PARAM VALUE'"},
    };
    for (const auto& c : cases)
    {
        const std::string msg = errorOf("[changes]\nchange_7 = " + c.value + "\n");
        EXPECT_NE(msg.find("test.ini: [changes] change_7 = " + c.value), std::string::npos) << msg;
        EXPECT_NE(msg.find(c.expect), std::string::npos) << msg;
    }
    EXPECT_NE(errorOf("[changes]\nchnage_1 = 60 range_std 5\n").find("[changes] chnage_1 = 60 range_std 5: unknown key"),
              std::string::npos);
    EXPECT_NE(errorOf("[changes]\nchange_0 = 60 range_std 5\n").find("[changes] change_0"), std::string::npos);
    // STEP is checked against the configured number of steps.
    EXPECT_NE(errorOf("[simulation]\nsteps = 50\n[changes]\nchange_1 = 60 set a_Vv 1\n").find("must be in [1, 50]"),
              std::string::npos);
}

TEST(SimConfig, UnknownKeysAndProfilesAreRejected)
{
    EXPECT_NE(errorOf("[simulation]\nstesp = 3\n").find("[simulation] stesp = 3: unknown key"), std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = wiggly\n").find("must be one of: constant, piecewise, sinusoidal"),
              std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = constant\namp_v = 1\n").find("[controls] amp_v = 1: only used with profile = sinusoidal"),
              std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = piecewise\n").find("[controls] segments: missing"), std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = piecewise\nsegments = 2 1 0\n").find("first segment must start at STEP 1"),
              std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = piecewise\nsegments = 1 1 0  1 2 0\n").find("increasing"),
              std::string::npos);
    EXPECT_NE(errorOf("[controls]\nprofile = piecewise\nsegments = 1 1\n").find("triples"), std::string::npos);
    EXPECT_NE(errorOf("[simulation]\nlandmarks = 1 2 3\n").find("[simulation] landmarks = 1 2 3"), std::string::npos);
    EXPECT_NE(errorOf("[simulation]\ninitial_pose = uniform\ninitial_x = 3\n").find("[simulation] initial_x = 3: only used"),
              std::string::npos);
    EXPECT_NE(errorOf("[simulation]\ninitial_x = 500\n").find("[simulation] initial_x = 500: must be in [0, 400]"),
              std::string::npos);
}

TEST(SimConfig, ControlProfiles)
{
    const auto pw = parse("[controls]\nprofile = piecewise\nsegments = 1 0.5 0  10 3 0.2  20 1 -0.3\n");
    EXPECT_EQ(pw.controls.at(1, 1).v, 0.5);
    EXPECT_EQ(pw.controls.at(9, 1).v, 0.5);
    EXPECT_EQ(pw.controls.at(10, 1).v, 3.0);
    EXPECT_EQ(pw.controls.at(10, 1).w, 0.2);
    EXPECT_EQ(pw.controls.at(400, 1).w, -0.3);
    EXPECT_EQ(pw.controls.at(400, 2.5).dt, 2.5);

    const auto sn = parse("[controls]\nprofile = sinusoidal\nv = 2\namp_v = 1\nperiod_v = 40\nw = 0\namp_w = 0.3\nperiod_w = 20\n");
    EXPECT_NEAR(sn.controls.at(10, 1).v, 3.0, 1e-12);
    EXPECT_NEAR(sn.controls.at(30, 1).v, 1.0, 1e-12);
    EXPECT_NEAR(sn.controls.at(5, 1).w, 0.3, 1e-12);
    EXPECT_NEAR(sn.controls.at(40, 1).v, 2.0, 1e-12);
}

TEST(SimConfig, ToIniRoundTrips)
{
    for (const std::string& text :
         {std::string("[simulation]\nsteps = 77\ninitial_yaw_deg = 30\nrange_std = 1.5\n[true_motion]\na_Vv = 0.2\n"
                      "[changes]\nchange_1 = 10 set a_Ww 0.3\nchange_2 = 5 drift_multiplicative 1.2 0.9\n"),
          std::string("[simulation]\ninitial_pose = uniform\n[controls]\nprofile = piecewise\nsegments = 1 1 0 5 2 0.1\n"),
          std::string("[controls]\nprofile = sinusoidal\namp_v = 1\nperiod_w = 33\n")})
    {
        const auto a = parse(text);
        config::IniWriter w;
        a.toIni(w);
        const auto b = parse(w.str());
        config::IniWriter w2;
        b.toIni(w2);
        EXPECT_EQ(w.str(), w2.str());
        EXPECT_EQ(a.steps, b.steps);
        EXPECT_EQ(a.initial_yaw_deg, b.initial_yaw_deg);
        EXPECT_EQ(a.changes.size(), b.changes.size());
        EXPECT_EQ(a.controls.segments.size(), b.controls.segments.size());
        for (size_t i = 0; i < motion::MotionParams::names().size(); ++i)
            EXPECT_EQ(a.true_motion.value(i), b.true_motion.value(i));
    }
}

TEST(SimConfig, ShippedConfigsParse)
{
    for (const char* f : {"/ini/thesis.ini", "/ini/exciting_controls.ini"})
    {
        config::IniReader ini(std::string(AMM_SOURCE_DIR) + f);
        sim::SimConfig c;
        ASSERT_NO_THROW(c.fromIni(ini)) << f;
        // Other components' sections may follow ours in these files.
        EXPECT_GE(c.steps, 1) << f;
    }
}

TEST(SimConfig, ValidateChecksConfigsBuiltInCode)
{
    sim::SimConfig c;
    EXPECT_NO_THROW(c.validate());
    c.steps = 0;
    EXPECT_THROW(c.validate(), InputError);
    c = sim::SimConfig{};
    c.changes.push_back({"change_1", 1, 500, sim::Change::Kind::RangeStd, "", 3, 0});
    try
    {
        c.validate();
        FAIL();
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("[changes] change_1 = 500 range_std 3"), std::string::npos) << e.what();
    }
    c = sim::SimConfig{};
    c.true_motion.set("a_V1", 0);
    EXPECT_THROW(c.validate(), InputError);
}
