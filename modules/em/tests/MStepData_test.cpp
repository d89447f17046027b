#include "amm/em/MStepData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "Synthetic.h"
#include "amm/core/Math.h"

using namespace amm;
using motion::OdometryModel;
using motion::VelocityModel;

namespace
{
constexpr int V = VelocityModel::V, W = VelocityModel::W, G = VelocityModel::G;

/// The transition of the old test (forward V = 3.5, backward V = −1) with the
/// backward branch's Jacobian chosen so that its posterior under θ is exactly 1/4.
motion::InverseResult quarterBackward(const motion::VelocityControl& u, const motion::VelocityNoise& theta)
{
    motion::InverseResult inv;
    inv.forward.vel = {3.5, 0.2, 0.01};
    inv.backward.vel = {-1.0, 0.2 - 2 * kPi, 0.01};
    const double lf = VelocityModel::branchLogDensity(inv.forward, u, theta);
    const double lb = VelocityModel::branchLogDensity(inv.backward, u, theta);
    inv.backward.log_det_jacobian = lf - lb - std::log(3.0);  // p_forward = 1/(1 + 1/3) = 0.75
    return inv;
}
}  // namespace

TEST(MStepData, MomentsWeightBothBranches)
{
    const motion::VelocityControl u{3.0, 0.1, 1.0};
    const motion::VelocityNoise theta;
    const motion::InverseResult inv = quarterBackward(u, theta);
    ASSERT_NEAR(VelocityModel::forwardBranchProbability(inv, u, theta), 0.75, 1e-14);
    em::test::VelocityData d;
    d.add({u, inv});
    const em::MStepInput in = d.input(theta);
    ASSERT_EQ(in.size(), 1u);
    const auto& mV = in.rows[V][0];
    EXPECT_NEAR(mV.m1, 0.75 * 0.5 + 0.25 * (-4.0), 1e-13);
    EXPECT_NEAR(mV.m2, 0.75 * 0.25 + 0.25 * 16.0, 1e-13);
    const auto& mW = in.rows[W][0];
    EXPECT_NEAR(mW.m1, 0.75 * 0.1 + 0.25 * (0.1 - 2 * kPi), 1e-13);
    const auto& mG = in.rows[G][0];
    EXPECT_DOUBLE_EQ(mG.m2, 0.01 * 0.01);
    // The regressor of every channel is (v², w²) of the control.
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_DOUBLE_EQ(in.rows[c][0].r1sq, 9.0);
        EXPECT_DOUBLE_EQ(in.rows[c][0].r2sq, 0.01);
    }
    EXPECT_DOUBLE_EQ(in.mean_regressor.r1, 3.0);
    EXPECT_DOUBLE_EQ(in.mean_regressor.r2, 0.1);
    // E[(d − b)²] = m2 − 2 b m1 + b² for any b
    const double b = 0.3;
    EXPECT_NEAR(mV.m2 - 2 * b * mV.m1 + b * b, 0.75 * 0.04 + 0.25 * 4.3 * 4.3, 1e-12);
}

