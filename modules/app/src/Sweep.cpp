#include "amm/app/Sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "amm/app/Experiment.h"
#include "amm/app/Plots.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/Statistics.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/io/OutputDir.h"

namespace fs = std::filesystem;

namespace amm::app
{
namespace
{
std::vector<std::string> splitWords(const std::string& s)
{
    std::vector<std::string> out;
    std::istringstream in(s);
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

/// A name usable as one folder: characters other than [A-Za-z0-9._=+,-] become '_'.
std::string folderSafe(std::string s)
{
    for (char& c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '=' || c == '+' ||
              c == ',' || c == '-'))
            c = '_';
    return s;
}

std::string csvNumber(double x) { return std::isfinite(x) ? config::formatDouble(x) : std::string(); }

std::string readFile(const std::string& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
}  // namespace

std::pair<size_t, size_t> parseShard(const std::string& s)
{
    const auto slash = s.find('/');
    const auto bad = [&] {
        return InputError("--shard " + s + ": expected K/N with 0 <= K < N (e.g. --shard $SLURM_ARRAY_TASK_ID/4)");
    };
    if (slash == std::string::npos) throw bad();
    const std::string a = s.substr(0, slash), b = s.substr(slash + 1);
    if (a.empty() || b.empty() || a.find_first_not_of("0123456789") != std::string::npos ||
        b.find_first_not_of("0123456789") != std::string::npos || a.size() > 9 || b.size() > 9)
        throw bad();
    const size_t k = std::stoul(a), n = std::stoul(b);
    if (n == 0 || k >= n) throw bad();
    return {k, n};
}

std::string SweepPlan::pointName(const std::vector<size_t>& point) const
{
    if (keys.empty()) return "default";
    std::string s;
    for (size_t i = 0; i < keys.size(); ++i) s += (i ? "," : "") + keys[i].name + "=" + keys[i].values[point[i]];
    return s;
}

std::vector<SweepPlan::Task> SweepPlan::tasks() const
{
    std::vector<Task> out;
    size_t points = 1;
    for (const auto& k : keys) points *= k.values.size();
    for (size_t ini = 0; ini < inis.size(); ++ini)
        for (size_t p = 0; p < points; ++p)
        {
            // The odometer: the last key varies fastest.
            std::vector<size_t> point(keys.size());
            size_t rest = p;
            for (size_t i = keys.size(); i-- > 0;)
            {
                point[i] = rest % keys[i].values.size();
                rest /= keys[i].values.size();
            }
            for (size_t s = 0; s < seeds; ++s)
            {
                Task t;
                t.index = out.size();
                t.ini = ini;
                t.point = point;
                t.seed = first_seed + s;
                for (size_t i = 0; i < keys.size(); ++i) t.sets.push_back(keys[i].name + "=" + keys[i].values[point[i]]);
                if (steps > 0) t.sets.push_back("simulation.steps=" + std::to_string(steps));
                t.dir = "runs/" + folderSafe(fs::path(inis[ini]).stem().string()) + "/" + folderSafe(pointName(point)) +
                        "/seed_" + std::to_string(t.seed);
                out.push_back(std::move(t));
            }
        }
    return out;
}

nlohmann::json SweepPlan::toJson() const
{
    nlohmann::json j;
    j["sweep"] = fs::path(file).filename().string();
    j["inis"] = inis;
    j["first_seed"] = first_seed;
    j["seeds"] = seeds;
    j["steps"] = steps;
    j["grid"] = nlohmann::json::array();
    for (const auto& k : keys) j["grid"].push_back({{"key", k.name}, {"values", k.values}});
    return j;
}

namespace
{
/// `keys` of [grid] in the order the file lists them (MRPT's parser sorts them).
std::vector<std::string> gridKeysInFileOrder(const std::string& path, std::vector<std::string> keys)
{
    std::vector<std::string> order;
    std::istringstream in(readFile(path));
    bool grid = false;
    for (std::string line; std::getline(in, line);)
    {
        const auto b = line.find_first_not_of(" \t\r");
        if (b == std::string::npos || line[b] == '#' || line[b] == ';') continue;
        if (line[b] == '[')
        {
            const auto e = line.find(']', b);
            grid = e != std::string::npos && line.substr(b + 1, e - b - 1) == "grid";
            continue;
        }
        const auto eq = line.find('=', b);
        if (!grid || eq == std::string::npos) continue;
        std::string k = line.substr(b, eq - b);
        k.erase(k.find_last_not_of(" \t") + 1);
        order.push_back(k);
    }
    const auto pos = [&](const std::string& k) {
        const auto it = std::find(order.begin(), order.end(), k);
        return it == order.end() ? order.size() : static_cast<size_t>(it - order.begin());
    };
    std::stable_sort(keys.begin(), keys.end(), [&](const auto& a, const auto& b) { return pos(a) < pos(b); });
    return keys;
}
}  // namespace

SweepPlan readSweep(const std::string& path)
{
    config::IniReader ini(path);
    SweepPlan plan;
    plan.file = path;
    if (!ini.hasSection("sweep"))
        throw InputError(path + ": no [sweep] section (expected [sweep] inis = A.ini ... and [grid] SECTION.KEY = values)");
    ini.claimSection("sweep");
    ini.claimSection("grid");
    const std::string inis = ini.getString("sweep", "inis", "");
    plan.inis = splitWords(inis);
    if (plan.inis.empty()) ini.fail("sweep", "inis", inis, "expected one or more configuration files");
    plan.seeds = static_cast<size_t>(ini.getInt("sweep", "seeds", 1, 1, 100000));
    plan.first_seed = static_cast<uint64_t>(ini.getInt("sweep", "first_seed", 1, 0, 1LL << 53));
    plan.steps = ini.getInt("sweep", "steps", 0, 0, 10'000'000);
    if (ini.hasSection("grid"))
        for (const auto& key : gridKeysInFileOrder(path, ini.keys("grid")))
        {
            const std::string raw = ini.getString("grid", key, "");
            const auto dot = key.find('.');
            if (dot == std::string::npos || dot == 0 || dot + 1 == key.size() || key.find('.', dot + 1) != std::string::npos)
                ini.fail("grid", key, raw, "expected a key SECTION.KEY (as --set SECTION.KEY=VALUE takes it)");
            SweepKey k{key, splitWords(raw)};
            if (k.values.empty()) ini.fail("grid", key, raw, "expected one or more values separated by spaces");
            std::set<std::string> seen;
            for (const auto& v : k.values)
                if (!seen.insert(v).second) ini.fail("grid", key, raw, "value " + v + " appears twice");
            if (key == "simulation.seed")
                ini.fail("grid", key, raw, "the seeds are [sweep] first_seed and seeds, not a grid key");
            plan.keys.push_back(std::move(k));
        }
    ini.checkUnknown();
    const fs::path base = fs::path(path).parent_path();
    std::set<std::string> stems;
    for (const auto& i : plan.inis)
    {
        const fs::path p = fs::path(i).is_absolute() ? fs::path(i) : base / i;
        plan.ini_paths.push_back(p.string());
        if (!stems.insert(folderSafe(fs::path(i).stem().string())).second)
            ini.fail("sweep", "inis", inis, "two files named " + fs::path(i).stem().string() + " (their runs would share a folder)");
        if (!fs::is_regular_file(p)) ini.fail("sweep", "inis", inis, p.string() + ": cannot open configuration file");
    }
    // Every configuration with every grid point, loaded as the runs will load
    // it: a value the configuration refuses is an error now, naming the sweep
    // file and the grid key, not an hour into the run.
    std::set<std::string> dirs;
    for (const auto& t : plan.tasks())
    {
        if (!dirs.insert(t.dir).second)
            throw InputError(path + ": two grid points share the folder " + t.dir + " (values that differ only in characters other than letters, digits and ._=+,-)");
        if (t.seed != plan.first_seed) continue;
        try
        {
            (void)loadProjectConfig(plan.ini_paths[t.ini], t.sets);
        }
        catch (const InputError& e)
        {
            throw InputError(path + ": [grid] " + plan.pointName(t.point) + " with " + plan.inis[t.ini] + ": " + e.what());
        }
    }
    return plan;
}

namespace
{
/// Runs one task into OUT/<task.dir>/ (an amm-experiment run of one seed).
void runTask(const SweepPlan& plan, const SweepPlan::Task& t, const SweepOptions& opt, const std::string& out)
{
    const auto cfg = loadProjectConfig(plan.ini_paths[t.ini], t.sets);
    ExperimentOptions eo;
    eo.first_seed = t.seed;
    eo.seeds = 1;
    eo.plots = opt.plots;
    eo.jobs = 1;
    io::OutputDir o((fs::path(out) / t.dir).string());
    o.write("config.ini", cfg.effectiveIni(t.seed));
    runExperiment(cfg, eo, o);
    o.commit();
}
}  // namespace

void runSweep(const SweepPlan& plan, const SweepOptions& opt, const std::string& out)
{
    std::vector<SweepPlan::Task> mine;
    for (const auto& t : plan.tasks())
        if (t.index % opt.shards == opt.shard) mine.push_back(t);
    {
        io::OutputDir top(out);
        top.write("plan.json", plan.toJson().dump(2) + "\n");
        top.commit();
    }
    const size_t total = plan.tasks().size();
    log::info("shard " + std::to_string(opt.shard) + "/" + std::to_string(opt.shards) + ": " +
              std::to_string(mine.size()) + " of " + std::to_string(total) + " tasks, " + std::to_string(opt.jobs) +
              " at once");
    // Tasks on `jobs` threads, each taking the next task not yet started; a
    // task writes only its own folder.
    std::vector<std::exception_ptr> errors(mine.size());
    std::atomic<size_t> next{0}, finished{0};
    std::atomic<bool> failed{false};
    const auto worker = [&] {
        while (!failed)
        {
            const size_t i = next++;
            if (i >= mine.size()) break;
            const auto& t = mine[i];
            try
            {
                runTask(plan, t, opt, out);
                log::info("task " + std::to_string(t.index + 1) + "/" + std::to_string(total) + " done (" +
                          std::to_string(++finished) + " of " + std::to_string(mine.size()) + " in this shard): " +
                          t.dir);
            }
            catch (...)
            {
                errors[i] = std::current_exception();
                failed = true;
            }
        }
    };
    const size_t jobs = std::max<size_t>(1, std::min(opt.jobs, mine.size()));
    if (jobs == 1)
        worker();
    else
    {
        std::vector<std::thread> pool;
        for (size_t k = 0; k < jobs; ++k) pool.emplace_back(worker);
        for (auto& th : pool) th.join();
    }
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
    if (opt.shards == 1) mergeSweep({out}, out, opt.merge_plots);
}

namespace
{
/// The plan the shards ran (plan.json of each folder; they must agree).
SweepPlan readMergedPlan(const std::vector<std::string>& dirs, nlohmann::json& planJs)
{
    // The plans must agree: they are the sweep each shard ran.
    std::string planFrom;
    for (const auto& d : dirs)
    {
        const std::string p = (fs::path(d) / "plan.json").string();
        if (!fs::is_regular_file(p)) throw InputError(p + ": not found (is " + d + " a folder amm-sweep wrote?)");
        nlohmann::json j;
        try
        {
            j = nlohmann::json::parse(readFile(p));
        }
        catch (const std::exception& e)
        {
            throw InputError(p + ": not a plan amm-sweep wrote (" + e.what() + ")");
        }
        if (planFrom.empty())
        {
            planJs = j;
            planFrom = p;
        }
        else if (j != planJs)
            throw InputError(p + ": another sweep than " + planFrom + " (the folders must be shards of one sweep)");
    }
    SweepPlan plan;
    try
    {
        plan.file = planJs.at("sweep").get<std::string>();
        plan.inis = planJs.at("inis").get<std::vector<std::string>>();
        plan.first_seed = planJs.at("first_seed").get<uint64_t>();
        plan.seeds = planJs.at("seeds").get<size_t>();
        plan.steps = planJs.at("steps").get<long long>();
        for (const auto& k : planJs.at("grid"))
            plan.keys.push_back({k.at("key").get<std::string>(), k.at("values").get<std::vector<std::string>>()});
    }
    catch (const nlohmann::json::exception& e)
    {
        throw InputError(planFrom + ": not a plan amm-sweep wrote (" + e.what() + ")");
    }
    return plan;
}

/// Every task's per-seed summary, exactly once over the folders.
std::vector<nlohmann::json> readTaskResults(const std::vector<SweepPlan::Task>& tasks, const std::vector<std::string>& dirs)
{
    std::vector<nlohmann::json> results(tasks.size());
    std::vector<std::string> missing;
    for (const auto& t : tasks)
    {
        std::string found;
        for (const auto& d : dirs)
        {
            const std::string p = (fs::path(d) / t.dir / "summary.json").string();
            if (!fs::is_regular_file(p)) continue;
            if (!found.empty() && fs::equivalent(fs::path(found), fs::path(p))) continue;  // the same folder twice
            if (!found.empty()) throw InputError(p + ": task " + t.dir + " is also in " + found + " (merge each shard once)");
            found = p;
        }
        if (found.empty())
        {
            missing.push_back(t.dir);
            continue;
        }
        try
        {
            const auto j = nlohmann::json::parse(readFile(found));
            results[t.index] = j.at("per_seed").at(0);
        }
        catch (const std::exception& e)
        {
            throw InputError(found + ": not a summary amm-experiment wrote (" + e.what() + ")");
        }
    }
    if (!missing.empty())
    {
        std::string list;
        for (size_t i = 0; i < missing.size() && i < 5; ++i) list += (i ? ", " : "") + missing[i];
        throw InputError(std::to_string(missing.size()) + " of " + std::to_string(tasks.size()) +
                         " tasks have no summary.json in the folders given (" + list +
                         (missing.size() > 5 ? ", ..." : "") + "): a shard failed or is still running");
    }
    return results;
}

/// The metrics: each mode's RMSEs and the learned ÷ true effective variance of
/// each channel, per seed, as amm-experiment's per_seed holds them.
std::vector<std::string> sweepMetrics(const nlohmann::json& r0)
{
    std::vector<std::string> metrics;
    for (const char* m : {"static", "adaptive", "oracle", "dead_reckoning"})
        if (r0.contains("modes") && r0["modes"].contains(m))
            for (const char* e : {"rmse_xy", "rmse_after_change", "rmse_last_half"})
                if (r0["modes"][m].contains(e)) metrics.push_back(std::string(m) + "." + e);
    if (r0.contains("effective_variance"))
        for (const auto& [c, v] : r0["effective_variance"].items()) metrics.push_back("effective_variance." + c + ".ratio");
    return metrics;
}

/// One metric ("MODE.rmse_…" or "effective_variance.C.ratio") of one seed's summary; NaN if null.
double metricValue(const nlohmann::json& r, const std::string& metric)
{
    const auto a = metric.find('.'), b = metric.find('.', a + 1);
    const nlohmann::json* v = nullptr;
    if (metric.rfind("effective_variance.", 0) == 0)
        v = &r.at("effective_variance").at(metric.substr(a + 1, b - a - 1)).at("ratio");
    else
        v = &r.at("modes").at(metric.substr(0, a)).at(metric.substr(a + 1));
    return v->is_number() ? v->get<double>() : NAN;
}

/// The plot spec of one figure per swept key: each mode's RMSE after the change
/// against the key's values, median and quartiles over every run with that value.
nlohmann::json sweepPlotSpec(const SweepPlan& plan, const std::vector<SweepPlan::Task>& tasks,
                             const std::vector<nlohmann::json>& results, const std::vector<std::string>& metrics,
                             std::vector<std::string>& pngs)
{
    nlohmann::json spec;
    spec["kind"] = "sweep";
    spec["title"] = plan.file;
    spec["keys"] = nlohmann::json::array();
    for (size_t k = 0; k < plan.keys.size(); ++k)
    {
        nlohmann::json kj;
        kj["key"] = plan.keys[k].name;
        kj["values"] = plan.keys[k].values;
        kj["png"] = "sweep_" + folderSafe(plan.keys[k].name) + ".png";
        for (const char* m : {"static", "adaptive", "oracle"})
        {
            const std::string metric = std::string(m) + ".rmse_after_change";
            if (std::find(metrics.begin(), metrics.end(), metric) == metrics.end()) continue;
            nlohmann::json series = nlohmann::json::array();
            for (size_t v = 0; v < plan.keys[k].values.size(); ++v)
            {
                std::vector<double> xs;
                for (const auto& t : tasks)
                    if (t.point[k] == v)
                    {
                        const double x = metricValue(results[t.index], metric);
                        if (std::isfinite(x)) xs.push_back(x);
                    }
                series.push_back(stat(xs));
            }
            kj["modes"][m] = series;
        }
        pngs.push_back(kj["png"]);
        spec["keys"].push_back(kj);
    }
    return spec;
}
}  // namespace

void mergeSweep(const std::vector<std::string>& dirs, const std::string& out, bool plots)
{
    if (dirs.empty()) throw InputError("--merge: expected one or more sweep folders");
    nlohmann::json planJs;
    const SweepPlan plan = readMergedPlan(dirs, planJs);
    const auto tasks = plan.tasks();
    const std::vector<nlohmann::json> results = readTaskResults(tasks, dirs);
    const std::vector<std::string> metrics = sweepMetrics(results.front());
    // Grid points in task order; seeds within each.
    nlohmann::json points = nlohmann::json::array();
    std::string csv = "ini";
    for (const auto& k : plan.keys) csv += "," + k.name;
    csv += ",seeds";
    for (const auto& m : metrics) csv += "," + m + "_median," + m + "_q25," + m + "_q75";
    csv += "\n";
    for (size_t i = 0; i < tasks.size(); i += plan.seeds)
    {
        const auto& t = tasks[i];
        nlohmann::json pj;
        pj["ini"] = plan.inis[t.ini];
        pj["values"] = nlohmann::json::object();
        for (size_t k = 0; k < plan.keys.size(); ++k) pj["values"][plan.keys[k].name] = plan.keys[k].values[t.point[k]];
        pj["seeds"] = plan.seeds;
        csv += plan.inis[t.ini];
        for (size_t k = 0; k < plan.keys.size(); ++k) csv += "," + plan.keys[k].values[t.point[k]];
        csv += "," + std::to_string(plan.seeds);
        for (const auto& m : metrics)
        {
            std::vector<double> v;
            for (size_t s = 0; s < plan.seeds; ++s)
            {
                const double x = metricValue(results[i + s], m);
                if (std::isfinite(x)) v.push_back(x);
            }
            const auto st = stat(v);
            pj["metrics"][m] = st;
            for (const char* q : {"median", "q25", "q75"})
                csv += "," + csvNumber(st[q].is_number() ? st[q].get<double>() : NAN);
        }
        csv += "\n";
        points.push_back(std::move(pj));
    }
    nlohmann::json sj;
    sj["app"] = "amm-sweep";
    sj["plan"] = planJs;
    sj["tasks"] = tasks.size();
    sj["metrics"] = metrics;
    sj["points"] = points;
    io::OutputDir o(out);
    o.write("sweep.csv", csv);
    // One figure per swept key: each mode's RMSE after the change against the
    // key's values, median and quartiles over every run with that value (all
    // seeds, INIs and values of the other keys).
    if (plots && !plan.keys.empty())
    {
        std::vector<std::string> pngs;
        const nlohmann::json spec = sweepPlotSpec(plan, tasks, results, metrics, pngs);
        runPlots(spec, pngs, "", o);
    }
    o.write("sweep.json", sj.dump(2) + "\n");
    o.commit();
    log::info("merged " + std::to_string(tasks.size()) + " tasks (" + std::to_string(points.size()) +
              " grid points) into " + (fs::path(out) / "sweep.csv").string());
}

}  // namespace amm::app
