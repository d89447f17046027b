// The three-channel noise table shared by the velocity and odometry models:
// variances, canonical names and indices, parameters in use, INI checks.
#include "amm/motion/NoiseTable.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "amm/config/IniReader.h"
#include "amm/motion/MotionConfig.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

using namespace amm::motion;

namespace
{
std::string validationMessage(const NoiseTable& t, const NoiseNames& n)
{
    try
    {
        validateNoiseTable(t, n, "where", "motion");
    }
    catch (const amm::InputError& e)
    {
        return e.what();
    }
    return "(valid)";
}
}  // namespace

TEST(NoiseTable, VarianceIsRegressorDotCoefficients)
{
    NoiseTable t;
    t.a[0] = {0.5, 0.2, 0.05};
    t.a[2] = {0.0, 3.0, 0.01};
    EXPECT_DOUBLE_EQ(t.variance(0, Regressor{3.0, 0.1}), 9 * 0.5 + 0.01 * 0.2 + 0.05);
    EXPECT_DOUBLE_EQ(t.variance(0, Regressor{-3.0, -0.1}), 9 * 0.5 + 0.01 * 0.2 + 0.05);  // squares
    EXPECT_DOUBLE_EQ(t.variance(2, Regressor{7.0, 0.5}), 0.25 * 3.0 + 0.01);
    EXPECT_EQ(t.variance(1, Regressor{1, 1}), 0.0);
}

TEST(NoiseTable, ValuesByCanonicalIndex)
{
    NoiseTable t;
    for (size_t i = 0; i < 12; ++i) t.setValue(i, 1.0 + static_cast<double>(i));
    EXPECT_EQ(t.a[0][0], 1.0);
    EXPECT_EQ(t.a[0][2], 3.0);
    EXPECT_EQ(t.a[1][0], 4.0);
    EXPECT_EQ(t.a[2][2], 9.0);
    EXPECT_EQ(t.b[0], 10.0);
    EXPECT_EQ(t.b[2], 12.0);
    for (size_t i = 0; i < 12; ++i) EXPECT_EQ(t.value(i), 1.0 + static_cast<double>(i));
    EXPECT_THROW(t.value(12), std::out_of_range);
    EXPECT_THROW(t.setValue(12, 0.0), std::out_of_range);
    NoiseTable u = t;
    EXPECT_TRUE(u == t);
    u.learn[1] = false;
    EXPECT_TRUE(u != t);
    u = t;
    u.learn_bias = true;
    EXPECT_TRUE(u != t);
}

TEST(NoiseNames, CanonicalNamesOfBothModels)
{
    const NoiseNames& v = VelocityNoise::names();
    EXPECT_STREQ(v.model, "velocity");
    EXPECT_EQ(v.all(), (std::vector<std::string>{"a_Vv", "a_Vw", "a_V1", "a_Wv", "a_Ww", "a_W1", "a_Gv", "a_Gw",
                                                 "a_G1", "b_V", "b_W", "b_G"}));
    const NoiseNames& o = OdometryNoise::names();
    EXPECT_STREQ(o.model, "odometry");
    EXPECT_EQ(o.all(), (std::vector<std::string>{"a_Xt", "a_Xr", "a_X1", "a_Yt", "a_Yr", "a_Y1", "a_Pt", "a_Pr",
                                                 "a_P1", "b_X", "b_Y", "b_P"}));
    EXPECT_EQ(v.coefficientName(VelocityModel::W, 2), "a_W1");
    EXPECT_EQ(o.coefficientName(OdometryModel::P, 1), "a_Pr");
    EXPECT_EQ(o.biasName(OdometryModel::Y), "b_Y");
    EXPECT_STREQ(o.regressor[0], "d");
    EXPECT_STREQ(v.regressor[1], "w");
    // indexOf inverts all(); names of the other model are unknown.
    for (const NoiseNames* n : {&v, &o})
    {
        const auto all = n->all();
        for (size_t i = 0; i < all.size(); ++i)
        {
            ASSERT_TRUE(n->indexOf(all[i]).has_value()) << all[i];
            EXPECT_EQ(*n->indexOf(all[i]), i) << all[i];
        }
        EXPECT_FALSE(n->indexOf("").has_value());
        EXPECT_FALSE(n->indexOf("a_V").has_value());
    }
    EXPECT_FALSE(v.indexOf("a_Xt").has_value());
    EXPECT_FALSE(o.indexOf("b_G").has_value());
    EXPECT_EQ(parameter(VelocityNoise{}, v, "a_Vw"), 0.05);
    EXPECT_THROW(parameter(VelocityNoise{}, v, "a_Pr"), std::invalid_argument);
}

