#include "amm/em/Identifiability.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

using namespace amm;

TEST(Identifiability, RankOneInformationDeterminesOnlyTheTotal)
{
    const Eigen::Vector3d r(9.0, 0.01, 1.0);
    const Eigen::MatrixXd I = 100.0 * r * r.transpose();
    const auto id = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I,
                                                 {0.5, 0.05, 0.05}, 0, false, 1200, {3.0, 0.1}, 0.3);
    EXPECT_EQ(id.rank, 1);
    for (int k = 0; k < 3; ++k) EXPECT_FALSE(id.a_determined[k]);
    EXPECT_TRUE(id.op_variance_determined);
    // se(rᵀa)² = rᵀ I⁺ r = 1/100 for I = 100 r rᵀ
    EXPECT_NEAR(id.op_variance_std_error, 0.1, 1e-9);
    // Another operating point is not determined.
    EXPECT_TRUE(std::isinf(id.varianceStdError({1.0, 0.1})));
    EXPECT_FALSE(id.varianceDetermined({1.0, 0.1}));
    // At the operating point itself it is, and variance(r) is rᵀa.
    EXPECT_TRUE(id.varianceDetermined({3.0, 0.1}));
    EXPECT_NEAR(id.variance({3.0, 0.1}), 9 * 0.5 + 0.01 * 0.05 + 0.05, 1e-12);
    EXPECT_NEAR(id.variance({1.0, 0.0}), 0.55, 1e-12);
    const std::string s = id.summary();
    EXPECT_NE(s.find("only the total variance"), std::string::npos) << s;
    EXPECT_NE(s.find("a_Vv = 0.5 +- inf"), std::string::npos) << s;
    EXPECT_NE(s.find("effective variance s_V(v=3, w=0.1)"), std::string::npos) << s;
}

TEST(Identifiability, FullRankGivesInverseFisherErrors)
{
    Eigen::MatrixXd I(4, 4);
    I << 4, 1, 0, 0, 1, 9, 0, 0, 0, 0, 16, 0, 0, 0, 0, 25;
    const auto id = em::Identifiability::analyse(motion::VelocityModel::W, motion::VelocityNoise::names(), I,
                                                 {5.0, 5.0, 0.01}, 0.2, true, 100, {0.0, 0.0}, 0.3);
    const Eigen::MatrixXd C = I.inverse();
    EXPECT_EQ(id.rank, 4);
    EXPECT_NEAR(id.a_std_error[0], std::sqrt(C(0, 0)), 1e-12);
    EXPECT_NEAR(id.a_std_error[1], std::sqrt(C(1, 1)), 1e-12);
    EXPECT_NEAR(id.b_std_error, 0.2, 1e-12);
    EXPECT_TRUE(id.a_determined[0]);
    EXPECT_FALSE(id.a_determined[2]);  // se 0.25 vs value 0.01
    EXPECT_NEAR(id.condition_number, 25.0 / id.eigenvalues(0), 1e-9);
    EXPECT_NEAR(id.smallest_eigenvalue, id.eigenvalues(0), 0);
}

TEST(Identifiability, SummaryUsesTheModelsNames)
{
    Eigen::MatrixXd I(4, 4);
    I << 4, 1, 0, 0, 1, 9, 0, 0, 0, 0, 16, 0, 0, 0, 0, 25;
    const auto id = em::Identifiability::analyse(motion::OdometryModel::Y, motion::OdometryNoise::names(), I,
                                                 {5.0, 5.0, 0.01}, 0.2, true, 100, {0.2, 0.25}, 0.3,
                                                 {false, false, true});
    const std::string s = id.summary();
    for (const char* want : {"Y: 100 samples, Fisher information rank 4/4", "a_Yt = 5 +- ", "a_Yr = 5 +- ",
                             "a_Y1 = 0.01 +- ", "at floor a_min", "b_Y = 0.2 +- 0.2", "s_Y(d=0.2, dphi=0.25)"})
        EXPECT_NE(s.find(want), std::string::npos) << want << " in\n" << s;
    EXPECT_EQ(s.find("a_W"), std::string::npos) << s;
    EXPECT_TRUE(id.a_at_floor[2]);
}

