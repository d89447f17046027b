#include "amm/filter/FastRandom.h"

#include <gtest/gtest.h>

#include <cmath>

using amm::filter::FastRandom;

TEST(FastRandom, GaussianMomentsAndTails)
{
    FastRandom r(42);
    const int n = 1'000'000;
    double s1 = 0, s2 = 0, s4 = 0;
    int beyond2 = 0;
    for (int i = 0; i < n; ++i)
    {
        const double z = r.gaussian();
        s1 += z;
        s2 += z * z;
        s4 += z * z * z * z;
        beyond2 += std::abs(z) > 2.0;
    }
    EXPECT_NEAR(s1 / n, 0.0, 5 * std::sqrt(1.0 / n));
    EXPECT_NEAR(s2 / n, 1.0, 5 * std::sqrt(2.0 / n));
    EXPECT_NEAR(s4 / n, 3.0, 5 * std::sqrt(96.0 / n));
    const double p = 0.0455002638963584;  // P(|Z| > 2)
    EXPECT_NEAR(beyond2 / double(n), p, 5 * std::sqrt(p * (1 - p) / n));
}

TEST(FastRandom, UniformRangeAndDeterminism)
{
    FastRandom a(7), b(7), c(8);
    bool differs = false;
    for (int i = 0; i < 10000; ++i)
    {
        const double u = a.uniform();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        const double ub = b.uniform();
        EXPECT_EQ(u, ub);
        differs |= u != c.uniform();
    }
    EXPECT_TRUE(differs);
}
