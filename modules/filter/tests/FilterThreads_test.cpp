// [filter] threads: the chunks of particles and their random streams, the
// pool that runs them, and outputs byte-identical whatever the thread count.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "TestWorld.h"
#include "amm/filter/ChunkPool.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/motion/OdometryModel.h"

using namespace amm;
using test::thesisWorld;

namespace
{
/// Ranges to the world's beacons, weighed in the filter's chunks.
class ChunkedRangeSensor : public filter::SensorModel
{
   public:
    ChunkedRangeSensor(std::vector<test::Beacon> b, double std_m) : beacons_(std::move(b)), k_(0.5 / (std_m * std_m)) {}
    void setObservation(std::vector<test::RangeMeasurement> m) { obs_ = std::move(m); }
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override
    {
        for (const auto& m : obs_)
            for (const auto& b : beacons_)
                if (b.id == m.beacon_id)
                    view.forChunks([&](size_t, size_t begin, size_t end) {
                        for (size_t i = begin; i < end; ++i)
                        {
                            const double e = std::hypot(view.particles.x[i] - b.x, view.particles.y[i] - b.y) - m.range_m;
                            loglik[i] -= k_ * e * e;
                        }
                    });
        return !obs_.empty();
    }

   private:
    std::vector<test::Beacon> beacons_;
    double k_;
    std::vector<test::RangeMeasurement> obs_;
};

struct Trace
{
    std::vector<double> x, y, yaw, logw, est, ess, evidence;
    std::vector<uint32_t> ancestors;
};

/// 30 steps of the thesis world with N particles on `threads` threads; every
/// particle, weight, ancestor and summary of every step.
Trace runWorld(size_t N, size_t threads, uint64_t seed = 4)
{
    const auto w = thesisWorld(30, 2.0, 9);
    filter::FilterConfig cfg;
    cfg.particles = N;
    cfg.threads = threads;
    cfg.keep_history = false;
    filter::ParticleFilter<motion::VelocityModel> pf(cfg, motion::VelocityNoise{}, seed);
    ChunkedRangeSensor sensor(w.beacons, 2.0);
    pf.initialize();
    Trace t;
    for (size_t k = 0; k < w.steps(); ++k)
    {
        sensor.setObservation(w.ranges[k]);
        const auto& st = pf.step(w.controls[k], {&sensor});
        const auto& ps = pf.particles();
        t.x.insert(t.x.end(), ps.x.begin(), ps.x.end());
        t.y.insert(t.y.end(), ps.y.begin(), ps.y.end());
        t.yaw.insert(t.yaw.end(), ps.yaw.begin(), ps.yaw.end());
        t.logw.insert(t.logw.end(), pf.logWeights().begin(), pf.logWeights().end());
        t.ancestors.insert(t.ancestors.end(), pf.ancestors().begin(), pf.ancestors().end());
        t.est.insert(t.est.end(), {st.estimate.x, st.estimate.y, st.estimate.yaw});
        t.ess.push_back(st.ess);
        t.evidence.push_back(pf.logEvidence());
    }
    return t;
}

bool bitwiseEqual(const std::vector<double>& a, const std::vector<double>& b)
{
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
}  // namespace

TEST(FilterThreads, OutputsAreByteIdenticalForOneTwoAndThreeThreads)
{
    // 5 000 particles: five chunks (four full, one of 904), so every thread
    // count splits them differently among its threads.
    const Trace one = runWorld(5000, 1), two = runWorld(5000, 2), three = runWorld(5000, 3);
    for (const Trace* t : {&two, &three})
    {
        EXPECT_TRUE(bitwiseEqual(one.x, t->x));
        EXPECT_TRUE(bitwiseEqual(one.y, t->y));
        EXPECT_TRUE(bitwiseEqual(one.yaw, t->yaw));
        EXPECT_TRUE(bitwiseEqual(one.logw, t->logw));
        EXPECT_EQ(one.ancestors, t->ancestors);
        EXPECT_TRUE(bitwiseEqual(one.est, t->est));
        EXPECT_TRUE(bitwiseEqual(one.ess, t->ess));
        EXPECT_TRUE(bitwiseEqual(one.evidence, t->evidence));
    }
    // It localises (the streams are working streams, not one stream repeated).
    const auto w = thesisWorld(30, 2.0, 9);
    const size_t T = w.steps();
    EXPECT_LT(std::hypot(one.est[3 * (T - 1)] - w.truth[T].x, one.est[3 * (T - 1) + 1] - w.truth[T].y), 5.0);
    // Another seed gives another run.
    EXPECT_FALSE(bitwiseEqual(one.x, runWorld(5000, 2, 5).x));
}

TEST(FilterThreads, EachChunkDrawsFromItsOwnStreamAndOneChunkFromTheFormerSingleStream)
{
    // Every particle at the same pose, no resampling: after one step the
    // poses are the noise alone. Chunk c must match M::sample of that chunk
    // with Rng::stream(seed, FilterMotion, c); chunk 0's is the stream the whole
    // set drew from before the filter had chunks.
    const size_t N = 2500;
    filter::FilterConfig cfg;
    cfg.particles = N;
    cfg.init = filter::FilterConfig::Init::Gaussian;
    cfg.init_std_xy_m = 0;
    cfg.init_std_yaw_deg = 0;
    cfg.resample_beta = 1e-12;
    cfg.threads = 2;
    cfg.keep_history = false;
    const uint64_t seed = 21;
    filter::ParticleFilter<motion::VelocityModel> pf(cfg, motion::VelocityNoise{}, seed);
    pf.initialize();
    motion::PoseArray expect = pf.particles();
    const motion::VelocityControl u{3.0, 0.1, 1.0};
    const auto q = motion::Proposal{motion::VelocityModel::proposalInflation(cfg.proposal_inflation_vw,
                                                                              cfg.proposal_inflation_g),
                                    cfg.proposal_mixture};
    std::vector<double> logw(N, 0.0);
    for (size_t c = 0; c < filter::ChunkPool::chunks(N); ++c)
    {
        Rng r = Rng::stream(seed, Stream::FilterMotion, c);
        motion::VelocityModel::sample(expect, u, motion::VelocityNoise{}, q, r, logw.data(), c * 1024,
                                      std::min(N, (c + 1) * 1024));
    }
    pf.step(u);
    EXPECT_TRUE(bitwiseEqual(pf.particles().x, expect.x));
    EXPECT_TRUE(bitwiseEqual(pf.particles().yaw, expect.yaw));
    // Chunks are distinct streams: chunk 1 does not repeat chunk 0's noise.
    EXPECT_NE(pf.particles().x[0], pf.particles().x[1024]);

    // One chunk (N <= 1024): the former single motion stream over the whole set.
    cfg.particles = 700;
    filter::ParticleFilter<motion::VelocityModel> small(cfg, motion::VelocityNoise{}, seed);
    small.initialize();
    motion::PoseArray before = small.particles();
    std::vector<double> lw(700, 0.0);
    Rng r = Rng::stream(seed, Stream::FilterMotion);
    motion::VelocityModel::sample(before, u, motion::VelocityNoise{}, q, r, lw.data());
    small.step(u);
    EXPECT_TRUE(bitwiseEqual(small.particles().x, before.x));
}

TEST(FilterThreads, OdometryModelIsByteIdenticalOnTwoThreads)
{
    const auto run = [](size_t threads) {
        filter::FilterConfig cfg;
        cfg.particles = 3000;
        cfg.threads = threads;
        cfg.keep_history = false;
        filter::ParticleFilter<motion::OdometryModel> pf(cfg, motion::OdometryNoise{}, 3);
        pf.initialize();
        for (int k = 0; k < 5; ++k) pf.step(motion::OdometryControl{0.5, 0.01, 0.05});
        return pf.particles().x;
    };
    EXPECT_TRUE(bitwiseEqual(run(1), run(2)));
}

TEST(ChunkPool, RunsEveryChunkOnceAndRethrowsTheLowestChunksError)
{
    filter::ChunkPool pool(3);
    EXPECT_EQ(pool.threads(), 3u);
    std::vector<std::atomic<int>> hits(10);
    const size_t n = 9 * filter::ChunkPool::kChunk + 5;
    for (int round = 0; round < 50; ++round)
        pool.forChunks(n, [&](size_t c, size_t b, size_t e) {
            EXPECT_EQ(b, c * filter::ChunkPool::kChunk);
            EXPECT_EQ(e, std::min(n, (c + 1) * filter::ChunkPool::kChunk));
            ++hits[c];
        });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 50);
    try
    {
        pool.forChunks(n, [&](size_t c, size_t, size_t) {
            if (c == 7 || c == 4) throw std::runtime_error("chunk " + std::to_string(c));
        });
        FAIL() << "no exception";
    }
    catch (const std::runtime_error& e)
    {
        EXPECT_STREQ(e.what(), "chunk 4");
    }
    // Still usable after an error.
    std::atomic<int> count{0};
    pool.forChunks(n, [&](size_t, size_t, size_t) { ++count; });
    EXPECT_EQ(count.load(), 10);
}
