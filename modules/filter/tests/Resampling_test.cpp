#include "amm/filter/Resampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "amm/filter/ChunkPool.h"

using namespace amm::filter;
using amm::Rng;
using amm::Stream;

namespace
{
/// A pool of one thread (the calling one).
ChunkPool& pool1()
{
    static ChunkPool pool(1);
    return pool;
}

std::vector<double> someWeights(size_t n, Rng& rng)
{
    std::vector<double> w(n);
    for (auto& x : w) x = std::pow(rng.uniform(), 3);  // uneven, some tiny
    w[3] = 0.0;                                                      // a dead particle
    const double s = std::accumulate(w.begin(), w.end(), 0.0);
    for (auto& x : w) x /= s;
    return w;
}
}  // namespace

class ResamplingScheme : public ::testing::TestWithParam<Resampling>
{
};

TEST_P(ResamplingScheme, CountsSumToMAndAreUnbiased)
{
    Rng rng = Rng::stream(123, Stream::Test);
    const size_t n = 12;
    const auto w = someWeights(n, rng);
    const int R = 40000;
    std::vector<double> mean(n, 0), m2(n, 0);
    for (int r = 0; r < R; ++r)
    {
        const auto a = resample(GetParam(), w, n, rng);
        ASSERT_EQ(a.size(), n);
        ASSERT_TRUE(std::is_sorted(a.begin(), a.end()));
        std::vector<int> c(n, 0);
        for (auto i : a)
        {
            ASSERT_LT(i, n);
            ++c[i];
        }
        ASSERT_EQ(c[3], 0) << "a zero-weight particle was drawn";
        for (size_t i = 0; i < n; ++i)
        {
            mean[i] += c[i];
            m2[i] += double(c[i]) * c[i];
        }
    }
    for (size_t i = 0; i < n; ++i)
    {
        mean[i] /= R;
        const double var = m2[i] / R - mean[i] * mean[i];
        const double se = std::sqrt(std::max(var, 1e-12) / R);
        EXPECT_NEAR(mean[i], n * w[i], 5 * se + 1e-9) << resamplingName(GetParam()) << " particle " << i;
    }
}

TEST_P(ResamplingScheme, DifferentOutputSize)
{
    Rng rng = Rng::stream(5, Stream::Test);
    const auto w = someWeights(50, rng);
    EXPECT_EQ(resample(GetParam(), w, 7, rng).size(), 7u);
    EXPECT_EQ(resample(GetParam(), w, 500, rng).size(), 500u);
}

INSTANTIATE_TEST_SUITE_P(All, ResamplingScheme,
                         ::testing::Values(Resampling::Multinomial, Resampling::Residual, Resampling::Stratified,
                                           Resampling::Systematic),
                         [](const auto& info) { return std::string(resamplingName(info.param)); });

TEST(Resampling, LowVarianceSchemesBeatMultinomial)
{
    // Systematic/stratified/residual have a smaller count variance than multinomial.
    Rng rng = Rng::stream(9, Stream::Test);
    const auto w = someWeights(20, rng);
    auto countVar = [&](Resampling s) {
        double v = 0;
        for (int r = 0; r < 5000; ++r)
        {
            const auto a = resample(s, w, 20, rng);
            std::vector<int> c(20, 0);
            for (auto i : a) ++c[i];
            for (size_t i = 0; i < 20; ++i) v += std::pow(c[i] - 20 * w[i], 2);
        }
        return v;
    };
    const double vm = countVar(Resampling::Multinomial);
    EXPECT_LT(countVar(Resampling::Systematic), 0.5 * vm);
    EXPECT_LT(countVar(Resampling::Residual), vm);
}

