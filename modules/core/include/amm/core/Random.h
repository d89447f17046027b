// The project's one random generator, and independent streams per purpose.
//
// xoshiro256+ (Blackman & Vigna 2018) for uniforms, Marsaglia's polar method
// for standard normals; inline, so the filter's inner loop pays no call (MRPT's
// out-of-line MT19937 cost ~40 % of a particle step under callgrind).
//
// Streams: Rng::stream(seed, purpose, index) seeds the state with splitmix64
// from a hash of (seed, purpose, index). The simulator, the filter's initial
// draw, its motion noise, its resampling, the smoother and EM each draw from
// their own stream, so the estimator never reuses the noise that made the
// data, and changing how many numbers one part draws leaves the others' draws
// as they were. The same seed still gives byte-identical outputs.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace amm
{
/// What a stream is for; part of its seed.
enum class Stream : uint64_t
{
    Simulation = 1,        ///< the simulated world (poses, ranges, controls)
    SonarSimulation = 2,   ///< the side-scan simulator (seabed, intensities, DVL)
    FilterInit = 3,        ///< the particle filter's initial draw
    FilterMotion = 4,      ///< the filter's motion noise (proposal)
    FilterResampling = 5,  ///< the filter's resampling
    Smoother = 6,          ///< backward simulation
    OnlineEm = 7,          ///< online EM's smoothing
    BatchEm = 8,           ///< batch EM's smoothing
    Benchmark = 9,         ///< benchmark worlds
    Test = 10,             ///< unit tests' own draws
    LaserSimulation = 11   ///< the laser world's range noise (its motion draws from Simulation)
};

class Rng
{
   public:
    explicit Rng(uint64_t seed = 1) { seedWith(seed); }

    /// The stream of `purpose` (and sub-stream `index`) for `seed`: distinct
    /// (seed, purpose, index) give independent, reproducible streams.
    static Rng stream(uint64_t seed, Stream purpose, uint64_t index = 0)
    {
        uint64_t h = mix(seed ^ 0x6a09e667f3bcc909ull);
        h = mix(h ^ (static_cast<uint64_t>(purpose) * 0x9e3779b97f4a7c15ull));
        h = mix(h ^ (index * 0xbb67ae8584caa73bull + 0x3c6ef372fe94f82bull));
        return Rng(h);
    }

    void seedWith(uint64_t seed)
    {
        for (auto& x : s_)
        {
            seed += 0x9e3779b97f4a7c15ull;  // splitmix64
            x = mix(seed);
        }
        has_spare_ = false;
    }

    uint64_t next()
    {
        const uint64_t r = s_[0] + s_[3];
        const uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = (s_[3] << 45) | (s_[3] >> 19);
        return r;
    }
    /// 32 random bits (the high half: xoshiro256+'s low bits are weaker).
    uint32_t next32() { return static_cast<uint32_t>(next() >> 32); }

    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    /// Uniform in [a, b).
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    /// Uniform index in [0, n), n ≤ 2³² (Lemire's multiply-shift; bias < n/2³²).
    uint32_t index(uint64_t n) { return static_cast<uint32_t>((static_cast<uint64_t>(next32()) * n) >> 32); }

    /// Standard normal (polar method; the second value of each pair is kept).
    double gaussian()
    {
        if (has_spare_)
        {
            has_spare_ = false;
            return spare_;
        }
        double u, v, s;
        do
        {
            u = 2.0 * uniform() - 1.0;
            v = 2.0 * uniform() - 1.0;
            s = u * u + v * v;
        } while (s >= 1.0 || s == 0.0);
        const double f = std::sqrt(-2.0 * std::log(s) / s);
        spare_ = v * f;
        has_spare_ = true;
        return u * f;
    }
    /// N(mean, std²).
    double gaussian(double mean, double std) { return mean + std * gaussian(); }

   private:
    static uint64_t mix(uint64_t z)
    {
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    uint64_t s_[4];
    double spare_ = 0;
    bool has_spare_ = false;
};

}  // namespace amm
