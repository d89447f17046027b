#include "amm/em/Identifiability.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

using namespace amm;

TEST(Identifiability, RankOneInformationDeterminesOnlyTheTotal)
{
    const Eigen::Vector3d r(9.0, 0.01, 1.0);
    const Eigen::MatrixXd I = 100.0 * r * r.transpose();
    const auto id = em::Identifiability::analyse(motion::Channel::V, I, {0.5, 0.05, 0.05}, 0, false,
                                                 1200, 3.0, 0.1, 0.3);
    EXPECT_EQ(id.rank, 1);
    for (int k = 0; k < 3; ++k) EXPECT_FALSE(id.a_determined[k]);
    EXPECT_TRUE(id.op_variance_determined);
    // se(rᵀa)² = rᵀ I⁺ r = 1/100 for I = 100 r rᵀ
    EXPECT_NEAR(id.op_variance_std_error, 0.1, 1e-9);
    // Another operating point is not determined.
    EXPECT_TRUE(std::isinf(id.varianceStdError(1.0, 0.1)));
    EXPECT_FALSE(id.varianceDetermined(1.0, 0.1));
}

TEST(Identifiability, FullRankGivesInverseFisherErrors)
{
    Eigen::MatrixXd I(4, 4);
    I << 4, 1, 0, 0, 1, 9, 0, 0, 0, 0, 16, 0, 0, 0, 0, 25;
    const auto id = em::Identifiability::analyse(motion::Channel::W, I, {5.0, 5.0, 0.01}, 0.2, true,
                                                 100, 0.0, 0.0, 0.3);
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
