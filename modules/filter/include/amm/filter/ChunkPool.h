// The particles' fixed partition into chunks, and the threads that work on
// the chunks ([filter] threads).
//
// Chunk c holds particles [c·kChunk, min((c+1)·kChunk, N)), whatever the
// number of threads: the filter draws each chunk's motion noise from the
// chunk's own random stream (Stream::FilterMotion, index c), and every
// reduction over particles is either per chunk then over the chunks in chunk
// order (the weights' sums, the estimate, the ESS, systematic resampling) or
// on one thread in particle order (the other resampling schemes), so the
// outputs are byte-identical for every thread count.
// With N ≤ kChunk there is one chunk, whose stream is the filter's single
// motion stream of before chunking: small filters draw exactly what they drew.
//
// std::thread workers (threads − 1 of them; the calling thread takes chunks
// too), started once per pool. One thread, or one chunk, runs inline: no lock,
// no wake-up. A filter step calls the pool a dozen times in a row, each call a
// few microseconds to a millisecond of work; a worker that blocked on the
// condition variable after each call would have to be woken by the kernel
// each time, and on this project's virtual machines that wake-up took longer
// than the call (measured: 2 threads no faster than 1 at N = 50 000). So an
// idle worker, and the caller waiting for the last chunk, first spin on an
// atomic counter for up to kSpin polls (≈ 0.1–0.3 ms) and only then block;
// notifying a condition variable nobody waits on costs no system call. Chunks
// are claimed in runs (a quarter of a thread's share per claim), one lock per
// run: with a lock per chunk a light pass over 50 000 particles took longer
// on 2 threads than on 1 (24 against 16 µs; 13 µs with runs).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace amm::filter
{
class ChunkPool
{
   public:
    /// Particles per chunk; fixed, so that outputs never depend on the threads.
    static constexpr size_t kChunk = 1024;
    static size_t chunks(size_t n) { return (n + kChunk - 1) / kChunk; }

    /// `threads` ≥ 1 threads in all (the caller's included).
    explicit ChunkPool(size_t threads = 1);
    ~ChunkPool();
    ChunkPool(const ChunkPool&) = delete;
    ChunkPool& operator=(const ChunkPool&) = delete;

    size_t threads() const { return workers_.size() + 1; }

    /// Calls fn(chunk, begin, end) for every chunk of [0, n), on the pool's
    /// threads; returns when all are done. If calls throw, the exception of the
    /// lowest chunk is rethrown (after every chunk has ended).
    template <class F>
    void forChunks(size_t n, F&& fn)
    {
        const size_t k = chunks(n);
        if (k <= 1 || workers_.empty())
        {
            for (size_t c = 0; c < k; ++c) fn(c, c * kChunk, std::min(n, (c + 1) * kChunk));
            return;
        }
        run(k, [&](size_t c) { fn(c, c * kChunk, std::min(n, (c + 1) * kChunk)); });
    }

   private:
    void run(size_t chunks, const std::function<void(size_t)>& job);
    void work();
    /// Takes chunks of the current job until none is left.
    void drain();

    /// Polls of an atomic counter before blocking on a condition variable.
    static constexpr int kSpin = 4000;

    std::vector<std::thread> workers_;
    std::mutex call_;  ///< one forChunks at a time (a pool shared by copies of a filter)
    std::mutex m_;     ///< guards job_, chunks_, next_, errors_; written counters below too
    std::condition_variable wake_, done_;
    const std::function<void(size_t)>* job_ = nullptr;
    size_t chunks_ = 0, next_ = 0;
    /// Written under m_, read without it while spinning.
    std::atomic<size_t> finished_{0}, generation_{0};
    std::atomic<bool> stop_{false};
    std::vector<std::exception_ptr> errors_;
};

}  // namespace amm::filter
