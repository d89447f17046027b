// The one channel through which library code reports warnings and progress.
//
// Library code calls log::warn / log::info; it never writes to std::cerr
// itself. The default sink prints "warning: MESSAGE" (warnings) or MESSAGE
// (info) on stderr; an app installs its own sink (app::runApp prefixes the
// app's name), a test can capture the messages. Messages may come from
// several threads (amm-experiment --jobs): the sink is called under one lock,
// so lines never interleave and a sink need not be thread-safe itself.
#pragma once

#include <functional>
#include <iostream>
#include <mutex>
#include <string>
#include <utility>

namespace amm::log
{
enum class Level
{
    Info,
    Warning
};
using Sink = std::function<void(Level, const std::string&)>;

inline void defaultSink(Level level, const std::string& message)
{
    std::cerr << (level == Level::Warning ? "warning: " : "") << message << "\n";
}

/// The process-wide sink (one instance across the shared libraries).
inline Sink& sink()
{
    static Sink s = defaultSink;
    return s;
}

/// Installs `s` (an empty function restores the default); returns the previous sink.
inline Sink setSink(Sink s)
{
    Sink prev = std::move(sink());
    sink() = s ? std::move(s) : Sink(defaultSink);
    return prev;
}

/// The lock the sink is called under (one instance across the shared libraries).
inline std::mutex& sinkMutex()
{
    static std::mutex m;
    return m;
}

inline void warn(const std::string& message)
{
    std::lock_guard<std::mutex> lock(sinkMutex());
    sink()(Level::Warning, message);
}
inline void info(const std::string& message)
{
    std::lock_guard<std::mutex> lock(sinkMutex());
    sink()(Level::Info, message);
}

/// Restores the previous sink when it goes out of scope (tests).
class ScopedSink
{
   public:
    explicit ScopedSink(Sink s) : prev_(setSink(std::move(s))) {}
    ~ScopedSink() { setSink(std::move(prev_)); }
    ScopedSink(const ScopedSink&) = delete;
    ScopedSink& operator=(const ScopedSink&) = delete;

   private:
    Sink prev_;
};

}  // namespace amm::log
