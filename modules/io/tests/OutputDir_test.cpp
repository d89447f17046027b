#include "amm/io/OutputDir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

TEST(OutputDir, NothingVisibleUntilCommit)
{
    const fs::path d = fs::temp_directory_path() / "amm_outputdir_test";
    fs::remove_all(d);
    {
        amm::io::OutputDir out(d.string());
        out.write("a.txt", "hello");
        EXPECT_FALSE(fs::exists(d / "a.txt"));
    }  // destroyed without commit: temporary removed
    EXPECT_TRUE(fs::is_empty(d));
    {
        amm::io::OutputDir out(d.string());
        out.write("summary.json", "{}");
        out.write("sub/b.txt", "x");
        out.commit();
    }
    EXPECT_TRUE(fs::exists(d / "summary.json"));
    EXPECT_TRUE(fs::exists(d / "sub/b.txt"));
    fs::remove_all(d);
}