// An indefinite estimate (Louis' identity with a negative diagonal entry, as on
// seed 101 of exciting_controls.ini): the effective variance at the operating
// point gets the standard error conditional on the offending coefficient held.
TEST(Identifiability, IndefiniteInformationGivesAConditionalVarianceError)
{
    Eigen::MatrixXd I(3, 3);
    I << 5214, 437, 1015, 437, -542, 125, 1015, 125, 1900;
    const std::array<double, 3> a{0.0507, 0.0361, 0.0511};
    const motion::Regressor op{2.458, -0.0219};
    const auto id = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I, a, 0,
                                                 false, 400, op, 0.3);
    ASSERT_LT(id.smallest_eigenvalue, 0);
    ASSERT_EQ(id.held, std::vector<int>{1});
    EXPECT_EQ(id.heldNames(), std::vector<std::string>{"a_Vw"});
    // f_K = (v², 1) over K = {a_Vv, a_V1}; se² = f_Kᵀ (I_KK)⁻¹ f_K.
    Eigen::Matrix2d IKK;
    IKK << 5214, 1015, 1015, 1900;
    const Eigen::Vector2d fK(op.r1 * op.r1, 1.0);
    EXPECT_NEAR(id.op_variance_std_error, std::sqrt(fK.dot(IKK.inverse() * fK)), 1e-12);
    EXPECT_TRUE(id.op_variance_conditional);
    EXPECT_TRUE(id.op_variance_determined);  // se ≈ 0.087 against s ≈ 0.357
    // The coefficients: a_Vw's negative diagonal zeroes its row in the scaled form,
    // so their errors are conditional on a_Vw too, and marked so; a_Vw has none.
    const Eigen::Matrix2d C = IKK.inverse();
    EXPECT_NEAR(id.a_std_error[0], std::sqrt(C(0, 0)), 1e-12);
    EXPECT_NEAR(id.a_std_error[2], std::sqrt(C(1, 1)), 1e-12);
    EXPECT_TRUE(id.a_conditional[0] && id.a_conditional[2]);
    EXPECT_TRUE(id.a_determined[0]);   // 0.0146 against 0.0507
    EXPECT_FALSE(id.a_determined[2]);  // 0.0242 against 0.0511
    EXPECT_TRUE(std::isinf(id.a_std_error[1]));
    EXPECT_FALSE(id.a_conditional[1]);
    EXPECT_FALSE(id.a_determined[1]);
    const std::string s = id.summary();
    EXPECT_NE(s.find("conditional on a_Vw held at its estimate"), std::string::npos) << s;
    EXPECT_NE(s.find("a_Vv = 0.0507 +- 0.01463 (conditional) determined by the data"), std::string::npos) << s;
    // Where the held a_Vw carries more than a quarter of s (fast turning), there is none.
    const motion::Regressor turning{0.5, 1.2};  // w² a_Vw = 0.052 of s = 0.116
    EXPECT_TRUE(std::isinf(id.varianceStdError(turning)));
    EXPECT_FALSE(id.varianceConditional(turning));
    EXPECT_FALSE(id.varianceDetermined(turning));
}

