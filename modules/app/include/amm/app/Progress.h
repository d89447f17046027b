// Progress of a long run on stderr (through amm::log): at most one line every
// few seconds, with the share done, the time elapsed and an estimate of the
// time left. Work is counted in units (filter steps); a label says where the
// run is (seed 3/20, adaptive). Thread-safe: with seeds run in parallel
// (amm-experiment --jobs) every thread sets its own label, a line counts the
// units of all of them and names what each thread is running, and the time
// left is the remaining share at the throughput so far.
#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace amm::app
{
class Progress
{
   public:
    /// `total` units of work in all; a line at most every `every_s` seconds.
    explicit Progress(size_t total, double every_s = 5.0);
    /// What the calling thread runs now, shown in the next lines (e.g. "seed 3/20, adaptive").
    void setLabel(std::string label);
    /// The calling thread runs nothing any more (its label leaves the lines).
    void clearLabel();
    /// `n` more units done; prints a line if `every_s` has passed since the last.
    void advance(size_t n = 1);
    size_t done() const;
    double elapsedSeconds() const;

   private:
    using Clock = std::chrono::steady_clock;
    mutable std::mutex mutex_;
    size_t total_, done_ = 0;
    double every_s_;
    std::vector<std::pair<std::thread::id, std::string>> labels_;  ///< in the order the threads first set one
    Clock::time_point start_, last_;
};

}  // namespace amm::app
