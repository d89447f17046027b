// End-to-end tests of running on several cores: amm-experiment --jobs gives
// the same outputs, file for file and byte for byte, whatever the number of
// seeds run at once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>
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

TEST(Parallel, LocalizeFilterThreadsGiveByteIdenticalOutputs)
{
    // amm-localize with [filter] threads = 1, 2, 3 on 4 000 particles (four
    // chunks): the velocity model's chunked noise and the beacon ranges
    // weighed in chunks, online EM on top.
    const fs::path sim = freshDir("sim");
    auto r = run(kBin + "amm-simulate " + kIni + " --out " + sim.string() + " --seed 8 --set simulation.steps=80");
    ASSERT_EQ(r.code, 0) << r.err;
    std::map<std::string, std::string> first;
    for (const char* threads : {"1", "2", "3"})
    {
        const fs::path out = freshDir(std::string("loc_t") + threads);
        r = run(kBin + "amm-localize " + kIni + " --rawlog " + (sim / "simulation.rawlog").string() + " --ground-truth " +
                (sim / "ground_truth.tum").string() + " --mode adaptive --no-plots --set filter.particles=4000" +
                " --set filter.threads=" + threads + " --out " + out.string());
        ASSERT_EQ(r.code, 0) << r.err;
        auto j = nlohmann::json::parse(amm::e2e::read(out / "summary.json"));
        dropWallClock(j);
        const std::map<std::string, std::string> files{{"steps.csv", amm::e2e::read(out / "steps.csv")},
                                                       {"trajectory.tum", amm::e2e::read(out / "trajectory.tum")},
                                                       {"summary.json", j.dump(2)}};
        if (first.empty())
        {
            first = files;
            EXPECT_LT(j["rmse_xy"].get<double>(), 10.0) << "the filter localises";
            continue;
        }
        for (const auto& [name, content] : files)
            EXPECT_TRUE(content == first.at(name)) << name << " differs between threads = 1 and " << threads;
    }
}

namespace
{
const std::string kSweep = std::string(AMM_SOURCE_DIR) + "/tests/sweep_small.ini";

/// Writes `text` to a sweep file in this process's folder; returns its path.
std::string sweepFile(const std::string& name, const std::string& text)
{
    const fs::path d = freshDir("sweeps");
    fs::create_directories(d);
    const fs::path p = d / name;
    std::ofstream(p) << text;
    return p.string();
}
}  // namespace

TEST(Sweep, ShardsMergedEqualTheLocalRunByteForByte)
{
    const fs::path local = freshDir("sweep_local"), shards = freshDir("sweep_shards"), merged = freshDir("sweep_merged");
    auto r = run(kBin + "amm-sweep " + kSweep + " --out " + local.string() + " --jobs 2");
    ASSERT_EQ(r.code, 0) << r.err;
    std::string dirs;
    for (int k = 0; k < 3; ++k)
    {
        const fs::path d = shards / ("shard_" + std::to_string(k));
        r = run(kBin + "amm-sweep " + kSweep + " --out " + d.string() + " --jobs 1 --shard " + std::to_string(k) + "/3");
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_FALSE(fs::exists(d / "sweep.csv")) << "a shard does not merge";
        dirs += " " + d.string();
    }
    // A shard missing: the merge names what is missing.
    r = run(kBin + "amm-sweep --merge " + (shards / "shard_0").string() + " " + (shards / "shard_2").string() +
            " --out " + merged.string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("3 of 8 tasks have no summary.json"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(merged / "sweep.csv"));
    r = run(kBin + "amm-sweep --merge" + dirs + " --out " + merged.string());
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"sweep.csv", "sweep.json", "sweep_filter.particles.png", "sweep_em.window.png"})
    {
        ASSERT_TRUE(fs::exists(local / f)) << f;
        EXPECT_TRUE(amm::e2e::read(local / f) == amm::e2e::read(merged / f)) << f << " differs";
    }
    EXPECT_EQ(amm::e2e::read(local / "sweep_em.window.png").substr(1, 3), "PNG");
    // 4 grid points, last key fastest; each a median over 2 seeds.
    const std::string csv = amm::e2e::read(local / "sweep.csv");
    std::istringstream in(csv);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    ASSERT_EQ(lines.size(), 5u) << csv;
    EXPECT_EQ(lines[0].rfind("ini,filter.particles,em.window,seeds,static.rmse_xy_median,", 0), 0u) << lines[0];
    EXPECT_EQ(lines[1].rfind("../ini/thesis.ini,100,30,2,", 0), 0u) << lines[1];
    EXPECT_EQ(lines[2].rfind("../ini/thesis.ini,100,60,2,", 0), 0u) << lines[2];
    EXPECT_EQ(lines[4].rfind("../ini/thesis.ini,200,60,2,", 0), 0u) << lines[4];
    const auto j = nlohmann::json::parse(amm::e2e::read(local / "sweep.json"));
    ASSERT_EQ(j["points"].size(), 4u);
    // The median of a point is the median of its seeds' runs.
    const auto s4 = nlohmann::json::parse(
        amm::e2e::read(local / "runs/thesis/filter.particles=200,em.window=60/seed_4/summary.json"));
    const auto s5 = nlohmann::json::parse(
        amm::e2e::read(local / "runs/thesis/filter.particles=200,em.window=60/seed_5/summary.json"));
    const double a = s4["per_seed"][0]["modes"]["adaptive"]["rmse_after_change"],
                 b = s5["per_seed"][0]["modes"]["adaptive"]["rmse_after_change"];
    EXPECT_DOUBLE_EQ(j["points"][3]["metrics"]["adaptive.rmse_after_change"]["median"].get<double>(), 0.5 * (a + b));
    EXPECT_NE(a, b);
    // The grid points are distinct runs.
    EXPECT_NE(j["points"][0]["metrics"]["static.rmse_xy"]["median"], j["points"][2]["metrics"]["static.rmse_xy"]["median"]);
}

