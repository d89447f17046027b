// Conversion of the odometry model's noise to MRPT's parameterisations.
#include "amm/motion/MrptNoise.h"

#include <gtest/gtest.h>
#include <mrpt/random/RandomGenerators.h>

#include <cmath>

#include "amm/motion/OdometryModel.h"

using namespace amm::motion;
using Mrpt = mrpt::obs::CActionRobotMovement2D;
using Control = OdometryControl;

namespace
{
std::vector<Control> increments()
{
    std::vector<Control> us;
    for (int i = 0; i < 200; ++i)
    {
        const double d = 0.02 + 0.002 * (i % 50), r = 0.01 * ((i % 7) - 3);
        us.push_back({d * std::cos(r / 2), d * std::sin(r / 2), r});
    }
    return us;
}
}  // namespace

TEST(MrptNoise, ThrunAxisStdMatchesMrptsOwnSampler)
{
    MrptMotionOptions o;
    o.modelSelection = Mrpt::mmThrun;
    o.thrunModel.alfa1_rot_rot = 0.02f;
    o.thrunModel.alfa2_rot_trans = 0.01f;
    o.thrunModel.alfa3_trans_trans = 0.03f;
    o.thrunModel.alfa4_trans_rot = 0.002f;
    const Control u{0.3, 0.1, 0.2};
    Mrpt act;
    act.computeFromOdometry(mrpt::poses::CPose2D(u.dx, u.dy, u.dyaw), o);
    // MRPT's own sampler draws from MRPT's global generator: seeded for a fixed sample.
    mrpt::random::getRandomGenerator().randomize(42);
    const int n = 100000;
    double m[3] = {0, 0, 0}, q[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i)
    {
        mrpt::poses::CPose2D s;
        act.drawSingleSample(s);
        const double v[3] = {s.x(), s.y(), s.phi()};
        for (int k = 0; k < 3; ++k) m[k] += v[k], q[k] += v[k] * v[k];
    }
    const AxisStd a = axisStd(o, u);
    const double expect[3] = {a.x, a.y, a.yaw};
    for (int k = 0; k < 3; ++k)
    {
        const double sd = std::sqrt(q[k] / n - (m[k] / n) * (m[k] / n));
        EXPECT_NEAR(sd / expect[k], 1.0, 0.03) << "axis " << k;
    }
}

TEST(MrptNoise, ConstantNoiseFitsGaussianMinStdExactly)
{
    OdometryNoise p;
    constexpr double kDeg = amm::kDegToRad;
    p.a = {{{1e-12, 1e-12, 0.02 * 0.02}, {1e-12, 1e-12, 0.02 * 0.02}, {1e-12, 1e-12, (1.5 * kDeg) * (1.5 * kDeg)}}};
    const MrptFit fit = fitMrpt(p, increments(), Mrpt::mmGaussian);
    EXPECT_EQ(fit.options.modelSelection, Mrpt::mmGaussian);
    EXPECT_NEAR(fit.options.gaussianModel.minStdXY / 0.02, 1.0, 0.02);
    EXPECT_NEAR(fit.options.gaussianModel.minStdPHI / (1.5 * kDeg), 1.0, 0.02);
    EXPECT_LT(fit.rms_rel_error, 0.01);
    const std::string ini = mrptFitIni(fit, "mrpt_gaussian");
    EXPECT_NE(ini.find("[mrpt_gaussian]"), std::string::npos);
    EXPECT_NE(ini.find("minStdPHI"), std::string::npos);
}

TEST(MrptNoise, ThrunFitReproducesAThrunLikeModel)
{
    // Our model with variances of Thrun's form (cross terms aside): the fit
    // must find a close Thrun model, and report its error honestly.
    OdometryNoise p;
    p.a = {{{0.05 * 0.05, 1e-12, 1e-6}, {1e-12, 1e-12, 1e-6}, {0.03 * 0.03, 0.1 * 0.1, 1e-6}}};
    const MrptFit fit = fitMrpt(p, increments(), Mrpt::mmThrun);
    EXPECT_LT(fit.rms_rel_error, 0.25);
    EXPECT_GT(fit.rms_rel_error, 0.0);
    // Along-track std 5 % of d → alfa3_trans_trans ≈ 0.05.
    EXPECT_NEAR(fit.options.thrunModel.alfa3_trans_trans, 0.05, 0.01);
    // Only minStd* move in the [DummyOdometryParams] fit.
    const MrptFit dummy = fitMrptDummyOdometry(p, increments());
    const MrptMotionOptions def;
    EXPECT_EQ(dummy.options.gaussianModel.a1, def.gaussianModel.a1);
    EXPECT_EQ(dummy.options.gaussianModel.a4, def.gaussianModel.a4);
    EXPECT_NE(dummy.options.gaussianModel.minStdXY, def.gaussianModel.minStdXY);
}

TEST(MrptNoise, OurAxisStdIsTheSquareRootOfTheChannelVariances)
{
    OdometryNoise p;
    p.a = {{{0.004, 0.0009, 1e-4}, {0.0004, 0.0025, 4e-4}, {0.0016, 0.01, 2.5e-5}}};
    const Control u{0.3, -0.4, -0.2};  // d = 0.5, |Δφ| = 0.2
    const AxisStd a = axisStd(p, u);
    EXPECT_NEAR(a.x, std::sqrt(0.25 * 0.004 + 0.04 * 0.0009 + 1e-4), 1e-15);
    EXPECT_NEAR(a.y, std::sqrt(0.25 * 0.0004 + 0.04 * 0.0025 + 4e-4), 1e-15);
    EXPECT_NEAR(a.yaw, std::sqrt(0.25 * 0.0016 + 0.04 * 0.01 + 2.5e-5), 1e-15);
    EXPECT_THROW(fitMrpt(p, {}, Mrpt::mmGaussian), std::invalid_argument);
}
