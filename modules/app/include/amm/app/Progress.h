// Progress of a long run on stderr (through amm::log): at most one line every
// few seconds, with the share done, the time elapsed and an estimate of the
// time left. Work is counted in units (filter steps); a label says where the
// run is (seed 3/20, adaptive).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace amm::app
{
class Progress
{
   public:
    /// `total` units of work in all; a line at most every `every_s` seconds.
    explicit Progress(size_t total, double every_s = 5.0);
    /// What is running now, shown in the next lines (e.g. "seed 3/20, adaptive").
    void setLabel(std::string label) { label_ = std::move(label); }
    /// `n` more units done; prints a line if `every_s` has passed since the last.
    void advance(size_t n = 1);
    size_t done() const { return done_; }
    double elapsedSeconds() const;

   private:
    using Clock = std::chrono::steady_clock;
    size_t total_, done_ = 0;
    double every_s_;
    std::string label_;
    Clock::time_point start_, last_;
};

}  // namespace amm::app