TEST(MStepData, TrajectoryUsesBothBranchesAndReweights)
{
    motion::VelocityNoise truth;
    truth.a[0] = {0.0, 0.0, 0.05};  // V ~ N(0.2, 0.05): 18 % backward (docs/motion-models.md)
    truth.a[1] = {0.0, 0.0, 0.01};
    auto design = [](Rng&) { return motion::VelocityControl{0.2, 0.0, 1.0}; };
    const em::test::VelocityData d = em::test::chainData(20000, truth, design, 7);
    ASSERT_EQ(d.size(), 20000u);
    // fraction of posterior mass on the backward branch ≈ P(V < 0) = Φ(−0.2/√0.05) = 0.186
    const double back = 1.0 - em::test::meanForwardProbability(d, truth);
    EXPECT_NEAR(back, 0.1859, 4 * std::sqrt(0.186 * 0.814 / 20000.0));
    // Under both branches the mean error is ≈ 0 and the mean square ≈ s_V.
    const em::MStepInput in = d.input(truth);
    ASSERT_EQ(in.size(), d.size());
    double m1 = 0, m2 = 0;
    for (const auto& row : in.rows[V]) m1 += row.m1 / d.size(), m2 += row.m2 / d.size();
    EXPECT_NEAR(m1, 0.0, 4 * std::sqrt(0.05 / 20000.0));
    EXPECT_NEAR(m2, 0.05, 4 * 0.05 * std::sqrt(2.0 / 20000.0));

    // input(θ) recomputes every branch posterior under the θ it is given: the
    // same transitions give other moments under other parameters.
    motion::VelocityNoise other = truth;
    other.a[0][2] = 0.5;
    other.a[1][2] = 20.0;  // W no longer tells the branches apart
    const em::MStepInput in2 = d.input(other);
    ASSERT_EQ(in2.size(), d.size());
    size_t changed = 0;
    for (size_t i = 0; i < d.size(); ++i)
    {
        const auto m = VelocityModel::moments(d[i].transition, d[i].u, other);
        for (int c = 0; c < 3; ++c)
        {
            EXPECT_EQ(in2.rows[c][i].m1, m[c].m1) << i;
            EXPECT_EQ(in2.rows[c][i].m2, m[c].m2) << i;
            // The regressors do not depend on θ.
            EXPECT_EQ(in2.rows[c][i].r1sq, in.rows[c][i].r1sq);
        }
        changed += in2.rows[V][i].m2 != in.rows[V][i].m2;
    }
    EXPECT_GT(changed, d.size() / 10);  // ≈ every transition with two plausible branches
    const double back2 = 1.0 - em::test::meanForwardProbability(d, other);
    EXPECT_NE(back2, back);
    // The moments are the posterior-weighted ones: check one transition by hand.
    const auto& s = d[123];
    const double p = VelocityModel::forwardBranchProbability(s.transition, s.u, other);
    const double df = s.transition.forward.vel.V - s.u.v, db = s.transition.backward.vel.V - s.u.v;
    EXPECT_NEAR(in2.rows[V][123].m1, p * df + (1 - p) * db, 1e-12);
    EXPECT_NEAR(in2.rows[V][123].m2, p * df * df + (1 - p) * db * db, 1e-12);
    // The data keep the transitions, not the statistics: input(truth) again is what it was.
    const em::MStepInput again = d.input(truth);
    for (size_t i = 0; i < d.size(); i += 997) EXPECT_EQ(again.rows[V][i].m2, in.rows[V][i].m2);
}

