#include "amm/app/Statistics.h"

#include <gtest/gtest.h>

#include <cmath>

using amm::app::median;
using amm::app::quantile;

TEST(Statistics, MedianAndQuartilesAreNumpysDefault)
{
    // numpy.percentile([4, 1, 3, 2], [25, 50, 75]) = 1.75, 2.5, 3.25 (linear interpolation).
    const std::vector<double> v{4, 1, 3, 2};
    EXPECT_DOUBLE_EQ(median(v), 2.5);
    EXPECT_DOUBLE_EQ(quantile(v, 0.25), 1.75);
    EXPECT_DOUBLE_EQ(quantile(v, 0.75), 3.25);
    EXPECT_DOUBLE_EQ(median({5, 1, 3}), 3.0);
    EXPECT_DOUBLE_EQ(quantile({5, 1, 3}, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(quantile({5, 1, 3}, 1.0), 5.0);
    EXPECT_TRUE(std::isnan(median({})));
    EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
    const auto s = amm::app::stat(v);
    EXPECT_DOUBLE_EQ(s["median"].get<double>(), 2.5);
    EXPECT_DOUBLE_EQ(s["q25"].get<double>(), 1.75);
    EXPECT_DOUBLE_EQ(s["q75"].get<double>(), 3.25);
}
