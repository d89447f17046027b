// The odometry motion model: exact inverse, proper density, sampler moments,
// and its [motion] INI form.
#include "amm/motion/OdometryModel.h"

#include <gtest/gtest.h>
#include <mrpt/random/RandomGenerators.h>

#include <cmath>

#include "amm/config/IniReader.h"

using namespace amm::motion;

namespace
{
MotionParams odoParams()
{
    MotionParams p = MotionParams::odometryDefaults();
    // Distinct values per channel and term, so a channel or term mix-up shows.
    p.a = {{{0.004, 0.0009, 1e-4}, {0.0004, 0.0025, 4e-4}, {0.0016, 0.01, 2.5e-5}}};
    return p;
}
}  // namespace

TEST(OdometryModel, InverseUndoesComposeInARotatedFrame)
{
    const Pose2 x{1.5, -2.0, 2.3};
    const Increment d{0.4, -0.15, 0.7};
    const Pose2 xn = OdometryModel::compose(x, d);
    // Moving 0.4 m forward at heading 2.3 rad goes mostly towards −x.
    EXPECT_LT(xn.x, x.x);
    const Increment back = OdometryModel::inverse(x, xn);
    EXPECT_NEAR(back.x, d.x, 1e-12);
    EXPECT_NEAR(back.y, d.y, 1e-12);
    EXPECT_NEAR(back.yaw, d.yaw, 1e-12);
    // Composition agrees with MRPT's own pose algebra convention x ⊕ δ.
    EXPECT_NEAR(xn.x, x.x + std::cos(x.yaw) * d.x - std::sin(x.yaw) * d.y, 1e-12);
    EXPECT_NEAR(xn.y, x.y + std::sin(x.yaw) * d.x + std::cos(x.yaw) * d.y, 1e-12);
}

TEST(OdometryModel, SampledIncrementHasTheModelsMomentsPerChannel)
{
    const MotionParams p = odoParams();
    const Control u = OdometryModel::control(0.3, 0.05, -0.2);
    const double d = OdometryModel::translation(u), r = OdometryModel::rotation(u);
    mrpt::random::CRandomGenerator rng(7);
    const Pose2 x{0.0, 0.0, 0.9};
    const int n = 200000;
    double m[3] = {0, 0, 0}, q[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i)
    {
        const Pose2 xn = OdometryModel::sample(x, u, p, rng);
        const Increment e = OdometryModel::errors(OdometryModel::inverse(x, xn), u, p);
        const double v[3] = {e.x, e.y, e.yaw};
        for (int k = 0; k < 3; ++k)
        {
            m[k] += v[k];
            q[k] += v[k] * v[k];
        }
    }
    for (int k = 0; k < 3; ++k)
    {
        const double s = p.variance(static_cast<Channel>(k), d, r);
        EXPECT_NEAR(m[k] / n, 0.0, 5.0 * std::sqrt(s / n)) << "channel " << k;
        EXPECT_NEAR(q[k] / n / s, 1.0, 0.02) << "channel " << k;
    }
}

TEST(OdometryModel, DensityIntegratesToOneOverThePose)
{
    const MotionParams p = odoParams();
    const Control u = OdometryModel::control(0.2, 0.0, 0.1);
    const Pose2 x{0.5, 0.5, -1.2};
    const double d = OdometryModel::translation(u), r = OdometryModel::rotation(u);
    const double sd[3] = {std::sqrt(p.variance(Channel::V, d, r)), std::sqrt(p.variance(Channel::W, d, r)),
                          std::sqrt(p.variance(Channel::G, d, r))};
    // Grid in world coordinates (x', y', θ') over ±6σ of the rotated ellipse.
    const Pose2 c = OdometryModel::compose(x, {u.odo_x, u.odo_y, u.odo_yaw});
    const double R = 6.0 * std::max(sd[0], sd[1]);
    const int n = 90, nt = 60;
    const double h = 2 * R / n, ht = 12 * sd[2] / nt;
    double sum = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < nt; ++k)
            {
                const Pose2 xn{c.x - R + (i + 0.5) * h, c.y - R + (j + 0.5) * h, c.yaw - 6 * sd[2] + (k + 0.5) * ht};
                sum += std::exp(OdometryModel::logDensity(x, xn, u, p));
            }
    EXPECT_NEAR(sum * h * h * ht, 1.0, 2e-3);
}

