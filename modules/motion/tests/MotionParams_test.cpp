#include "amm/motion/MotionParams.h"

#include <gtest/gtest.h>

#include "amm/config/IniReader.h"

using amm::motion::Channel;
using amm::motion::MotionParams;

TEST(MotionParams, VarianceIsRegressorDotCoefficients)
{
    MotionParams p;
    p.a[0] = {0.5, 0.2, 0.05};
    EXPECT_DOUBLE_EQ(p.variance(Channel::V, 3.0, 0.1), 9 * 0.5 + 0.01 * 0.2 + 0.05);
}

TEST(MotionParams, IniRoundTrip)
{
    MotionParams p;
    p.set("a_Wv", 0.25);
    p.set("b_V", -0.1);
    p.learn_bias = true;
    amm::config::IniWriter w;
    p.toIni(w, "motion");
    auto ini = amm::config::IniReader::fromText(w.str(), "mem.ini");
    MotionParams q;
    q.fromIni(ini, "motion");
    ini.checkUnknown();
    for (size_t i = 0; i < MotionParams::names().size(); ++i) EXPECT_EQ(p.value(i), q.value(i));
    EXPECT_TRUE(q.learn_bias);
    EXPECT_EQ(q.namesInUse().size(), 8u);
}

TEST(MotionParams, RejectsNegativeVarianceNamingFileAndKey)
{
    auto ini = amm::config::IniReader::fromText("[motion]\na_Vv = -0.5\n", "ini/thesis.ini");
    MotionParams p;
    try
    {
        p.fromIni(ini, "motion");
        FAIL() << "no error";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_STREQ(e.what(), "ini/thesis.ini: [motion] a_Vv = -0.5: must be >= 0");
    }
    auto ini2 = amm::config::IniReader::fromText("[motion]\na_G1 = 0\n", "x.ini");
    EXPECT_THROW(p.fromIni(ini2, "motion"), amm::InputError);
}
