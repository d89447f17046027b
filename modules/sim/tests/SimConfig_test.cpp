#include "amm/sim/SimConfig.h"
#include "amm/sim/Simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ParseSimConfig.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/motion/MotionConfig.h"

using namespace amm;

namespace
{
double trueParam(const sim::SimConfig& c, const std::string& name)
{
    return motion::parameter(c.true_motion, motion::VelocityNoise::names(), name);
}

using sim::test::errorOf;
using sim::test::parse;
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
        EXPECT_EQ(trueParam(c, n), 0.05) << n;
    EXPECT_EQ(trueParam(c, "a_G1"), 1e-4);
    for (const char* n : {"a_Gv", "a_Gw", "b_V", "b_W", "b_G"}) EXPECT_EQ(trueParam(c, n), 0.0) << n;
    EXPECT_EQ(c.true_motion.a, sim::SimConfig::defaultTrueMotion().a);
    EXPECT_TRUE(c.changes.empty());
}

TEST(SimConfig, StepsZeroIsRejectedWithTheKey)
{
    EXPECT_EQ(errorOf("[simulation]\nsteps = 0\n"), "test.ini: [simulation] steps = 0: must be >= 1 and <= 100000000");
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

TEST(SimConfig, BearingKeysNeedTheRangeBearingSensor)
{
    EXPECT_NE(errorOf("[simulation]\nsensor = bearings\n").find("[simulation] sensor = bearings: must be one of: ranges, range_bearing"),
              std::string::npos);
    EXPECT_NE(errorOf("[simulation]\nbearing_std_deg = 3\n").find("[simulation] bearing_std_deg = 3: only used with sensor = range_bearing"),
              std::string::npos);
    EXPECT_NE(errorOf("[simulation]\nsensor = range_bearing\nbearing_std_deg = 0\n").find("bearing_std_deg = 0: must be > 0"),
              std::string::npos);
    const std::string no_sensor = errorOf("[changes]\nchange_1 = 60 bearing_std 3\n");
    EXPECT_NE(no_sensor.find("change_1 = 60 bearing_std 3: a bearing change needs [simulation] sensor = range_bearing"),
              std::string::npos)
        << no_sensor;
    EXPECT_NE(errorOf("[simulation]\nsensor = range_bearing\n[changes]\nchange_1 = 60 bearing_std -1\n").find("must be > 0"),
              std::string::npos);
    const auto c = parse("[simulation]\nsensor = range_bearing\nbearing_std_deg = 1.5\n[changes]\nchange_1 = 60 bearing_std 3\n");
    EXPECT_EQ(c.sensor, sim::SimConfig::Sensor::RangeBearing);
    EXPECT_EQ(c.bearing_std_deg, 1.5);
    ASSERT_EQ(c.changes.size(), 1u);
    EXPECT_EQ(c.changes[0].kind, sim::Change::Kind::BearingStd);
    EXPECT_EQ(c.changes[0].text(), "60 bearing_std 3");
    EXPECT_EQ(parse("").sensor, sim::SimConfig::Sensor::Ranges);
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
          std::string("[controls]\nprofile = sinusoidal\namp_v = 1\nperiod_w = 33\n"),
          std::string("[simulation]\nsensor = range_bearing\nbearing_std_deg = 0.7\n[changes]\nchange_1 = 9 bearing_std 2\n")})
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
        for (size_t i = 0; i < motion::VelocityNoise::names().all().size(); ++i)
            EXPECT_EQ(a.true_motion.value(i), b.true_motion.value(i));
        EXPECT_EQ(a.true_motion, b.true_motion);
        EXPECT_EQ(a.sensor, b.sensor);
        EXPECT_EQ(a.bearing_std_deg, b.bearing_std_deg);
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
    c.true_motion.setValue(*motion::VelocityNoise::names().indexOf("a_V1"), 0);
    EXPECT_THROW(c.validate(), InputError);
    c = sim::SimConfig{};
    c.true_motion.a[1][0] = -0.1;  // a_Wv
    try
    {
        c.validate();
        FAIL();
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("[true_motion] a_Wv = -0.1: must be >= 0"), std::string::npos) << e.what();
    }
}

TEST(SimConfig, TrueMotionIsAVelocityNoise)
{
    const auto c = parse("[true_motion]\na_Vv = 0.2\nb_W = -0.01\na_G1 = 2e-4\n");
    EXPECT_EQ(c.true_motion.a[motion::VelocityModel::V][0], 0.2);
    EXPECT_EQ(c.true_motion.b[motion::VelocityModel::W], -0.01);
    EXPECT_EQ(c.true_motion.variance(motion::VelocityModel::G, {3.0, 0.1}), 2e-4);
    EXPECT_EQ(trueParam(c, "a_Vw"), 0.05);  // the rest stays at the defaults
    // The velocity model's names only; the odometry model's are unknown keys.
    EXPECT_NE(errorOf("[true_motion]\na_Xt = 0.1\n").find("[true_motion] a_Xt = 0.1: unknown key"), std::string::npos)
        << errorOf("[true_motion]\na_Xt = 0.1\n");
    EXPECT_NE(errorOf("[true_motion]\na_W1 = 0\n").find("[true_motion] a_W1 = 0: must be > 0"), std::string::npos);
    EXPECT_NE(errorOf("[changes]\nchange_1 = 5 set a_Xt 0.1\n").find("unknown parameter 'a_Xt' (one of: a_Vv, a_Vw"),
              std::string::npos);
}