TEST(OdometryModel, PreparedDensityEqualsLogDensityAndPeaksAtTheOdometry)
{
    MotionParams p = odoParams();
    p.b = {0.01, -0.02, 0.003};
    const Control u = OdometryModel::control(0.25, -0.04, 0.3);
    const OdometryDensity f(u, p);
    mrpt::random::CRandomGenerator rng(3);
    for (int i = 0; i < 100; ++i)
    {
        const Pose2 x{rng.drawUniform(-5, 5), rng.drawUniform(-5, 5), rng.drawUniform(-M_PI, M_PI)};
        const Pose2 xn = OdometryModel::sample(x, u, p, rng);
        EXPECT_NEAR(f(x, xn), OdometryModel::logDensity(x, xn, u, p), 1e-9);
    }
    const Pose2 x{0, 0, 3.0};
    const Pose2 mode = OdometryModel::compose(x, {u.odo_x + p.b[0], u.odo_y + p.b[1], u.odo_yaw + p.b[2]});
    const double at = f(x, mode);
    for (const Pose2& off : {Pose2{0.01, 0, 0}, Pose2{0, 0.01, 0}, Pose2{0, 0, 0.01}})
        EXPECT_LT(f(x, {mode.x + off.x, mode.y + off.y, mode.yaw + off.yaw}), at);
    // Across the ±π seam the heading error is wrapped, not 2π.
    const Pose2 y{0, 0, M_PI - 0.05};
    const Control turn = OdometryModel::control(0.0, 0.0, 0.1);
    const Pose2 yn = OdometryModel::compose(y, {0, 0, 0.1});
    EXPECT_LT(yn.yaw, 0.0);
    EXPECT_NEAR(OdometryModel::errors(OdometryModel::inverse(y, yn), turn, MotionParams::odometryDefaults()).yaw, 0.0, 1e-12);
}

TEST(OdometryModel, IniRoundTripAndModelSpecificKeys)
{
    MotionParams p = odoParams();
    p.learn_bias = true;
    amm::config::IniWriter w;
    p.toIni(w, "motion");
    EXPECT_NE(w.str().find("a_Pr"), std::string::npos);
    EXPECT_EQ(w.str().find("learn_gamma"), std::string::npos);
    auto ini = amm::config::IniReader::fromText(w.str(), "mem.ini");
    MotionParams q;
    q.fromIni(ini, "motion");
    ini.checkUnknown();
    EXPECT_EQ(q.model, MotionModel::Odometry);
    for (size_t i = 0; i < 12; ++i) EXPECT_EQ(p.value(i), q.value(i)) << MotionParams::names(MotionModel::Odometry)[i];
    EXPECT_EQ(q.namesInUse().size(), 12u);
    EXPECT_DOUBLE_EQ(q.get("a_Yr"), 0.0025);

    // Velocity keys are unknown under model = odometry, and vice versa.
    auto bad = amm::config::IniReader::fromText("[motion]\nmodel = odometry\na_Vv = 0.1\n", "odo.ini");
    MotionParams r;
    r.fromIni(bad, "motion");
    EXPECT_THROW(bad.checkUnknown(), amm::InputError);
    auto bad2 = amm::config::IniReader::fromText("[motion]\nmodel = odometry\nlearn_gamma = true\n", "odo.ini");
    try
    {
        MotionParams s;
        s.fromIni(bad2, "motion");
        FAIL() << "learn_gamma accepted under model = odometry";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("learn_gamma"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("odo.ini"), std::string::npos);
    }
    auto bad3 = amm::config::IniReader::fromText("[motion]\nmodel = wheels\n", "odo.ini");
    MotionParams s;
    EXPECT_THROW(s.fromIni(bad3, "motion"), amm::InputError);
}
