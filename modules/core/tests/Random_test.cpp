#include "amm/core/Random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

using amm::Rng;
using amm::Stream;

TEST(Rng, GaussianMomentsAndTails)
{
    Rng r(42);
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

TEST(Rng, UniformRangeAndDeterminism)
{
    Rng a(7), b(7), c(8);
    bool differs = false;
    for (int i = 0; i < 10000; ++i)
    {
        const double u = a.uniform();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        EXPECT_EQ(u, b.uniform());
        differs |= u != c.uniform();
    }
    EXPECT_TRUE(differs);
}

TEST(Rng, IndexIsUniform)
{
    Rng r(3);
    const int n = 7, draws = 700'000;
    int count[n] = {};
    for (int i = 0; i < draws; ++i)
    {
        const uint32_t k = r.index(n);
        ASSERT_LT(k, static_cast<uint32_t>(n));
        ++count[k];
    }
    const double p = 1.0 / n, sd = std::sqrt(draws * p * (1 - p));
    for (int k = 0; k < n; ++k) EXPECT_NEAR(count[k], draws * p, 5 * sd) << k;
}

TEST(Rng, StreamsOfDifferentPurposesSeedsAndIndicesAreDistinctAndUncorrelated)
{
    // Same seed, different purposes: the data's noise and the estimator's noise
    // must not be the same numbers (they were, when both drew from one seed).
    std::set<uint64_t> first;
    for (uint64_t seed : {1ull, 2ull, 1000ull})
        for (Stream s : {Stream::Simulation, Stream::FilterMotion, Stream::FilterResampling, Stream::Smoother})
            for (uint64_t idx : {0ull, 1ull})
                EXPECT_TRUE(first.insert(Rng::stream(seed, s, idx).next()).second);
    Rng a = Rng::stream(5, Stream::Simulation), b = Rng::stream(5, Stream::FilterMotion);
    const int n = 200'000;
    double sab = 0;
    for (int i = 0; i < n; ++i) sab += a.gaussian() * b.gaussian();
    EXPECT_NEAR(sab / n, 0.0, 5 / std::sqrt(double(n)));
    // And each stream is reproducible.
    Rng c = Rng::stream(5, Stream::Simulation), d = Rng::stream(5, Stream::Simulation);
    for (int i = 0; i < 100; ++i) EXPECT_EQ(c.next(), d.next());
}
