#include "amm/io/OutputDir.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "amm/config/InputError.h"

namespace fs = std::filesystem;

namespace amm::io
{
namespace
{
// Interrupted runs (SIGINT, SIGTERM): every staged temporary file of every live
// OutputDir is in this table; the handler unlinks them (async-signal-safe) and
// exits with 128 + signal, so a ^C leaves the previous complete outputs and no
// *.partial-PID files. Final files are only ever produced by rename().
constexpr int kMaxStaged = 4096;
std::atomic<char*> g_staged[kMaxStaged];

void onSignal(int sig)
{
    for (auto& slot : g_staged)
        if (char* p = slot.load()) ::unlink(p);
    ::_exit(128 + sig);
}

void installHandlers()
{
    static const bool installed = [] {
        for (int sig : {SIGINT, SIGTERM})
        {
            struct sigaction old{};
            ::sigaction(sig, nullptr, &old);
            if (old.sa_handler == SIG_IGN) continue;  // e.g. started with nohup / in the background of sh
            struct sigaction sa{};
            sa.sa_handler = onSignal;
            sigemptyset(&sa.sa_mask);
            ::sigaction(sig, &sa, nullptr);
        }
        return true;
    }();
    (void)installed;
}

void track(const std::string& tmp)
{
    char* p = ::strdup(tmp.c_str());
    for (auto& slot : g_staged)
    {
        char* expected = nullptr;
        if (slot.compare_exchange_strong(expected, p)) return;
    }
    std::free(p);  // table full: that file is still removed by ~OutputDir, just not on a signal
}

void untrack(const std::string& tmp)
{
    for (auto& slot : g_staged)
    {
        char* p = slot.load();
        if (p && tmp == p && slot.compare_exchange_strong(p, nullptr))
        {
            std::free(p);
            return;
        }
    }
}
}  // namespace

OutputDir::OutputDir(std::string dir) : dir_(std::move(dir))
{
    installHandlers();
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec || !fs::is_directory(dir_))
        throw InputError(dir_ + ": cannot create output folder (" + ec.message() + ")");
    if (::access(dir_.c_str(), W_OK) != 0) throw InputError(dir_ + ": output folder is not writable");
}

OutputDir::~OutputDir()
{
    std::lock_guard<std::mutex> lock(mutex_);
    if (committed_) return;
    std::error_code ec;
    for (const auto& [tmp, final] : staged_)
    {
        fs::remove(tmp, ec);
        untrack(tmp);
    }
}

std::string OutputDir::stage(const std::string& name)
{
    const fs::path final = fs::path(dir_) / name;
    std::error_code ec;
    fs::create_directories(final.parent_path(), ec);
    if (ec) throw InputError(final.parent_path().string() + ": cannot create folder (" + ec.message() + ")");
    const std::string tmp = final.string() + ".partial-" + std::to_string(::getpid());
    std::lock_guard<std::mutex> lock(mutex_);
    staged_.emplace_back(tmp, final.string());
    track(tmp);
    return tmp;
}

std::string OutputDir::stagedPath(const std::string& name) const
{
    const std::string final = (fs::path(dir_) / name).string();
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [tmp, f] : staged_)
        if (f == final) return tmp;
    throw std::logic_error("OutputDir: " + name + " was not staged");
}

void OutputDir::discard(const std::string& name)
{
    const std::string final = (fs::path(dir_) / name).string();
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = staged_.begin(); it != staged_.end(); ++it)
        if (it->second == final)
        {
            std::error_code ec;
            fs::remove(it->first, ec);
            untrack(it->first);
            staged_.erase(it);
            return;
        }
}

void OutputDir::write(const std::string& name, const std::string& content)
{
    const std::string tmp = stage(name);
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << content;
    f.close();
    if (!f) throw InputError(tmp + ": cannot write output file");
}

template <class Pick>
void OutputDir::commitWhere(Pick pick)
{
    std::lock_guard<std::mutex> lock(mutex_);
    // summary.json last: its presence marks a complete run (or part).
    std::stable_partition(staged_.begin(), staged_.end(), [](const auto& p) {
        return fs::path(p.second).filename() != "summary.json";
    });
    std::vector<std::pair<std::string, std::string>> rest;
    for (const auto& [tmp, final] : staged_)
    {
        if (!pick(final))
        {
            rest.emplace_back(tmp, final);
            continue;
        }
        std::error_code ec;
        fs::rename(tmp, final, ec);
        if (ec) throw InputError(final + ": cannot move output into place (" + ec.message() + ")");
        untrack(tmp);
    }
    staged_ = std::move(rest);
}

void OutputDir::commit()
{
    commitWhere([](const std::string&) { return true; });
    std::lock_guard<std::mutex> lock(mutex_);
    committed_ = true;
}

void OutputDir::commitFolder(const std::string& folder)
{
    const std::string prefix = (fs::path(dir_) / folder).string();
    commitWhere([&](const std::string& final) { return final.rfind(prefix, 0) == 0; });
}

}  // namespace amm::io