TEST(Resampling, NormaliseAndEss)
{
    std::vector<double> w;
    const double lse = normaliseLogWeights({std::log(1.0), std::log(3.0), -INFINITY}, w);
    EXPECT_NEAR(lse, std::log(4.0), 1e-12);
    EXPECT_NEAR(w[1], 0.75, 1e-12);
    EXPECT_EQ(w[2], 0.0);
    EXPECT_NEAR(effectiveSampleSize({0.25, 0.25, 0.25, 0.25}), 4.0, 1e-12);
    const double all = normaliseLogWeights({-INFINITY, -INFINITY}, w);
    EXPECT_EQ(all, -INFINITY);
    EXPECT_EQ(w[0], 0.5);
}

TEST(Resampling, DegenerateWeightsNamesAndBadArguments)
{
    Rng rng = Rng::stream(10, Stream::Test);
    const std::vector<double> w{0.0, 0.0, 1.0, 0.0};
    for (const Resampling s :
         {Resampling::Multinomial, Resampling::Residual, Resampling::Stratified, Resampling::Systematic})
    {
        const auto a = resample(s, w, 6, rng);
        ASSERT_EQ(a.size(), 6u);
        for (auto i : a) EXPECT_EQ(i, 2u) << resamplingName(s);
        EXPECT_THROW(resample(s, {}, 3, rng), std::invalid_argument);
        EXPECT_THROW(resample(s, w, 0, rng), std::invalid_argument);
    }
    EXPECT_STREQ(resamplingName(Resampling::Multinomial), "multinomial");
    EXPECT_STREQ(resamplingName(Resampling::Residual), "residual");
    EXPECT_STREQ(resamplingName(Resampling::Stratified), "stratified");
    EXPECT_STREQ(resamplingName(Resampling::Systematic), "systematic");
    // The same generator state gives the same ancestors.
    const auto u = someWeights(30, rng);
    Rng a = Rng::stream(11, Stream::Test), b = Rng::stream(11, Stream::Test);
    EXPECT_EQ(resample(Resampling::Multinomial, u, 30, a), resample(Resampling::Multinomial, u, 30, b));
}

TEST(Resampling, SystematicInChunksIsSystematicAndTheSameForEveryThreadCount)
{
    // One chunk: exactly resample(Systematic) with the same offset. Several
    // chunks: every particle gets ⌊N·w_i⌋ or ⌈N·w_i⌉ copies (the systematic
    // scheme's defining property, up to the rounding of the cumulative sums),
    // the ancestors are sorted, and 1, 2 and 3 threads give the same ancestors.
    Rng rng = Rng::stream(77, Stream::Test);
    for (const size_t n : {size_t{700}, size_t{1024}, size_t{5000}, size_t{20001}})
        for (int rep = 0; rep < 5; ++rep)
        {
            const auto w = someWeights(n, rng);
            const double u0 = rng.uniform();
            std::vector<std::vector<uint32_t>> byThreads;
            for (const size_t threads : {1, 2, 3})
            {
                ChunkPool pool(threads);
                std::vector<uint32_t> a;
                systematicInChunks(w, u0, pool, a);
                byThreads.push_back(a);
            }
            EXPECT_EQ(byThreads[0], byThreads[1]);
            EXPECT_EQ(byThreads[0], byThreads[2]);
            const auto& a = byThreads[0];
            ASSERT_EQ(a.size(), n);
            ASSERT_TRUE(std::is_sorted(a.begin(), a.end()));
            if (n <= ChunkPool::kChunk)
            {
                // resample() draws its offset from the generator: replay that draw.
                Rng same = Rng::stream(1000 + rep, Stream::Test), copy = same;
                std::vector<uint32_t> b;
                systematicInChunks(w, copy.uniform(), pool1(), b);
                EXPECT_EQ(b, resample(Resampling::Systematic, w, n, same)) << n;
            }
            std::vector<size_t> count(n, 0);
            for (const uint32_t i : a) ++count[i];
            for (size_t i = 0; i < n; ++i)
            {
                const double expect = static_cast<double>(n) * w[i];
                ASSERT_LE(std::abs(static_cast<double>(count[i]) - expect), 1.0 + 1e-6) << "n " << n << " particle " << i;
            }
        }
}