TEST(Sweep, BadSweepFilesAreRefusedNamingTheFileAndKey)
{
    const std::string ini = kIni;
    const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
        {"[sweep]\ninis = " + ini + "\nseed = 3\n", {"[sweep] seed = 3", "unknown key"}},
        {"[sweep]\ninis = " + ini + "\n[grids]\nfilter.particles = 1 2\n", {"[grids]"}},
        {"[sweep]\ninis = " + ini + "\n[grid]\nfilter.particles = 10\nfilter.particles = 20\n", {"filter.particles", "twice"}},
        {"[sweep]\ninis = " + ini + "\n[sweep]\nseeds = 2\n", {"[sweep]", "twice"}},
        {"[sweep]\ninis = " + ini + "\n[grid]\nfilter.particles = 100 0\n",
         {"[grid] filter.particles=0", "filter.particles=0", "must be >= 1"}},
        {"[sweep]\ninis = " + ini + "\n[grid]\nfilter.particels = 100\n", {"filter.particels", "unknown key"}},
        {"[sweep]\ninis = " + ini + "\n[grid]\nparticles = 100 200\n", {"[grid] particles = 100 200", "SECTION.KEY"}},
        {"[sweep]\ninis = " + ini + "\n[grid]\nfilter.particles = 100 100\n", {"value 100 appears twice"}},
        {"[sweep]\ninis = nowhere.ini\n", {"[sweep] inis = nowhere.ini", "cannot open"}},
        {"[sweep]\ninis = " + ini + "\nseeds = 0\n", {"[sweep] seeds = 0", "must be"}},
    };
    int i = 0;
    for (const auto& [text, expected] : cases)
    {
        const std::string file = sweepFile("bad" + std::to_string(i++) + ".ini", text);
        const fs::path out = freshDir("sweep_bad");
        const auto r = run(kBin + "amm-sweep " + file + " --out " + out.string());
        EXPECT_EQ(r.code, 2) << text << r.err;
        EXPECT_NE(r.err.find(file), std::string::npos) << "names the file: " << r.err;
        for (const auto& e : expected) EXPECT_NE(r.err.find(e), std::string::npos) << "expected '" << e << "' in: " << r.err;
        EXPECT_FALSE(fs::exists(out / "plan.json")) << text;
    }
    const fs::path out = freshDir("sweep_bad_shard");
    for (const char* shard : {"4/4", "1/0", "a/2", "1"})
    {
        const auto r = run(kBin + "amm-sweep " + kSweep + " --shard " + shard + " --out " + out.string());
        EXPECT_EQ(r.code, 2) << shard;
        EXPECT_NE(r.err.find(std::string("--shard ") + shard), std::string::npos) << r.err;
    }
}
