#include "amm/filter/ParticleFilter.h"

#include <algorithm>
#include <cmath>

#include "amm/core/Log.h"
#include "amm/core/Math.h"

namespace amm::filter
{
namespace
{
/// Normalises logw in the pool's chunks: w_i = exp(logw_i + add_i − m)/Σ, and
/// logw_i ← logw_i + add_i − log Σ_j exp(logw_j + add_j) (the normalised log
/// weights), in two passes given m ≥ max_i (logw_i + add_i) (three without:
/// then m is found first). `add` may be null (nothing added). The sum is
/// Σ_c (Σ_{i in c} ·) in chunk order: the same for every thread count, and for
/// one chunk the serial sum. Returns the log-sum (−inf when every term is
/// −inf; then w is uniform and logw unchanged).
double normaliseInChunks(ChunkPool& pool, std::vector<double>& logw, const double* add, std::vector<double>& w,
                         std::vector<double>& part, const double* known_max = nullptr)
{
    const size_t N = logw.size();
    w.resize(N);
    double m = known_max ? *known_max : kNegInf;
    if (!known_max)
    {
        part.assign(ChunkPool::chunks(N), kNegInf);
        pool.forChunks(N, [&](size_t c, size_t b, size_t e) {
            double mc = kNegInf;
            for (size_t i = b; i < e; ++i)
            {
                const double l = add ? logw[i] + add[i] : logw[i];
                if (l > mc) mc = l;
            }
            part[c] = mc;
        });
        for (const double x : part)
            if (x > m) m = x;
    }
    if (m == kNegInf)
    {
        std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(N));
        return m;
    }
    part.assign(ChunkPool::chunks(N), 0.0);
    pool.forChunks(N, [&](size_t c, size_t b, size_t e) {
        double s = 0;
        for (size_t i = b; i < e; ++i)
        {
            if (add) logw[i] += add[i];
            w[i] = std::exp(logw[i] - m);
            s += w[i];
        }
        part[c] = s;
    });
    double s = 0;
    for (const double x : part) s += x;
    const double lse = m + std::log(s);
    pool.forChunks(N, [&](size_t, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i)
        {
            w[i] /= s;
            logw[i] -= lse;
        }
    });
    return lse;
}
}  // namespace

FilterCore::FilterCore(FilterConfig cfg, uint64_t seed)
    : cfg_(std::move(cfg)),
      init_rng_(Rng::stream(seed, Stream::FilterInit)),
      resample_rng_(Rng::stream(seed, Stream::FilterResampling))
{
    cfg_.validate();
    for (size_t c = 0; c < std::max<size_t>(1, ChunkPool::chunks(cfg_.particles)); ++c)
        motion_rngs_.push_back({Rng::stream(seed, Stream::FilterMotion, c)});
    pool_ = std::make_shared<ChunkPool>(std::min(cfg_.threads, ChunkPool::chunks(cfg_.particles)));
}

motion::Proposal FilterCore::proposal(const std::array<double, motion::kChannels>& inflation) const
{
    return {inflation, cfg_.proposal_mixture};
}

void FilterCore::drawInitial()
{
    const size_t N = cfg_.particles;
    particles_.resize(N);
    for (size_t i = 0; i < N; ++i)
    {
        motion::Pose2 p;
        if (cfg_.init == FilterConfig::Init::Uniform)
        {
            p.x = init_rng_.uniform(cfg_.init_x_min_m, cfg_.init_x_max_m);
            p.y = init_rng_.uniform(cfg_.init_y_min_m, cfg_.init_y_max_m);
            p.yaw = motion::wrapToPi(init_rng_.uniform(-kPi, kPi));
        }
        else
        {
            p.x = init_rng_.gaussian(cfg_.init_x_m, cfg_.init_std_xy_m);
            p.y = init_rng_.gaussian(cfg_.init_y_m, cfg_.init_std_xy_m);
            p.yaw = motion::wrapToPi(init_rng_.gaussian(cfg_.init_yaw_deg, cfg_.init_std_yaw_deg) * kDegToRad);
        }
        particles_.set(i, p);
    }
    logw_.assign(N, -std::log(static_cast<double>(N)));
    ancestors_.resize(N);
    for (size_t i = 0; i < N; ++i) ancestors_[i] = static_cast<uint32_t>(i);
    t_ = 0;
    log_evidence_ = 0;
    stats_ = {};
    normaliseLogWeights(logw_, w_);
    summariseAndResample();
    stats_.resampled = false;
}

