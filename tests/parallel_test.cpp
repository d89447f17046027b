// End-to-end tests of running on several cores: amm-experiment --jobs gives
// the same outputs, file for file and byte for byte, whatever the number of
// seeds run at once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "E2e.h"

namespace fs = std::filesystem;

namespace
{
const std::string kBin = std::string(AMM_BINARY_DIR) + "/bin/";
const std::string kIni = std::string(AMM_SOURCE_DIR) + "/ini/thesis.ini";

amm::e2e::Result run(const std::string& cmd)
{
    return amm::e2e::run(cmd, fs::temp_directory_path() / ("amm_parallel_err_" + std::to_string(::getpid())));
}

fs::path freshDir(const std::string& name)
{
    const fs::path d = fs::path(AMM_BINARY_DIR) / "test_out" / ("parallel_" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    return d;
}

/// Removes every key that starts with "wall_seconds" (wall-clock times, the
/// only figures that may differ between two runs of the same seeds).
void dropWallClock(nlohmann::json& j)
{
    if (j.is_object())
    {
        for (auto it = j.begin(); it != j.end();)
            if (it.key().rfind("wall_seconds", 0) == 0)
                it = j.erase(it);
            else
                dropWallClock(*it++);
    }
    else if (j.is_array())
        for (auto& e : j) dropWallClock(e);
}

/// Every file under `dir` by its relative path, with its content; summary.json
/// files without their wall-clock fields.
std::map<std::string, std::string> contents(const fs::path& dir)
{
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir))
    {
        if (!e.is_regular_file()) continue;
        std::string c = amm::e2e::read(e.path());
        if (e.path().filename() == "summary.json")
        {
            auto j = nlohmann::json::parse(c);
            dropWallClock(j);
            c = j.dump(2);
        }
        files[fs::relative(e.path(), dir).string()] = std::move(c);
    }
    return files;
}
}  // namespace

TEST(Parallel, ExperimentJobsGiveByteIdenticalOutputs)
{
    const std::string base = kBin + "amm-experiment " + kIni +
                             " --seed 3 --seeds 4 --set simulation.steps=70 --set filter.particles=150 --out ";
    const fs::path one = freshDir("jobs1"), two = freshDir("jobs2"), three = freshDir("jobs3");
    for (const auto& [dir, jobs] : {std::pair{one, "1"}, std::pair{two, "2"}, std::pair{three, "3"}})
    {
        const auto r = run(base + dir.string() + " --jobs " + jobs);
        ASSERT_EQ(r.code, 0) << r.err;
    }
    const auto a = contents(one), b = contents(two), c = contents(three);
    // 4 seeds × (5 CSVs, summary.json, 5 PNGs) + config.ini + summary.json
    ASSERT_EQ(a.size(), 4u * 11 + 2);
    for (const auto& [other, name] : {std::pair{&b, "--jobs 2"}, std::pair{&c, "--jobs 3"}})
    {
        ASSERT_EQ(other->size(), a.size()) << name;
        for (const auto& [path, content] : a)
        {
            ASSERT_TRUE(other->count(path)) << name << " has no " << path;
            EXPECT_TRUE(other->at(path) == content) << path << " differs between --jobs 1 and " << name;
        }
    }
    // The seeds are distinct runs: equal outputs are not an artefact of one
    // seed's files standing in for all.
    EXPECT_NE(a.at("seed_3/steps_adaptive.csv"), a.at("seed_4/steps_adaptive.csv"));
    const auto s = nlohmann::json::parse(amm::e2e::read(one / "summary.json"));
    ASSERT_EQ(s["per_seed"].size(), 4u);
    for (size_t i = 0; i < 4; ++i) EXPECT_EQ(s["per_seed"][i]["seed"], 3 + i) << "per_seed in seed order";
}

TEST(Parallel, ExperimentRefusesABadJobsCount)
{
    const fs::path out = freshDir("jobs0");
    const auto r = run(kBin + "amm-experiment " + kIni + " --seeds 2 --jobs 0 --out " + out.string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--jobs"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
}
