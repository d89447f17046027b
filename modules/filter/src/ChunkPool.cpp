#include "amm/filter/ChunkPool.h"

#include <algorithm>
#include <utility>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define AMM_CPU_PAUSE() _mm_pause()
#else
#define AMM_CPU_PAUSE() std::this_thread::yield()
#endif

namespace amm::filter
{
namespace
{
/// Polls `ready` up to `spins` times; true as soon as it holds.
template <class Ready>
bool spinUntil(int spins, Ready&& ready)
{
    for (int i = 0; i < spins; ++i)
    {
        if (ready()) return true;
        AMM_CPU_PAUSE();
    }
    return ready();
}
}  // namespace

ChunkPool::ChunkPool(size_t threads)
{
    for (size_t t = 1; t < threads; ++t) workers_.emplace_back([this] { work(); });
}

ChunkPool::~ChunkPool()
{
    {
        std::lock_guard<std::mutex> lock(m_);
        stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
}

void ChunkPool::drain()
{
    std::unique_lock<std::mutex> lock(m_);
    while (job_ && next_ < chunks_)
    {
        // A run of chunks per claim (a quarter of a thread's share): one lock
        // per run instead of per chunk. Which thread runs a chunk never changes
        // what the chunk computes.
        const size_t grain = std::max<size_t>(1, chunks_ / (4 * threads()));
        const size_t first = next_, last = std::min(chunks_, next_ + grain);
        next_ = last;
        const auto* job = job_;
        lock.unlock();
        std::vector<std::pair<size_t, std::exception_ptr>> errs;
        for (size_t c = first; c < last; ++c)
        {
            try
            {
                (*job)(c);
            }
            catch (...)
            {
                errs.emplace_back(c, std::current_exception());
            }
        }
        lock.lock();
        for (auto& [c, e] : errs) errors_[c] = e;
        if (finished_.fetch_add(last - first) + (last - first) == chunks_) done_.notify_all();
    }
}

void ChunkPool::work()
{
    size_t seen = 0;
    for (;;)
    {
        const auto ready = [&] { return stop_.load() || generation_.load() != seen; };
        if (!spinUntil(kSpin, ready))
        {
            std::unique_lock<std::mutex> lock(m_);
            wake_.wait(lock, ready);
        }
        if (stop_) return;
        seen = generation_;
        drain();
    }
}

void ChunkPool::run(size_t chunks, const std::function<void(size_t)>& job)
{
    std::lock_guard<std::mutex> call(call_);
    {
        std::lock_guard<std::mutex> lock(m_);
        job_ = &job;
        chunks_ = chunks;
        next_ = finished_ = 0;
        errors_.assign(chunks, nullptr);
        ++generation_;
    }
    wake_.notify_all();
    drain();
    // chunks_ cannot change before this call returns (call_ is held).
    const auto all_done = [&] { return finished_.load() == chunks_; };
    spinUntil(kSpin, all_done);
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, all_done);
    job_ = nullptr;
    for (const auto& e : errors_)
        if (e)
        {
            const auto first = e;
            lock.unlock();
            std::rethrow_exception(first);
        }
}

}  // namespace amm::filter
