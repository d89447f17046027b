// End-to-end: the built amm-simulate binary on ini/thesis.ini.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace
{
const std::string kBinary = AMM_BINARY_DIR "/bin/amm-simulate";
const std::string kThesis = AMM_SOURCE_DIR "/ini/thesis.ini";

struct Run
{
    int code = -1;
    std::string err;
};

Run run(const std::string& args, const fs::path& errFile)
{
    const std::string cmd = kBinary + " " + args + " 2> " + errFile.string();
    const int st = std::system(cmd.c_str());
    Run r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::ifstream f(errFile);
    std::stringstream ss;
    ss << f.rdbuf();
    r.err = ss.str();
    return r;
}

std::string slurp(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

class AmmSimulate : public ::testing::Test
{
   protected:
    void SetUp() override
    {
        root_ = fs::temp_directory_path() / ("amm_simulate_e2e_" + std::to_string(::getpid()) + "_" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
        fs::create_directories(root_);
    }
    void TearDown() override { fs::remove_all(root_); }
    fs::path root_;
};
}  // namespace

TEST_F(AmmSimulate, WritesEveryOutput)
{
    const fs::path out = root_ / "out";
    const auto r = run(kThesis + " --out " + out.string() + " --seed 9 --set simulation.initial_yaw_deg=33.3",
                       root_ / "err.txt");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"simulation.rawlog", "ground_truth.tum", "map.ini", "true_params.csv", "config.ini",
                          "summary.json"})
    {
        EXPECT_TRUE(fs::exists(out / f)) << f;
        EXPECT_GT(fs::file_size(out / f), 0u) << f;
    }
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file();
    EXPECT_EQ(files, 6u);  // no temporaries left over
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(j["seed"], 9);
    EXPECT_EQ(j["steps"], 400);
    EXPECT_EQ(j["landmarks"].size(), 4u);
    EXPECT_TRUE(j["versions"]["mrpt"].get<std::string>().find("2.5") != std::string::npos);
    EXPECT_NE(slurp(out / "config.ini").find("seed = 9"), std::string::npos);

    // The effective config reproduces the run byte for byte.
    const fs::path again = root_ / "again";
    const auto r2 = run((out / "config.ini").string() + " --out " + again.string(), root_ / "err2.txt");
    ASSERT_EQ(r2.code, 0) << r2.err;
    for (const char* f : {"simulation.rawlog", "ground_truth.tum", "map.ini", "true_params.csv", "config.ini"})
        EXPECT_EQ(slurp(out / f), slurp(again / f)) << f;
}

TEST_F(AmmSimulate, BadSetExitsTwoAndWritesNothing)
{
    const fs::path out = root_ / "out";
    const auto r = run(kThesis + " --out " + out.string() + " --set simulation.steps=0", root_ / "err.txt");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--set simulation.steps=0: must be >= 1"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));

    const auto r2 = run(kThesis + " --out " + out.string() + " --set changes.change_1=60\\ set\\ a_Vx\\ 1",
                        root_ / "err2.txt");
    EXPECT_EQ(r2.code, 2);
    EXPECT_NE(r2.err.find("--set changes.change_1=60 set a_Vx 1: unknown parameter 'a_Vx'"), std::string::npos) << r2.err;
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));

    const auto r3 = run(kThesis + " --out " + out.string() + " --set simulation.stepz=3", root_ / "err3.txt");
    EXPECT_EQ(r3.code, 2);
    EXPECT_NE(r3.err.find("--set simulation.stepz=3: unknown key in section [simulation]"), std::string::npos) << r3.err;
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
}
