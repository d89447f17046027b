// An interrupted run never damages the previous complete output: amm-experiment
// with many seeds is sent SIGINT after about a second, over an output folder
// holding a previous complete run.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace
{
std::string slurp(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

/// Runs argv[0] with argv, stderr to `log`; returns the pid.
pid_t spawn(const std::vector<std::string>& args, const std::string& log)
{
    const pid_t pid = ::fork();
    if (pid == 0)
    {
        std::vector<char*> argv;
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        if (FILE* f = std::freopen(log.c_str(), "w", stderr)) (void)f;
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    return pid;
}

int waitExit(pid_t pid)
{
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);  // killed: -signal
}
}  // namespace

TEST(AppRobustness, SigintKeepsThePreviousCompleteOutputAndLeavesNoPartialFiles)
{
    const std::string bin = std::string(AMM_BINARY_DIR) + "/bin/amm-experiment";
    const std::string ini = std::string(AMM_SOURCE_DIR) + "/ini/thesis_4_2_case1.ini";
    const fs::path out = fs::temp_directory_path() / ("amm-sigint-" + std::to_string(::getpid()));
    fs::remove_all(out);
    const std::string log = out.string() + ".log";

    // A previous complete run (short, one seed).
    const pid_t first = spawn({bin, ini, "--out", out.string(), "--no-plots", "--set", "simulation.steps=80"}, log);
    ASSERT_EQ(waitExit(first), 0) << slurp(log);
    ASSERT_TRUE(fs::exists(out / "summary.json"));
    std::map<fs::path, std::string> before;
    for (const auto& e : fs::recursive_directory_iterator(out))
        if (e.is_regular_file()) before[e.path()] = slurp(e.path());

    // A long run over it, interrupted.
    const pid_t run = spawn({bin, ini, "--out", out.string(), "--seeds", "50", "--no-plots"}, log);
    // Interrupt it once it has staged outputs (config.ini.partial-PID is the
    // first), and about a second into the run.
    auto hasPartial = [&] {
        for (const auto& e : fs::recursive_directory_iterator(out))
            if (e.path().filename().string().find(".partial-") != std::string::npos) return true;
        return false;
    };
    const auto t0 = std::chrono::steady_clock::now();
    while (!hasPartial() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(hasPartial()) << "the run staged nothing within 60 s; " << slurp(log);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    ASSERT_EQ(::kill(run, SIGINT), 0);
    EXPECT_EQ(waitExit(run), 130) << "expected exit(130) from the handler; " << slurp(log);

    // Every file of the previous run is intact, byte for byte; nothing partial is left.
    for (const auto& [p, content] : before)
    {
        ASSERT_TRUE(fs::exists(p)) << p;
        EXPECT_EQ(slurp(p), content) << p << " changed";
    }
    for (const auto& e : fs::recursive_directory_iterator(out))
        EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
    fs::remove_all(out);
    fs::remove(log);
}