TEST(SimConfig, SectionsReadOnTheirOwn)
{
    // fromIni = readSimulation, [true_motion], readChanges, readControls; the
    // later parts check steps against what [simulation] said.
    auto ini = config::IniReader::fromText(
        "[simulation]\nsteps = 30\n[changes]\nchange_1 = 20 range_std 3\n"
        "[controls]\nprofile = piecewise\nsegments = 1 1 0  25 2 0.1\n", "parts.ini");
    sim::SimConfig c;
    c.readSimulation(ini);
    EXPECT_EQ(c.steps, 30);
    EXPECT_TRUE(c.changes.empty());
    EXPECT_EQ(c.controls.profile, sim::ControlProfile::Constant);
    c.readChanges(ini);
    ASSERT_EQ(c.changes.size(), 1u);
    EXPECT_EQ(c.changes[0].text(), "20 range_std 3");
    c.readControls(ini);
    EXPECT_EQ(c.controls.profile, sim::ControlProfile::Piecewise);
    ASSERT_EQ(c.controls.segments.size(), 2u);
    EXPECT_EQ(c.controls.at(25, 1.0).v, 2.0);
    EXPECT_EQ(c.controls.at(24, 0.5).w, 0.0);
    EXPECT_EQ(c.controls.at(24, 0.5).dt, 0.5);
    EXPECT_NO_THROW(ini.checkUnknown());
    EXPECT_NO_THROW(c.validate());

    // readChanges and readControls on their own use the steps already in the config.
    sim::SimConfig d;
    d.steps = 10;
    auto late = config::IniReader::fromText("[changes]\nchange_1 = 20 range_std 3\n", "late.ini");
    try
    {
        d.readChanges(late);
        FAIL() << "no error";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("late.ini: [changes] change_1 = 20 range_std 3"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("must be in [1, 10]"), std::string::npos) << e.what();
    }
    auto seg = config::IniReader::fromText("[controls]\nprofile = piecewise\nsegments = 1 1 0  12 2 0\n", "seg.ini");
    EXPECT_THROW(d.readControls(seg), InputError);
    // readChanges replaces the schedule (it does not append).
    d.steps = 400;
    auto two = config::IniReader::fromText("[changes]\nchange_2 = 9 range_std 3\nchange_1 = 9 set a_Vv 1\n", "two.ini");
    d.readChanges(two);
    d.readChanges(two);
    ASSERT_EQ(d.changes.size(), 2u);
    EXPECT_EQ(d.changes[0].key, "change_1");  // same step: by N
}

// validate() refuses non-finite values built in code (an infinite coefficient
// or bias, a `set` or `range_std` change to +inf, a NaN drift), which simulate()
// would otherwise turn into non-finite poses (found while porting the tests;
// fromIni cannot produce them: its number parser refuses non-finite values).
TEST(SimConfig, ValidateRejectsNonFiniteValuesBuiltInCode)
{
    const double inf = std::numeric_limits<double>::infinity();
    sim::SimConfig c;
    c.true_motion.a[0][0] = inf;  // a_Vv
    EXPECT_THROW(c.validate(), InputError) << "a_Vv = inf";
    // ... and simulate(), which validates, runs with it and moves to a non-finite pose.
    c.steps = 3;
    try
    {
        const auto r = sim::simulate(c, 1);
        EXPECT_TRUE(std::isfinite(r.truth.back().x)) << "simulate accepted a_Vv = inf: x_3 = " << r.truth.back().x;
    }
    catch (const InputError&)
    {
    }
    c = sim::SimConfig{};
    c.true_motion.b[1] = -inf;  // b_W
    EXPECT_THROW(c.validate(), InputError) << "b_W = -inf";
    c = sim::SimConfig{};
    c.changes.push_back({"change_1", 1, 5, sim::Change::Kind::Set, "a_Ww", inf, 0});
    EXPECT_THROW(c.validate(), InputError) << "change_1 = 5 set a_Ww inf";
    c = sim::SimConfig{};
    c.changes.push_back({"change_1", 1, 5, sim::Change::Kind::RangeStd, "", inf, 0});
    EXPECT_THROW(c.validate(), InputError) << "change_1 = 5 range_std inf";
    c = sim::SimConfig{};
    c.changes.push_back({"change_1", 1, 5, sim::Change::Kind::DriftAdditive, "", std::nan(""), 0});
    EXPECT_THROW(c.validate(), InputError) << "change_1 = 5 drift_additive nan 0";
}
