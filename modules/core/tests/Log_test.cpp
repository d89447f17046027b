#include "amm/core/Log.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

TEST(Log, WarningsGoToTheInstalledSinkAndTheDefaultComesBack)
{
    std::vector<std::pair<amm::log::Level, std::string>> seen;
    {
        amm::log::ScopedSink capture([&](amm::log::Level l, const std::string& m) { seen.emplace_back(l, m); });
        amm::log::warn("step 3: outlier");
        amm::log::info("seed 1 of 2");
    }
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[0].first, amm::log::Level::Warning);
    EXPECT_EQ(seen[0].second, "step 3: outlier");
    EXPECT_EQ(seen[1].first, amm::log::Level::Info);
    testing::internal::CaptureStderr();
    amm::log::warn("back to stderr");
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "warning: back to stderr\n");
}
