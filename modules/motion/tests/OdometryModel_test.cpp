// The odometry motion model: exact inverse, proper density, sampler moments,
// and its [motion] INI form.
#include "amm/motion/OdometryModel.h"

#include <gtest/gtest.h>
#include <mrpt/obs/CActionRobotMovement2D.h>

#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/core/Random.h"
#include "amm/motion/MotionConfig.h"

using namespace amm::motion;
using amm::Rng;
using amm::Stream;
using Control = OdometryControl;

namespace
{
constexpr double kPi = amm::kPi;

OdometryNoise odoParams()
{
    OdometryNoise p;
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
    const OdometryNoise p = odoParams();
    const Control u = Control{0.3, 0.05, -0.2};
    const Regressor r = OdometryModel::regressor(u);
    Rng rng = Rng::stream(7, Stream::Test);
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
        const double s = p.variance(k, r);
        EXPECT_NEAR(m[k] / n, 0.0, 5.0 * std::sqrt(s / n)) << "channel " << k;
        EXPECT_NEAR(q[k] / n / s, 1.0, 0.02) << "channel " << k;
    }
}

TEST(OdometryModel, DensityIntegratesToOneOverThePose)
{
    const OdometryNoise p = odoParams();
    const Control u = Control{0.2, 0.0, 0.1};
    const Pose2 x{0.5, 0.5, -1.2};
    const Regressor r = OdometryModel::regressor(u);
    const double sd[3] = {std::sqrt(p.variance(OdometryModel::X, r)), std::sqrt(p.variance(OdometryModel::Y, r)),
                          std::sqrt(p.variance(OdometryModel::P, r))};
    // Grid in world coordinates (x', y', θ') over ±6σ of the rotated ellipse.
    const Pose2 c = OdometryModel::compose(x, {u.dx, u.dy, u.dyaw});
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
    OdometryNoise p = odoParams();
    p.b = {0.01, -0.02, 0.003};
    const Control u = Control{0.25, -0.04, 0.3};
    const OdometryModel::Density f(u, p);
    Rng rng = Rng::stream(3, Stream::Test);
    for (int i = 0; i < 100; ++i)
    {
        const Pose2 x{rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi)};
        const Pose2 xn = OdometryModel::sample(x, u, p, rng);
        EXPECT_NEAR(f(x, xn), OdometryModel::logDensity(x, xn, u, p), 1e-9);
    }
    const Pose2 x{0, 0, 3.0};
    const Pose2 mode = OdometryModel::compose(x, {u.dx + p.b[0], u.dy + p.b[1], u.dyaw + p.b[2]});
    const double at = f(x, mode);
    for (const Pose2& off : {Pose2{0.01, 0, 0}, Pose2{0, 0.01, 0}, Pose2{0, 0, 0.01}})
        EXPECT_LT(f(x, {mode.x + off.x, mode.y + off.y, mode.yaw + off.yaw}), at);
    // Across the ±π seam the heading error is wrapped, not 2π.
    const Pose2 y{0, 0, kPi - 0.05};
    const Control turn = Control{0.0, 0.0, 0.1};
    const Pose2 yn = OdometryModel::compose(y, {0, 0, 0.1});
    EXPECT_LT(yn.yaw, 0.0);
    EXPECT_NEAR(OdometryModel::errors(OdometryModel::inverse(y, yn), turn, OdometryNoise{}).yaw, 0.0, 1e-12);
}

TEST(OdometryModel, DefaultsAreMrptsGaussianModelInVarianceForm)
{
    // OdometryNoise{} is MRPT's CActionRobotMovement2D mmGaussian default,
    // σ_xy = minStdXY + a1·d + a2·|Δφ|, σ_φ = minStdPHI + a3·d + a4·|Δφ|, with
    // each term squared (cross terms dropped); every channel is learned.
    const mrpt::obs::CActionRobotMovement2D::TMotionModelOptions o;
    const auto& g = o.gaussianModel;
    const OdometryNoise n;
    for (int c : {OdometryModel::X, OdometryModel::Y})
    {
        EXPECT_NEAR(n.a[c][0], g.a1 * g.a1, 1e-15) << c;
        EXPECT_NEAR(n.a[c][1], g.a2 * g.a2, 1e-12) << c;
        EXPECT_NEAR(n.a[c][2], g.minStdXY * g.minStdXY, 1e-15) << c;
    }
    EXPECT_NEAR(n.a[OdometryModel::P][0], g.a3 * g.a3, 1e-15);
    EXPECT_NEAR(n.a[OdometryModel::P][1], g.a4 * g.a4, 1e-15);
    EXPECT_NEAR(n.a[OdometryModel::P][2], g.minStdPHI * g.minStdPHI, 1e-15);
    for (bool l : n.learn) EXPECT_TRUE(l);
    for (double b : n.b) EXPECT_EQ(b, 0.0);
    // The regressor is (d, |Δφ|), whatever the signs of the increment.
    const Regressor r = OdometryModel::regressor({-0.3, 0.4, -0.2});
    EXPECT_DOUBLE_EQ(r.r1, 0.5);
    EXPECT_DOUBLE_EQ(r.r2, 0.2);
    const auto k = OdometryModel::proposalInflation(9.0, 25.0);
    for (double x : k) EXPECT_EQ(x, 9.0);  // all three channels, P included
}

