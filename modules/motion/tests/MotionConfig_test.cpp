// [motion]: the velocity model's noise in its INI form, and MotionConfig's
// choice of model (`model = velocity | odometry`) with that model's keys.
#include "amm/motion/MotionConfig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "amm/config/IniReader.h"

using namespace amm::motion;

namespace
{
std::string what(const std::function<void()>& f)
{
    try
    {
        f();
    }
    catch (const amm::InputError& e)
    {
        return e.what();
    }
    return "(no InputError)";
}
}  // namespace

TEST(VelocityNoise, IniRoundTrip)
{
    VelocityNoise p;
    p.setValue(*VelocityNoise::names().indexOf("a_Wv"), 0.25);
    p.setValue(*VelocityNoise::names().indexOf("b_V"), -0.1);
    p.learn_bias = true;
    amm::config::IniWriter w;
    p.toIni(w);
    EXPECT_NE(w.str().find("learn_gamma = false"), std::string::npos) << w.str();
    auto ini = amm::config::IniReader::fromText(w.str(), "mem.ini");
    VelocityNoise q;
    q.fromIni(ini);
    ini.checkUnknown();
    for (size_t i = 0; i < VelocityNoise::names().all().size(); ++i) EXPECT_EQ(p.value(i), q.value(i));
    EXPECT_EQ(q.value(*VelocityNoise::names().indexOf("a_Wv")), 0.25);
    EXPECT_TRUE(q.learn_bias);
    EXPECT_FALSE(q.learnGamma());
    EXPECT_TRUE(q == p);
    // V and W coefficients and their biases: 6 + 2.
    EXPECT_EQ(namesInUse(q, VelocityNoise::names()).size(), 8u);
}

TEST(VelocityNoise, RejectsNegativeVarianceNamingFileAndKey)
{
    auto ini = amm::config::IniReader::fromText("[motion]\na_Vv = -0.5\n", "ini/thesis.ini");
    VelocityNoise p;
    try
    {
        p.fromIni(ini);
        FAIL() << "no error";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_STREQ(e.what(), "ini/thesis.ini: [motion] a_Vv = -0.5: must be >= 0");
    }
    auto ini2 = amm::config::IniReader::fromText("[motion]\na_G1 = 0\n", "x.ini");
    EXPECT_THROW(p.fromIni(ini2), amm::InputError);
    // The same checks for values set in code.
    VelocityNoise q;
    q.a[VelocityModel::V][0] = -0.5;
    EXPECT_EQ(what([&] { q.validate("thesis run"); }), "thesis run: [motion] a_Vv = -0.5: must be >= 0");
    EXPECT_NO_THROW(VelocityNoise{}.validate("defaults"));
}

TEST(VelocityNoise, LearnGammaComesFromTheIni)
{
    auto ini = amm::config::IniReader::fromText("[motion]\nlearn_gamma = true\na_G1 = 0.002\n", "g.ini");
    VelocityNoise p;
    p.fromIni(ini);
    ini.checkUnknown();
    EXPECT_TRUE(p.learnGamma());
    EXPECT_EQ(p.a[VelocityModel::G][2], 0.002);
    const auto n = namesInUse(p, VelocityNoise::names());
    ASSERT_EQ(n.size(), 9u);
    EXPECT_EQ(n[6], "a_Gv");
    EXPECT_EQ(n[8], "a_G1");
}

TEST(MotionConfig, DefaultIsTheVelocityModelWithTheThesisNoise)
{
    const MotionConfig c;
    EXPECT_TRUE(c.isVelocity());
    EXPECT_FALSE(c.isOdometry());
    EXPECT_STREQ(c.modelName(), "velocity");
    EXPECT_EQ(&c.names(), &VelocityNoise::names());
    EXPECT_TRUE(c.table() == VelocityNoise{});
    EXPECT_EQ(c.namesInUse(), (std::vector<std::string>{"a_Vv", "a_Vw", "a_V1", "a_Wv", "a_Ww", "a_W1"}));
    EXPECT_EQ(parameter(c.table(), c.names(), "a_G1"), 1e-4);
    EXPECT_THROW(parameter(c.table(), c.names(), "a_Xt"), std::invalid_argument);
}

