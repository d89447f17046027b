// Progress lines of long runs (issue 16): share done, steps, elapsed time and
// the time left, labelled with what each thread runs.
#include "amm/app/Progress.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "amm/core/Log.h"

using amm::app::Progress;

namespace
{
std::vector<std::string> linesOf(const std::function<void()>& f)
{
    std::vector<std::string> lines;
    amm::log::ScopedSink sink([&](amm::log::Level, const std::string& m) { lines.push_back(m); });
    f();
    return lines;
}
}  // namespace

TEST(Progress, LinesSayShareStepsElapsedAndTimeLeftWithTheLabels)
{
    const auto lines = linesOf([] {
        Progress p(10, 0.0);  // a line at every advance
        p.setLabel("seed 1 (1/2), static");
        p.advance(5);
        p.clearLabel();
        p.advance(5);
    });
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0].rfind("seed 1 (1/2), static:  50 % (5/10 steps), ", 0), 0u) << lines[0];
    EXPECT_NE(lines[0].find(" elapsed, about "), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find(" left"), std::string::npos) << lines[0];
    // Done: no label (cleared), no time left.
    EXPECT_EQ(lines[1].rfind("100 % (10/10 steps), ", 0), 0u) << lines[1];
    EXPECT_EQ(lines[1].find("left"), std::string::npos) << lines[1];
}

TEST(Progress, AtMostOneLinePerInterval)
{
    const auto lines = linesOf([] {
        Progress p(1000, 3600.0);
        for (int i = 0; i < 1000; ++i) p.advance();
    });
    EXPECT_TRUE(lines.empty()) << lines.front();
}