TEST(Identifiability, HoldsCoefficientsUntilTheRestIsPositiveDefinite)
{
    // Positive diagonal, but a_Vv and a_V1 together are indefinite: holding the
    // relatively least informed of the pair (a_V1: 50·0.05² < 100·0.5²) suffices.
    Eigen::MatrixXd I(3, 3);
    I << 100, 1, 90, 1, 40, 0, 90, 0, 50;
    const auto id = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I,
                                                 {0.5, 0.05, 0.05}, 0, false, 400, {2.0, 0.1}, 0.3);
    ASSERT_LT(id.smallest_eigenvalue, 0);
    EXPECT_EQ(id.held, std::vector<int>{2});
    Eigen::Matrix2d IKK;
    IKK << 100, 1, 1, 40;
    const Eigen::Vector2d fK(4.0, 0.01);
    EXPECT_NEAR(id.op_variance_std_error, std::sqrt(fK.dot(IKK.inverse() * fK)), 1e-12);
    // s = 2.0505, the held a_V1 is 2.4 % of it.
    EXPECT_TRUE(id.op_variance_conditional);
    // a_Vv: se = √(I_KK⁻¹)₀₀ = 0.1 against 0.5, determined; a_Vw: 0.158 against
    // 0.05, not; the held a_V1 has no standard error.
    const Eigen::Matrix2d C = IKK.inverse();
    EXPECT_NEAR(id.a_std_error[0], std::sqrt(C(0, 0)), 1e-12);
    EXPECT_NEAR(id.a_std_error[1], std::sqrt(C(1, 1)), 1e-12);
    EXPECT_TRUE(std::isinf(id.a_std_error[2]));
    EXPECT_TRUE(id.a_determined[0]);
    EXPECT_FALSE(id.a_determined[1]);
    EXPECT_FALSE(id.a_determined[2]);
    EXPECT_TRUE(id.a_conditional[0] && id.a_conditional[1]);
    EXPECT_FALSE(id.a_conditional[2]);
    EXPECT_NE(id.summary().find("a_Vv = 0.5 +- 0.1 (conditional) determined by the data"), std::string::npos)
        << id.summary();
    EXPECT_EQ(id.summary().find("controls do not vary enough"), std::string::npos) << id.summary();
    // Where the held a_V1 carries more than a quarter of the variance at the
    // operating point (slow driving: 91 %), nothing gets a conditional error.
    const auto slow = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I,
                                                   {0.5, 0.05, 0.05}, 0, false, 400, {0.1, 0.1}, 0.3);
    ASSERT_EQ(slow.held, std::vector<int>{2});
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isinf(slow.a_std_error[k])) << k;
    EXPECT_TRUE(std::isinf(slow.op_variance_std_error));
    // With a_Vv not determined either, the report says why only the total is.
    const auto weak = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I,
                                                   {0.3, 0.05, 0.35}, 0, false, 400, {2.0, 0.1}, 0.3);
    ASSERT_EQ(weak.held, std::vector<int>{2});
    for (int k = 0; k < 3; ++k) EXPECT_FALSE(weak.a_determined[k]) << k;
    const std::string s = weak.summary();
    EXPECT_EQ(s.find("controls do not vary enough"), std::string::npos) << s;
    EXPECT_NE(s.find("indefinite: each step says too little"), std::string::npos) << s;
}

// A negative diagonal on the coefficient that carries the variance (as on seed
// 142 of exciting_controls.ini): holding it would leave out nearly all of s, so
// nothing gets a standard error, not even the other coefficients, which the
// scaled pseudo-inverse alone would give one.
TEST(Identifiability, ANegativeDiagonalOnTheMainCoefficientLeavesEveryErrorInfinite)
{
    Eigen::MatrixXd I(3, 3);
    I << -100, 10, 50, 10, 40, 5, 50, 5, 60;
    const auto id = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(), I,
                                                 {0.5, 0.05, 0.05}, 0, false, 400, {2.0, 0.1}, 0.3);
    ASSERT_EQ(id.held, std::vector<int>{0});  // a_Vv: 97.5 % of s = 2.0505
    for (int k = 0; k < 3; ++k)
    {
        EXPECT_TRUE(std::isinf(id.a_std_error[k])) << k;
        EXPECT_FALSE(id.a_conditional[k]) << k;
    }
    EXPECT_TRUE(std::isinf(id.op_variance_std_error));
    EXPECT_FALSE(id.op_variance_determined);
}

TEST(Identifiability, SingularButNotIndefiniteHoldsNothing)
{
    const Eigen::Vector3d r(9.0, 0.01, 1.0);
    const auto id = em::Identifiability::analyse(motion::VelocityModel::V, motion::VelocityNoise::names(),
                                                 100.0 * r * r.transpose(), {0.5, 0.05, 0.05}, 0, false, 400,
                                                 {3.0, 0.1}, 0.3);
    EXPECT_TRUE(id.held.empty());
    EXPECT_FALSE(id.op_variance_conditional);
    EXPECT_TRUE(std::isinf(id.varianceStdError({1.0, 0.1})));  // off the data's regressor: not determined
}