TEST(MotionConfig, ModelSwitchStartsFromTheOtherModelsDefaults)
{
    // A velocity configuration with its own values, then model = odometry with
    // only one odometry key: the other eleven are OdometryNoise's defaults, not
    // the velocity values at the same indices.
    MotionConfig c;
    VelocityNoise v;
    v.a = {{{0.5, 0.4, 0.3}, {0.2, 0.1, 0.09}, {0.01, 0.02, 0.03}}};
    v.b = {0.1, 0.2, 0.3};
    c.noise = v;
    auto ini = amm::config::IniReader::fromText("[motion]\nmodel = odometry\na_Xt = 0.007\n", "odo.ini");
    c.fromIni(ini);
    ini.checkUnknown();
    ASSERT_TRUE(c.isOdometry());
    OdometryNoise expect;
    expect.a[OdometryModel::X][0] = 0.007;
    EXPECT_TRUE(std::get<OdometryNoise>(c.noise) == expect);
    EXPECT_EQ(&c.names(), &OdometryNoise::names());
    EXPECT_EQ(c.namesInUse().size(), 9u);

    // And back: model = velocity starts from the thesis defaults.
    auto back = amm::config::IniReader::fromText("[motion]\nmodel = velocity\n", "vel.ini");
    c.fromIni(back);
    ASSERT_TRUE(c.isVelocity());
    EXPECT_TRUE(std::get<VelocityNoise>(c.noise) == VelocityNoise{});

    // Without `model`, the current model is kept with its values.
    c.noise = v;
    auto keep = amm::config::IniReader::fromText("[motion]\na_Vv = 0.7\n", "vel.ini");
    c.fromIni(keep);
    ASSERT_TRUE(c.isVelocity());
    VelocityNoise v2 = v;
    v2.a[VelocityModel::V][0] = 0.7;
    EXPECT_TRUE(std::get<VelocityNoise>(c.noise) == v2);
}

TEST(MotionConfig, LearnGammaIsRefusedWithModelOdometryNamingFileSectionAndKey)
{
    auto ini = amm::config::IniReader::fromText("[motion]\nmodel = odometry\nlearn_gamma = true\n", "ini/odo.ini");
    MotionConfig c;
    const std::string m = what([&] { c.fromIni(ini); });
    EXPECT_EQ(m.rfind("ini/odo.ini: [motion] learn_gamma = true: ", 0), 0u) << m;
    EXPECT_NE(m.find("velocity-model key"), std::string::npos) << m;
    // In another section the message names that section.
    auto other = amm::config::IniReader::fromText("[motion_true]\nmodel = odometry\nlearn_gamma = false\n", "sim.ini");
    const std::string m2 = what([&] { c.fromIni(other, "motion_true"); });
    EXPECT_EQ(m2.rfind("sim.ini: [motion_true] learn_gamma = false: ", 0), 0u) << m2;
    // An unknown model lists the known ones.
    auto wheels = amm::config::IniReader::fromText("[motion]\nmodel = wheels\n", "w.ini");
    EXPECT_EQ(what([&] { c.fromIni(wheels); }), "w.ini: [motion] model = wheels: must be one of: velocity, odometry");
}

TEST(MotionConfig, ToIniFromIniRoundTripForBothModels)
{
    VelocityNoise v;
    v.a = {{{0.5, 0.4, 0.3}, {0.2, 0.1, 0.09}, {0.01, 0.02, 0.03}}};
    v.b = {0.1, -0.2, 0.3};
    v.setLearnGamma(true);
    v.learn_bias = true;
    OdometryNoise o;
    o.a = {{{0.004, 0.0009, 1e-4}, {0.0004, 0.0025, 4e-4}, {0.0016, 0.01, 2.5e-5}}};
    o.b = {0.01, -0.002, 1.0 / 3.0};
    for (const MotionNoise& n : {MotionNoise(v), MotionNoise(o)})
    {
        MotionConfig c;
        c.noise = n;
        amm::config::IniWriter w;
        c.toIni(w, "motion_true");
        auto ini = amm::config::IniReader::fromText(w.str(), "mem.ini");
        // Start from the other model: the file's `model` must switch it.
        MotionConfig d;
        if (c.isVelocity()) d.noise = OdometryNoise{};
        d.fromIni(ini, "motion_true");
        ini.checkUnknown();
        EXPECT_EQ(d.noise.index(), c.noise.index()) << c.modelName();
        EXPECT_TRUE(d.table() == c.table()) << c.modelName();
        for (size_t i = 0; i < 12; ++i) EXPECT_EQ(d.table().value(i), c.table().value(i)) << c.names().all()[i];
        EXPECT_EQ(d.namesInUse(), c.namesInUse());
        EXPECT_NO_THROW(d.validate("round trip"));
    }
}

TEST(MotionConfig, ValidateNamesTheModelsKey)
{
    MotionConfig c;
    OdometryNoise o;
    o.a[OdometryModel::P][2] = 0;  // a constant term must be > 0
    c.noise = o;
    EXPECT_EQ(what([&] { c.validate("calibrate"); }), "calibrate: [motion] a_P1 = 0: must be > 0");
    o = OdometryNoise{};
    o.b[OdometryModel::Y] = std::numeric_limits<double>::infinity();
    c.noise = o;
    EXPECT_EQ(what([&] { c.validate("calibrate", "motion_true"); }),
              "calibrate: [motion_true] b_Y = inf: must be a finite number");
}