void FilterCore::weigh(const std::vector<SensorModel*>& sensors)
{
    const size_t N = particles_.size();
    // The predictive weights w_{t−1}·p/q (the proposal's importance ratio is
    // already in logw_), normalised for the sensors; their log-sum is kept for
    // the evidence, whose estimator is log Σ w_{t−1}·(p/q)·g. w_{t−1} is
    // normalised (w_) and p/q is ratio_, so the sum takes no exponential
    // (its chunks' shares were summed in the sampling pass: pred_part_).
    std::vector<double> part;  // per-chunk partial results
    double pred = 0;
    for (const double x : pred_part_) pred += x;
    const double lsePred = pred > 0 ? std::log(pred) : kNegInf;
    const double shift = lsePred != kNegInf ? lsePred : 0.0;
    loglik_.resize(N);
    pool_->forChunks(N, [&](size_t, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i)
        {
            logw_[i] -= shift;
            loglik_[i] = 0.0;
        }
    });
    bool any = false;
    const ParticleView view{particles_, logw_, ancestors_, t_, pool_.get()};
    for (SensorModel* s : sensors)
        if (s && s->addLogLikelihood(view, loglik_.data())) any = true;
    stats_ = {};
    bool zero_likelihood = false;
    double lse = kNegInf;
    if (any)
    {
        part.assign(ChunkPool::chunks(N), kNegInf);
        pool_->forChunks(N, [&](size_t c, size_t b, size_t e) {
            double best = kNegInf;
            for (size_t i = b; i < e; ++i)
            {
                if (std::isnan(loglik_[i])) loglik_[i] = kNegInf;  // numerics fail loudly, never silently
                best = std::max(best, logw_[i] + loglik_[i]);
            }
            part[c] = best;
        });
        double best = kNegInf;
        for (const double x : part) best = std::max(best, x);
        if (best == kNegInf)
        {
            // No particle explains this step's observations: keep the
            // prediction, count and report it.
            zero_likelihood = true;
            stats_.observation_rejected = true;
            if (rejected_++ < 10)
                log::warn("step " + std::to_string(t_) + ": every particle has zero likelihood; observation skipped");
        }
        else  // add the log-likelihoods and normalise, the maximum known
            lse = normaliseInChunks(*pool_, logw_, loglik_.data(), w_, part, &best);
    }
    // Normalise: log w_i − log Σ_j w_j; the log-sum is the log predictive
    // likelihood of this observation (relative to the normalised prediction).
    if (!any || zero_likelihood) lse = normaliseInChunks(*pool_, logw_, nullptr, w_, part);
    stats_.observed = any && !zero_likelihood;
    if (!zero_likelihood && std::isfinite(lse) && std::isfinite(lsePred))
    {
        stats_.log_predictive = lsePred + lse;
        log_evidence_ += stats_.log_predictive;
    }
}

void FilterCore::summariseAndResample()
{
    // w_ holds the normalised weights of logw_. The sums run per chunk and then
    // over the chunks in chunk order (one chunk: the serial sums).
    const size_t N = w_.size();
    struct alignas(64) Sums  // one cache line per chunk: chunks on other threads write their own
    {
        double x = 0, y = 0, c = 0, s = 0, w2 = 0, wmax = 0;
    };
    std::vector<Sums> part(ChunkPool::chunks(N));
    pool_->forChunks(N, [&](size_t c, size_t b, size_t e) {
        Sums p;
        for (size_t i = b; i < e; ++i)
        {
            const double wi = w_[i];
            p.x += wi * particles_.x[i];
            p.y += wi * particles_.y[i];
            p.c += wi * particles_.cos_yaw[i];
            p.s += wi * particles_.sin_yaw[i];
            p.w2 += wi * wi;
            p.wmax = std::max(p.wmax, wi);
        }
        part[c] = p;
    });
    Sums all;
    for (const Sums& p : part)
    {
        all.x += p.x, all.y += p.y, all.c += p.c, all.s += p.s, all.w2 += p.w2;
        all.wmax = std::max(all.wmax, p.wmax);
    }
    stats_.estimate = {all.x, all.y, std::atan2(all.s, all.c)};
    stats_.ess = all.w2 > 0 ? 1.0 / all.w2 : 0.0;  // effectiveSampleSize(w_), in chunks
    stats_.max_minus_mean_w = all.wmax - 1.0 / static_cast<double>(N);
    if (t_ > 0 && stats_.ess < cfg_.resample_beta * static_cast<double>(N))
    {
        if (cfg_.resampling == Resampling::Systematic)
            systematicInChunks(w_, resample_rng_.uniform(), *pool_, ancestors_);
        else
            ancestors_ = resample(cfg_.resampling, w_, N, resample_rng_);
        scratch_.resize(N);
        // MRPT 2.5.8's CParticleFilter leaves weights unequal after
        // resampling; here they are reset explicitly.
        const double logw0 = -std::log(static_cast<double>(N)), w0 = 1.0 / static_cast<double>(N);
        pool_->forChunks(N, [&](size_t, size_t b, size_t e) {
            std::fill(logw_.begin() + static_cast<long>(b), logw_.begin() + static_cast<long>(e), logw0);
            std::fill(w_.begin() + static_cast<long>(b), w_.begin() + static_cast<long>(e), w0);
            particles_.gather(ancestors_, scratch_, b, e);
        });
        std::swap(particles_, scratch_);
        stats_.resampled = true;
    }
    else
        for (size_t i = 0; i < N; ++i) ancestors_[i] = static_cast<uint32_t>(i);
}

}  // namespace amm::filter
