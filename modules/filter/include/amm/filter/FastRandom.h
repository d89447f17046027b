// Fast, reproducible random numbers for the filter's inner loop.
//
// xoshiro256+ (Blackman & Vigna 2018) for uniforms and Marsaglia's polar method
// for standard normals. MRPT's CRandomGenerator (MT19937, out of line) cost
// ~40 % of a particle step (callgrind, amm-bench); this generator is inline.
// Seeded with splitmix64, so every seed gives its own reproducible stream.
#pragma once

#include <cmath>
#include <cstdint>

namespace amm::filter
{
class FastRandom
{
   public:
    explicit FastRandom(uint64_t seed = 1) { seedWith(seed); }

    void seedWith(uint64_t seed)
    {
        for (auto& x : s_)
        {
            seed += 0x9e3779b97f4a7c15ull;  // splitmix64
            uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
            x = z ^ (z >> 31);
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

    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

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

   private:
    uint64_t s_[4];
    double spare_ = 0;
    bool has_spare_ = false;
};

}  // namespace amm::filter
