#include "amm/filter/Resampling.h"

#include "amm/filter/ChunkPool.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace amm::filter
{
namespace
{
/// Inverse-CDF lookup of sorted uniforms u (ascending, in [0,1)) in weights w.
std::vector<uint32_t> invertSorted(const std::vector<double>& w, const std::vector<double>& u)
{
    std::vector<uint32_t> a(u.size());
    const size_t n = w.size();
    size_t i = 0;
    double cum = w[0];
    for (size_t m = 0; m < u.size(); ++m)
    {
        while (u[m] >= cum && i + 1 < n) cum += w[++i];
        a[m] = static_cast<uint32_t>(i);
    }
    return a;
}

/// M sorted uniforms on [0,1) in O(M), from normalised exponential spacings.
std::vector<double> sortedUniforms(size_t M, Rng& rng)
{
    std::vector<double> u(M);
    double s = 0;
    for (size_t m = 0; m < M; ++m)
    {
        s += -std::log(1.0 - rng.uniform());
        u[m] = s;
    }
    s += -std::log(1.0 - rng.uniform());
    for (auto& x : u) x /= s;
    return u;
}
}  // namespace

const char* resamplingName(Resampling r)
{
    switch (r)
    {
        case Resampling::Multinomial: return "multinomial";
        case Resampling::Residual: return "residual";
        case Resampling::Stratified: return "stratified";
        case Resampling::Systematic: return "systematic";
    }
    return "?";
}

std::vector<uint32_t> resample(Resampling scheme, const std::vector<double>& w, size_t M,
                               Rng& rng)
{
    if (w.empty() || M == 0) throw std::invalid_argument("resample: empty weights or M = 0");
    switch (scheme)
    {
        case Resampling::Multinomial:
            return invertSorted(w, sortedUniforms(M, rng));
        case Resampling::Stratified:
        case Resampling::Systematic:
        {
            std::vector<double> u(M);
            const double u0 = rng.uniform();
            for (size_t m = 0; m < M; ++m)
                u[m] = (m + (scheme == Resampling::Systematic ? u0 : rng.uniform())) / M;
            return invertSorted(w, u);
        }
        case Resampling::Residual:
        {
            // floor(M·w_i) deterministic copies, the rest multinomial on the residuals.
            std::vector<uint32_t> a;
            a.reserve(M);
            std::vector<double> r(w.size());
            double rsum = 0;
            for (size_t i = 0; i < w.size(); ++i)
            {
                const double mw = M * w[i];
                const size_t k = static_cast<size_t>(std::floor(mw));
                a.insert(a.end(), k, static_cast<uint32_t>(i));
                r[i] = mw - k;
                rsum += r[i];
            }
            const size_t rest = M - std::min(M, a.size());
            if (rest > 0)
            {
                for (auto& x : r) x /= rsum;
                const auto extra = invertSorted(r, sortedUniforms(rest, rng));
                a.insert(a.end(), extra.begin(), extra.end());
                std::sort(a.begin(), a.end());
            }
            a.resize(M);
            return a;
        }
    }
    throw std::invalid_argument("resample: unknown scheme");
}

void systematicInChunks(const std::vector<double>& w, double u0, ChunkPool& pool, std::vector<uint32_t>& a)
{
    const size_t M = w.size();
    if (M == 0) throw std::invalid_argument("systematicInChunks: empty weights");
    a.resize(M);
    const size_t C = ChunkPool::chunks(M);
    std::vector<double> before(C + 1, 0.0);  // before[c]: the CDF where chunk c starts
    pool.forChunks(M, [&](size_t c, size_t b, size_t e) {
        double s = 0;
        for (size_t i = b; i < e; ++i) s += w[i];
        before[c + 1] = s;
    });
    for (size_t c = 0; c < C; ++c) before[c + 1] += before[c];
    const double dM = static_cast<double>(M);
    const auto uniform = [&](size_t m) { return (static_cast<double>(m) + u0) / dM; };
    // First m whose uniform is >= x (0 for chunk 0, M if none).
    const auto firstAtOrAbove = [&](double x) {
        size_t m = static_cast<size_t>(std::clamp(std::ceil(x * dM - u0), 0.0, dM));
        while (m > 0 && uniform(m - 1) >= x) --m;
        while (m < M && uniform(m) < x) ++m;
        return m;
    };
    std::vector<double> u(M);
    pool.forChunks(M, [&](size_t, size_t b, size_t e) {
        for (size_t m = b; m < e; ++m) u[m] = uniform(m);  // no division in the loop below
    });
    pool.forChunks(M, [&](size_t c, size_t b, size_t e) {
        const size_t m_begin = c == 0 ? 0 : firstAtOrAbove(before[c]);
        const size_t m_end = c + 1 == C ? M : firstAtOrAbove(before[c + 1]);
        size_t i = b;
        double cum = before[c] + w[b];
        for (size_t m = m_begin; m < m_end; ++m)
        {
            while (u[m] >= cum && i + 1 < e) cum += w[++i];
            a[m] = static_cast<uint32_t>(i);
        }
    });
}

double effectiveSampleSize(const std::vector<double>& w)
{
    double s2 = 0;
    for (double x : w) s2 += x * x;
    return s2 > 0 ? 1.0 / s2 : 0.0;
}

double normaliseLogWeights(const std::vector<double>& logw, std::vector<double>& w)
{
    w.resize(logw.size());
    double m = -std::numeric_limits<double>::infinity();
    for (double l : logw)
        if (l > m) m = l;
    if (m == -std::numeric_limits<double>::infinity())
    {
        std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(w.size()));
        return m;
    }
    double s = 0;
    for (size_t i = 0; i < logw.size(); ++i)
    {
        w[i] = std::exp(logw[i] - m);
        s += w[i];
    }
    for (auto& x : w) x /= s;
    return m + std::log(s);
}

}  // namespace amm::filter