TEST(NoiseNames, NamesInUseFollowTheLearnFlagsAndLearnBias)
{
    const NoiseNames& v = VelocityNoise::names();
    NoiseTable t;  // every channel learned, no biases
    EXPECT_EQ(namesInUse(t, v).size(), 9u);
    t.learn = {{true, false, true}};
    EXPECT_EQ(namesInUse(t, v), (std::vector<std::string>{"a_Vv", "a_Vw", "a_V1", "a_Gv", "a_Gw", "a_G1"}));
    t.learn_bias = true;  // biases only of the learned channels
    EXPECT_EQ(namesInUse(t, v),
              (std::vector<std::string>{"a_Vv", "a_Vw", "a_V1", "a_Gv", "a_Gw", "a_G1", "b_V", "b_G"}));
    EXPECT_EQ(t.indicesInUse(), (std::vector<size_t>{0, 1, 2, 6, 7, 8, 9, 11}));
    t.learn = {{false, false, false}};
    EXPECT_TRUE(namesInUse(t, v).empty());
    // The models' defaults: velocity learns V and W, odometry all three.
    EXPECT_EQ(namesInUse(VelocityNoise{}, v).size(), 6u);
    OdometryNoise o;
    EXPECT_EQ(namesInUse(o, OdometryNoise::names()).size(), 9u);
    o.learn_bias = true;
    EXPECT_EQ(namesInUse(o, OdometryNoise::names()).back(), "b_P");
    EXPECT_EQ(namesInUse(o, OdometryNoise::names()).size(), 12u);
}

TEST(NoiseTable, ValidateNamesWhereSectionKeyAndValue)
{
    const NoiseNames& v = VelocityNoise::names();
    VelocityNoise t;
    EXPECT_EQ(validationMessage(t, v), "(valid)");
    t.a[VelocityModel::V][0] = -0.5;
    EXPECT_EQ(validationMessage(t, v), "where: [motion] a_Vv = -0.5: must be >= 0");
    t = VelocityNoise{};
    t.a[VelocityModel::G][2] = 0.0;  // constant terms keep every variance > 0
    EXPECT_EQ(validationMessage(t, v), "where: [motion] a_G1 = 0: must be > 0");
    t = VelocityNoise{};
    t.a[VelocityModel::W][1] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(validationMessage(t, v), "where: [motion] a_Ww = nan: must be a finite number");
    t = VelocityNoise{};
    t.b[VelocityModel::W] = -3.0;  // biases may be negative ...
    EXPECT_EQ(validationMessage(t, v), "(valid)");
    t.b[VelocityModel::W] = -std::numeric_limits<double>::infinity();  // ... but finite
    EXPECT_EQ(validationMessage(t, v), "where: [motion] b_W = -inf: must be a finite number");
    OdometryNoise o;
    o.a[OdometryModel::Y][1] = -1e-3;
    EXPECT_EQ(validationMessage(o, OdometryNoise::names()), "where: [motion] a_Yr = -0.001: must be >= 0");
}

TEST(NoiseTable, ReadAndWriteUnderTheModelsNames)
{
    OdometryNoise o;
    for (size_t i = 0; i < 12; ++i) o.setValue(i, 0.001 * static_cast<double>(i + 1));
    o.learn_bias = true;
    amm::config::IniWriter w;
    writeNoiseTable(w, "odo", OdometryNoise::names(), o);
    const std::string text = w.str();
    EXPECT_NE(text.find("a_Pr = 0.008"), std::string::npos) << text;
    EXPECT_NE(text.find("learn_bias = true"), std::string::npos) << text;
    auto ini = amm::config::IniReader::fromText(text, "mem.ini");
    ini.claimSection("odo");
    NoiseTable back;
    readNoiseTable(ini, "odo", OdometryNoise::names(), back);
    ini.checkUnknown();
    for (size_t i = 0; i < 12; ++i) EXPECT_EQ(back.value(i), o.value(i)) << i;
    EXPECT_TRUE(back.learn_bias);
    // A constant term of 0 in the file is refused with the file's name.
    auto bad = amm::config::IniReader::fromText("[odo]\na_X1 = 0\n", "bad.ini");
    try
    {
        readNoiseTable(bad, "odo", OdometryNoise::names(), back);
        FAIL() << "a_X1 = 0 accepted";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_STREQ(e.what(), "bad.ini: [odo] a_X1 = 0: must be > 0");
    }
}
