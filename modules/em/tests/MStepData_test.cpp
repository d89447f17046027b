#include "amm/em/MStepData.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "Synthetic.h"

using namespace amm;
using amm::motion::Channel;

TEST(MStepData, MomentsWeightBothBranches)
{
    em::MStepData d;
    motion::InverseResult inv;
    inv.forward.vel = {3.5, 0.2, 0.01};
    inv.backward.vel = {-1.0, 0.2 - 2 * M_PI, 0.01};
    d.add({3.0, 0.1, 1.0}, inv, 0.75);
    const auto mV = d.moments(Channel::V, 0);
    EXPECT_DOUBLE_EQ(mV.m1, 0.75 * 0.5 + 0.25 * (-4.0));
    EXPECT_DOUBLE_EQ(mV.m2, 0.75 * 0.25 + 0.25 * 16.0);
    const auto mW = d.moments(Channel::W, 0);
    EXPECT_NEAR(mW.m1, 0.75 * 0.1 + 0.25 * (0.1 - 2 * M_PI), 1e-14);
    const auto mG = d.moments(Channel::G, 0);
    EXPECT_DOUBLE_EQ(mG.m2, 0.01 * 0.01);
    // E[(d − b)²] = m2 − 2 b m1 + b² for any b
    const double b = 0.3;
    EXPECT_NEAR(mV.m2 - 2 * b * mV.m1 + b * b, 0.75 * 0.04 + 0.25 * 4.3 * 4.3, 1e-12);
}

TEST(MStepData, TrajectoryUsesBothBranchesAndReweights)
{
    motion::MotionParams truth;
    truth.a[0] = {0.0, 0.0, 0.05};  // V ~ N(0.2, 0.05): 18 % backward (docs/motion-models.md)
    truth.a[1] = {0.0, 0.0, 0.01};
    auto design = [](mrpt::random::CRandomGenerator&) { return motion::Control{0.2, 0.0, 1.0}; };
    em::MStepData d = em::test::chainData(20000, truth, truth, design, 7);
    ASSERT_EQ(d.size(), 20000u);
    // fraction of posterior mass on the backward branch ≈ P(V < 0) = Φ(−0.2/√0.05) = 0.186
    const double back = 1.0 - d.meanForwardProbability();
    EXPECT_NEAR(back, 0.1859, 4 * std::sqrt(0.186 * 0.814 / 20000.0));
    // Under both branches the mean error is ≈ 0 and the mean square ≈ s_V.
    double m1 = 0, m2 = 0;
    for (size_t i = 0; i < d.size(); ++i)
    {
        const auto m = d.moments(Channel::V, i);
        m1 += m.m1 / d.size(), m2 += m.m2 / d.size();
    }
    EXPECT_NEAR(m1, 0.0, 4 * std::sqrt(0.05 / 20000.0));
    EXPECT_NEAR(m2, 0.05, 4 * 0.05 * std::sqrt(2.0 / 20000.0));
    // reweight() recomputes every posterior under the new parameters.
    motion::MotionParams other = truth;
    other.a[0][2] = 0.5;
    other.a[1][2] = 20.0;  // W no longer tells the branches apart
    d.reweight(other);
    for (size_t i = 0; i < d.size(); i += 997)
        EXPECT_EQ(d[i].p_forward,
                  motion::VelocityModel::forwardBranchProbability(d[i].inv, d[i].u, other));
    EXPECT_NE(d.meanForwardProbability(), 1.0 - back);
}

TEST(MStepData, RejectsInconsistentInput)
{
    em::MStepData d;
    motion::InverseResult inv;
    EXPECT_THROW(d.add({1, 0, 1}, inv, 1.5), std::invalid_argument);
    EXPECT_THROW(d.add({1, 0, 0}, inv, 0.5), std::invalid_argument);
    inv.forward.vel.V = std::nan("");
    EXPECT_THROW(d.add({1, 0, 1}, inv, 0.5), std::invalid_argument);
    std::vector<motion::Pose2> poses(3);
    std::vector<motion::Control> controls(3);
    EXPECT_THROW(d.addTrajectory(poses, controls, motion::MotionParams{}), std::invalid_argument);
}