TEST(OdometryModel, TransitionAndMomentsAreTheIncrementsDeviation)
{
    const Control u{0.3, -0.02, 0.1};
    const OdometryNoise p = odoParams();
    const Pose2 x{2.0, -1.0, 3.0};
    const Increment d{0.32, 0.01, 0.08};
    const Pose2 xn = OdometryModel::compose(x, d);
    const auto t = OdometryModel::transition(x, xn, u);
    ASSERT_TRUE(OdometryModel::finite(t));
    const auto m = OdometryModel::moments(t, u, p);
    const double dev[3] = {0.02, 0.03, -0.02};
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_NEAR(m[c].m1, dev[c], 1e-12) << c;
        EXPECT_NEAR(m[c].m2, dev[c] * dev[c], 1e-12) << c;
    }
    EXPECT_FALSE(OdometryModel::finite({std::nan(""), 0, 0}));
    // Kernel over a particle set = logDensity per particle.
    PoseArray ps;
    ps.resize(3);
    ps.set(0, x);
    ps.set(1, {0, 0, -3.1});
    ps.set(2, {5, 5, 1});
    const OdometryModel::Kernel kernel(ps, u, p);
    for (size_t i = 0; i < 3; ++i)
        EXPECT_NEAR(kernel(i, xn), OdometryModel::logDensity(OdometryModel::state(ps, i), xn, u, p), 1e-9) << i;
}

TEST(OdometryModel, IniRoundTripAndModelSpecificKeys)
{
    OdometryNoise p = odoParams();
    p.learn_bias = true;
    p.b = {0.01, -0.002, 0.003};
    MotionConfig mc;
    mc.noise = p;
    amm::config::IniWriter w;
    mc.toIni(w);
    EXPECT_NE(w.str().find("model = odometry"), std::string::npos) << w.str();
    EXPECT_NE(w.str().find("a_Pr"), std::string::npos);
    EXPECT_EQ(w.str().find("learn_gamma"), std::string::npos);
    auto ini = amm::config::IniReader::fromText(w.str(), "mem.ini");
    MotionConfig q;
    q.fromIni(ini);
    ini.checkUnknown();
    ASSERT_TRUE(q.isOdometry());
    EXPECT_STREQ(q.modelName(), "odometry");
    EXPECT_TRUE(std::get<OdometryNoise>(q.noise) == p);
    for (size_t i = 0; i < 12; ++i) EXPECT_EQ(p.value(i), q.table().value(i)) << OdometryNoise::names().all()[i];
    EXPECT_EQ(q.namesInUse().size(), 12u);
    EXPECT_DOUBLE_EQ(parameter(q.table(), q.names(), "a_Yr"), 0.0025);

    // Velocity keys are unknown under model = odometry, and vice versa.
    auto bad = amm::config::IniReader::fromText("[motion]\nmodel = odometry\na_Vv = 0.1\n", "odo.ini");
    MotionConfig r;
    r.fromIni(bad);
    EXPECT_THROW(bad.checkUnknown(), amm::InputError);
    auto bad1 = amm::config::IniReader::fromText("[motion]\na_Xt = 0.1\n", "vel.ini");
    MotionConfig r1;
    r1.fromIni(bad1);
    EXPECT_TRUE(r1.isVelocity());
    EXPECT_THROW(bad1.checkUnknown(), amm::InputError);
    auto bad2 = amm::config::IniReader::fromText("[motion]\nmodel = odometry\nlearn_gamma = true\n", "odo.ini");
    try
    {
        MotionConfig s;
        s.fromIni(bad2);
        FAIL() << "learn_gamma accepted under model = odometry";
    }
    catch (const amm::InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("learn_gamma"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("odo.ini"), std::string::npos);
    }
    auto bad3 = amm::config::IniReader::fromText("[motion]\nmodel = wheels\n", "odo.ini");
    MotionConfig s;
    EXPECT_THROW(s.fromIni(bad3), amm::InputError);
}

TEST(OdometryModel, BatchBootstrapSampleIsTheSingleSampleAndLeavesTheWeights)
{
    // The batch sampler under the bootstrap proposal draws the same numbers in
    // the same order as sample(x, u, n, rng) per particle, and adds nothing to logw.
    const Control u{0.25, -0.04, 0.3};
    OdometryNoise p = odoParams();
    p.b = {0.01, -0.02, 0.003};
    Rng r1 = Rng::stream(9, Stream::Test), r2 = Rng::stream(9, Stream::Test), init = Rng::stream(10, Stream::Test);
    PoseArray ps;
    ps.resize(500);
    for (size_t i = 0; i < ps.size(); ++i) ps.set(i, {init.uniform(-5, 5), init.uniform(-5, 5), init.uniform(-kPi, kPi)});
    const PoseArray before = ps;
    std::vector<double> logw(ps.size(), -1.25);
    OdometryModel::sample(ps, u, p, Proposal{}, r1, logw.data());
    for (size_t i = 0; i < ps.size(); ++i)
    {
        const Pose2 e = OdometryModel::sample(before.pose(i), u, p, r2);
        ASSERT_NEAR(ps.x[i], e.x, 1e-12) << i;
        ASSERT_NEAR(ps.y[i], e.y, 1e-12) << i;
        ASSERT_NEAR(wrapToPi(ps.yaw[i] - e.yaw), 0.0, 1e-12) << i;
        ASSERT_NEAR(ps.cos_yaw[i], std::cos(ps.yaw[i]), 1e-15) << "trig not kept current at " << i;
        ASSERT_NEAR(ps.sin_yaw[i], std::sin(ps.yaw[i]), 1e-15) << "trig not kept current at " << i;
        ASSERT_EQ(logw[i], -1.25) << i;
    }
    // Inflation without a mixture (α = 0) and a mixture without inflation (κ = 1)
    // are both the bootstrap proposal: logw untouched.
    for (const Proposal q : {Proposal{{{9, 9, 9}}, 0.0}, Proposal{{{1, 1, 1}}, 0.5}})
    {
        PoseArray qs = before;
        OdometryModel::sample(qs, u, p, q, r1, logw.data());
        for (double l : logw) ASSERT_EQ(l, -1.25);
    }
}
