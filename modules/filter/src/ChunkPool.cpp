#include "amm/filter/ChunkPool.h"

#include <algorithm>

namespace amm::filter
{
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
        const size_t c = next_++;
        const auto* job = job_;
        lock.unlock();
        std::exception_ptr err;
        try
        {
            (*job)(c);
        }
        catch (...)
        {
            err = std::current_exception();
        }
        lock.lock();
        if (err) errors_[c] = err;
        if (++finished_ == chunks_) done_.notify_all();
    }
}

void ChunkPool::work()
{
    size_t seen = 0;
    for (;;)
    {
        {
            std::unique_lock<std::mutex> lock(m_);
            wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
            if (stop_) return;
            seen = generation_;
        }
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
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [&] { return finished_ == chunks_; });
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
