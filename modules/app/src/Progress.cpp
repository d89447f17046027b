#include "amm/app/Progress.h"

#include <cstdio>

#include "amm/core/Log.h"

namespace amm::app
{
namespace
{
std::string duration(double s)
{
    char b[32];
    if (s < 90)
        std::snprintf(b, sizeof b, "%.0f s", s);
    else if (s < 5400)
        std::snprintf(b, sizeof b, "%.1f min", s / 60);
    else
        std::snprintf(b, sizeof b, "%.1f h", s / 3600);
    return b;
}
}  // namespace

Progress::Progress(size_t total, double every_s)
    : total_(total), every_s_(every_s), start_(Clock::now()), last_(start_)
{
}

double Progress::elapsedSeconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

size_t Progress::done() const
{
    std::lock_guard<std::mutex> lock(mutex_);
    return done_;
}

void Progress::setLabel(std::string label)
{
    std::lock_guard<std::mutex> lock(mutex_);
    const auto id = std::this_thread::get_id();
    for (auto& [t, l] : labels_)
        if (t == id)
        {
            l = std::move(label);
            return;
        }
    labels_.emplace_back(id, std::move(label));
}

void Progress::clearLabel()
{
    std::lock_guard<std::mutex> lock(mutex_);
    const auto id = std::this_thread::get_id();
    for (auto it = labels_.begin(); it != labels_.end(); ++it)
        if (it->first == id)
        {
            labels_.erase(it);
            return;
        }
}

void Progress::advance(size_t n)
{
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += n;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < every_s_ || total_ == 0) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double share = static_cast<double>(done_) / static_cast<double>(total_);
    char b[96];
    std::snprintf(b, sizeof b, "%3.0f %% (%zu/%zu steps)", 100 * share, done_, total_);
    std::string label;
    for (const auto& [t, l] : labels_)
        if (!l.empty()) label += (label.empty() ? "" : "; ") + l;
    log::info((label.empty() ? std::string() : label + ": ") + b + ", " + duration(elapsed) + " elapsed" +
              (done_ > 0 && done_ < total_ ? ", about " + duration(elapsed / share - elapsed) + " left" : std::string()));
}

}  // namespace amm::app
