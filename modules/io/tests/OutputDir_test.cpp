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

TEST(OutputDir, AFolderCommittedEarlyStaysWhenTheRestFails)
{
    // One seed of an experiment is final as soon as it ends: a later failure
    // removes only what is still staged.
    const fs::path d = fs::temp_directory_path() / "amm_outputdir_folder_test";
    fs::remove_all(d);
    {
        amm::io::OutputDir out(d.string());
        out.write("seed_1/summary.json", "{}");
        out.write("seed_1/steps.csv", "1");
        out.write("seed_10/steps.csv", "x");  // another folder with the same prefix
        out.write("summary.json", "{}");
        out.commitFolder("seed_1/");
        EXPECT_TRUE(fs::exists(d / "seed_1/summary.json"));
        EXPECT_TRUE(fs::exists(d / "seed_1/steps.csv"));
        EXPECT_FALSE(fs::exists(d / "seed_10/steps.csv"));
        EXPECT_FALSE(fs::exists(d / "summary.json"));
    }  // the run fails here: not committed
    EXPECT_TRUE(fs::exists(d / "seed_1/steps.csv"));
    EXPECT_FALSE(fs::exists(d / "summary.json"));
    size_t partial = 0;
    for (const auto& e : fs::recursive_directory_iterator(d))
        partial += e.path().string().find(".partial-") != std::string::npos;
    EXPECT_EQ(partial, 0u);
    fs::remove_all(d);
}
