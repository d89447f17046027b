// Numerical robustness of the velocity model (issue 6 "Numerics"): extreme
// controls, durations and variances give finite values or −inf, never NaN, and
// VelocityModel::Density agrees with VelocityModel::logDensity wherever both are finite.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "amm/core/Random.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

using namespace amm::motion;
using Control = VelocityControl;

namespace
{
VelocityNoise constantNoise(double s)
{
    VelocityNoise p;
    p.a = {{{0, 0, s}, {0, 0, s}, {0, 0, s}}};
    return p;
}

bool finiteOrMinusInf(double x) { return std::isfinite(x) || x == -std::numeric_limits<double>::infinity(); }

/// Samples x' ~ p(·|x, u), runs the inverse and both densities on it, on x' = x
/// and on a far pose; everything must be finite or −inf, and the two density
/// implementations agree where finite.
void expectSane(const Control& u, const VelocityNoise& p, const std::string& what)
{
    SCOPED_TRACE(what);
    amm::Rng rng = amm::Rng::stream(42, amm::Stream::Test);
    const VelocityModel::Density f(u, p);
    for (const Pose2 x : {Pose2{0, 0, 0}, Pose2{100, -50, 2.5}, Pose2{1e5, 1e5, -amm::kPi}})
    {
        std::vector<Pose2> targets{x, Pose2{x.x + 1e3, x.y - 1e3, x.yaw + 1.0}, Pose2{x.x, x.y, x.yaw + 0.3}};
        for (int k = 0; k < 50; ++k)
        {
            const Velocities vel = VelocityModel::sampleVelocities(u, p, rng);
            EXPECT_TRUE(std::isfinite(vel.V) && std::isfinite(vel.W) && std::isfinite(vel.G));
            targets.push_back(VelocityModel::propagate(x, vel, u.dt));
            targets.push_back(VelocityModel::sample(x, u, p, rng));
        }
        for (const Pose2& xn : targets)
        {
            ASSERT_TRUE(std::isfinite(xn.x) && std::isfinite(xn.y) && std::isfinite(xn.yaw));
            const InverseResult inv = VelocityModel::inverse(x, xn, u.dt);
            for (const Branch* b : {&inv.forward, &inv.backward})
            {
                EXPECT_FALSE(std::isnan(b->vel.V) || std::isnan(b->vel.W) || std::isnan(b->vel.G));
                EXPECT_TRUE(finiteOrMinusInf(b->log_det_jacobian));
                EXPECT_TRUE(finiteOrMinusInf(VelocityModel::branchLogDensity(*b, u, p)));
            }
            const double ld = VelocityModel::logDensity(x, xn, u, p);
            const double lt = f(x, xn);
            EXPECT_TRUE(finiteOrMinusInf(ld)) << ld << " at (" << xn.x << ", " << xn.y << ", " << xn.yaw << ")";
            EXPECT_TRUE(finiteOrMinusInf(lt)) << lt << " at (" << xn.x << ", " << xn.y << ", " << xn.yaw << ")";
            if (std::isfinite(ld) && std::isfinite(lt) && std::abs(ld) < 1e12)
            {
                EXPECT_NEAR(lt, ld, 1e-6 * std::max(1.0, std::abs(ld)))
                    << "at (" << xn.x - x.x << ", " << xn.y - x.y << ", " << xn.yaw - x.yaw << ")";
            }
            const double pf = VelocityModel::forwardBranchProbability(inv, u, p);
            EXPECT_TRUE(pf >= 0.0 && pf <= 1.0) << pf;
        }
    }
}
}  // namespace

TEST(MotionRobustness, ZeroRotationalVelocity) { expectSane({3.0, 0.0, 1.0}, VelocityNoise{}, "w = 0"); }

TEST(MotionRobustness, ZeroTranslationalVelocity) { expectSane({0.0, 0.1, 1.0}, VelocityNoise{}, "v = 0"); }

TEST(MotionRobustness, ZeroControls) { expectSane({0.0, 0.0, 1.0}, VelocityNoise{}, "v = w = 0"); }

TEST(MotionRobustness, TinyDuration) { expectSane({3.0, 0.1, 1e-9}, VelocityNoise{}, "dt = 1e-9"); }

TEST(MotionRobustness, LargeDuration) { expectSane({3.0, 0.1, 1e4}, VelocityNoise{}, "dt = 1e4"); }

TEST(MotionRobustness, HugeVariances) { expectSane({3.0, 0.1, 1.0}, constantNoise(1e6), "variances 1e6"); }

TEST(MotionRobustness, TinyVariances) { expectSane({3.0, 0.1, 1.0}, constantNoise(1e-12), "variances 1e-12"); }

TEST(MotionRobustness, TinyVariancesAndTinyDuration)
{
    expectSane({3.0, 0.0, 1e-9}, constantNoise(1e-12), "variances 1e-12, dt = 1e-9, w = 0");
}

TEST(MotionRobustness, SamePositionHasNoSpuriousBackwardBranch)
{
    // x' at x's position (chord 0): only the forward branch has density (the
    // backward one is a half turn); both implementations must agree.
    const Control u{0.0, 0.0, 1.0};
    const VelocityNoise p;
    const Pose2 x{1, 2, 0.3};
    const Pose2 xn{1, 2, 0.31};
    const double ld = VelocityModel::logDensity(x, xn, u, p);
    ASSERT_TRUE(std::isfinite(ld));
    EXPECT_NEAR(VelocityModel::Density(u, p)(x, xn), ld, 1e-9);
}

TEST(MotionRobustness, OdometryModelAtExtremeIncrementsAndVariances)
{
    // The odometry model's inverse is exact and its density a product of three
    // Gaussians: finite everywhere for variances > 0, and the prepared Density
    // agrees with logDensity, also across the ±π seam and for huge increments.
    amm::Rng rng = amm::Rng::stream(43, amm::Stream::Test);
    for (const OdometryControl u : {OdometryControl{0, 0, 0}, OdometryControl{1e5, -1e5, 3.1},
                                    OdometryControl{1e-9, 0, -amm::kPi}, OdometryControl{0.3, 0.01, amm::kPi}})
        for (const double s : {1e-12, 1e-4, 1e6})
        {
            OdometryNoise p;
            p.a = {{{s, s, s}, {s, s, s}, {s, s, s}}};
            const OdometryModel::Density f(u, p);
            for (const Pose2 x : {Pose2{0, 0, 0}, Pose2{1e5, 1e5, -amm::kPi}})
                for (int k = 0; k < 20; ++k)
                {
                    const Pose2 xn = k % 2 ? OdometryModel::sample(x, u, p, rng)
                                           : Pose2{x.x + 1e3 * k, x.y - 1e3, wrapToPi(x.yaw + k)};
                    ASSERT_TRUE(std::isfinite(xn.x) && std::isfinite(xn.y) && std::isfinite(xn.yaw));
                    const double ld = OdometryModel::logDensity(x, xn, u, p);
                    ASSERT_TRUE(finiteOrMinusInf(ld)) << ld;
                    if (std::isfinite(ld))
                        EXPECT_NEAR(f(x, xn), ld, 1e-9 * std::max(1.0, std::abs(ld)));
                    else
                        EXPECT_EQ(f(x, xn), ld);
                }
        }
}