TEST(MStepData, OdometryHasOneBranchAndIgnoresTheta)
{
    // The true increment is x' ⊖ x; the deviation of each channel from the
    // odometry's increment is a single value: m2 = m1².
    em::test::OdometryData d;
    const motion::Pose2 x{1.0, 2.0, 0.5};
    const motion::OdometryControl u{0.2, 0.01, 0.1, 1.0};
    const motion::Increment truth{0.23, -0.02, 0.13};
    d.add(u, x, OdometryModel::compose(x, truth));
    // A heading deviation across ±π is wrapped.
    const motion::OdometryControl u2{0.0, 0.0, 3.1, 1.0};
    d.add(u2, x, OdometryModel::compose(x, {0.0, 0.0, -3.1}));
    ASSERT_EQ(d.size(), 2u);

    motion::OdometryNoise theta;
    const em::MStepInput in = d.input(theta);
    const double dev[3] = {0.03, -0.03, 0.03};
    for (int c = 0; c < 3; ++c)
    {
        EXPECT_NEAR(in.rows[c][0].m1, dev[c], 1e-12) << c;
        EXPECT_DOUBLE_EQ(in.rows[c][0].m2, in.rows[c][0].m1 * in.rows[c][0].m1) << c;
        EXPECT_DOUBLE_EQ(in.rows[c][0].r1sq, 0.2 * 0.2 + 0.01 * 0.01) << c;  // d² = Δx² + Δy²
        EXPECT_DOUBLE_EQ(in.rows[c][0].r2sq, 0.1 * 0.1) << c;                // Δφ²
        EXPECT_DOUBLE_EQ(in.rows[c][1].m2, in.rows[c][1].m1 * in.rows[c][1].m1) << c;
    }
    EXPECT_NEAR(in.rows[OdometryModel::P][1].m1, 2 * kPi - 6.2, 1e-12);  // −3.1 − 3.1 wrapped
    EXPECT_NEAR(in.mean_regressor.r1, 0.5 * std::hypot(0.2, 0.01), 1e-15);
    EXPECT_NEAR(in.mean_regressor.r2, 0.5 * (0.1 + 3.1), 1e-15);

    // One branch: nothing to reweight, any θ gives the same rows.
    motion::OdometryNoise other;
    for (auto& ac : other.a) ac = {1.0, 2.0, 3.0};
    other.b = {0.5, -0.5, 0.1};
    const em::MStepInput in2 = d.input(other);
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < d.size(); ++i)
        {
            EXPECT_EQ(in2.rows[c][i].m1, in.rows[c][i].m1);
            EXPECT_EQ(in2.rows[c][i].m2, in.rows[c][i].m2);
        }

    // addTrajectory: controls[t] moves poses[t] to poses[t+1], from first_step on.
    std::vector<motion::Pose2> poses{x};
    std::vector<motion::OdometryControl> us;
    for (int t = 0; t < 4; ++t)
    {
        us.push_back({0.1 * (t + 1), 0.0, 0.0, 1.0});
        poses.push_back(OdometryModel::compose(poses.back(), {0.1 * (t + 1) + 0.01, 0.0, 0.0}));
    }
    em::test::OdometryData traj;
    traj.addTrajectory(poses, us, 1);
    ASSERT_EQ(traj.size(), 3u);
    const em::MStepInput ti = traj.input(theta);
    for (size_t i = 0; i < 3; ++i)
    {
        EXPECT_NEAR(ti.rows[OdometryModel::X][i].m1, 0.01, 1e-12);
        EXPECT_NEAR(ti.rows[OdometryModel::X][i].r1sq, std::pow(0.1 * (i + 2), 2), 1e-12);
    }
}

TEST(MStepData, RejectsInconsistentInput)
{
    em::test::VelocityData d;
    // A move with dt = 0 has no finite velocities.
    EXPECT_THROW(d.add({1, 0, 0}, {0, 0, 0}, {1, 0, 0}), std::invalid_argument);
    motion::InverseResult inv;
    inv.forward.vel.V = std::nan("");
    EXPECT_THROW(d.add({{1, 0, 1}, inv}), std::invalid_argument);
    inv.forward.vel.V = 1.0;
    inv.backward.vel.G = std::numeric_limits<double>::infinity();
    EXPECT_THROW(d.add({{1, 0, 1}, inv}), std::invalid_argument);
    EXPECT_TRUE(d.empty());
    std::vector<motion::Pose2> poses(3);
    std::vector<motion::VelocityControl> controls(3);
    EXPECT_THROW(d.addTrajectory(poses, controls), std::invalid_argument);

    em::test::OdometryData o;
    EXPECT_THROW(o.add({{1, 0, 0, 1}, {std::nan(""), 0, 0}}), std::invalid_argument);
    EXPECT_THROW(o.addTrajectory(std::vector<motion::Pose2>(2), std::vector<motion::OdometryControl>(2)),
                 std::invalid_argument);
    // An empty data set gives an empty input (the M-step refuses it: MStep_test).
    EXPECT_TRUE(o.input(motion::OdometryNoise{}).empty());
}
