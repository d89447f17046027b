// amm-sweep: amm-experiment over a grid of configuration values × seeds × INIs,
// run locally on several cores or as shards of a cluster job array, and the
// merge of the shards into one table.
//
// A sweep file (ini/sweep_example.ini documents every key):
//   [sweep]  inis = A.ini B.ini     the configurations (relative to the sweep file's folder)
//            seeds = K, first_seed = S, steps = T (optional: [simulation] steps for every run)
//   [grid]   SECTION.KEY = v1 v2 …  the values of each swept key, as --set would give them
// The tasks are every (ini, grid point, seed), in a fixed order: INIs as
// listed, grid points with the last key varying fastest, seeds ascending.
// Shard K of N (0 ≤ K < N) runs the tasks whose index is K modulo N. Each task
// is one amm-experiment run of one seed, written to
//   OUT/runs/<ini stem>/<KEY=VALUE,…>/seed_<S>/   (its summary.json, config.ini, seed_<S>/…)
// and OUT/plan.json lists the whole sweep (every shard writes the same one).
// The merge reads the tasks' summary.json files from one or more such folders
// (each task exactly once) and writes sweep.csv, sweep.json and one PNG per
// swept key; what it writes depends only on the tasks' results, so the merge
// of N shards equals the local run byte for byte.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace amm::app
{
struct SweepKey
{
    std::string name;                 ///< "SECTION.KEY"
    std::vector<std::string> values;  ///< as written
};

struct SweepPlan
{
    std::string file;              ///< the sweep file, for messages
    std::vector<std::string> inis; ///< as written in [sweep] inis
    std::vector<std::string> ini_paths;  ///< resolved against the sweep file's folder
    std::vector<SweepKey> keys;    ///< [grid], in file order
    uint64_t first_seed = 1;
    size_t seeds = 1;
    long long steps = 0;           ///< 0: each INI's own [simulation] steps

    struct Task
    {
        size_t index = 0;
        size_t ini = 0;                  ///< into inis
        std::vector<size_t> point;       ///< value index per key
        uint64_t seed = 1;
        std::vector<std::string> sets;   ///< the --set assignments of the point (and steps)
        std::string dir;                 ///< runs/<ini stem>/<point>/seed_<S>
    };
    std::vector<Task> tasks() const;
    /// "KEY=VALUE,KEY=VALUE" of a point ("default" for an empty grid).
    std::string pointName(const std::vector<size_t>& point) const;
    nlohmann::json toJson() const;
};

/// Reads and checks a sweep file strictly: unknown sections and keys of
/// [sweep], repeated sections and keys, empty value lists, keys that are no
/// SECTION.KEY, and every INI with every value of every key (each loaded as
/// amm-experiment would load it) — errors name the sweep file, section and key.
SweepPlan readSweep(const std::string& path);

struct SweepOptions
{
    size_t jobs = 1;         ///< tasks run at once
    size_t shard = 0, shards = 1;
    bool plots = false;      ///< each task's per-seed PNGs
    bool merge_plots = true; ///< sweep_<KEY>.png when a local run (one shard) merges
};

/// Runs the tasks of `opt.shard`/`opt.shards` into `out` (OUT/plan.json,
/// OUT/runs/…); with one shard also merges (sweep.csv, sweep.json, PNGs).
void runSweep(const SweepPlan& plan, const SweepOptions& opt, const std::string& out);

/// Merges the tasks found under `dirs` into `out`: sweep.csv, sweep.json,
/// sweep_<KEY>.png per swept key. Throws InputError if the folders' plans
/// differ, a task is missing or found twice.
void mergeSweep(const std::vector<std::string>& dirs, const std::string& out, bool plots = true);

/// "K/N" → (K, N) with 0 ≤ K < N; InputError naming --shard otherwise.
std::pair<size_t, size_t> parseShard(const std::string& s);

}  // namespace amm::app
