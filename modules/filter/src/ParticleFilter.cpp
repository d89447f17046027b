#include "amm/filter/ParticleFilter.h"

#include <cmath>
#include <iostream>
#include <limits>

#include "amm/config/InputError.h"

namespace amm::filter
{
namespace
{
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kDeg = M_PI / 180.0;
}  // namespace

ParticleFilter::ParticleFilter(FilterConfig cfg, io::BeaconMap map, motion::MotionParams params, uint64_t seed)
    : cfg_(std::move(cfg)), map_(std::move(map)), params_(params)
{
    rng_.randomize(static_cast<uint32_t>(seed ^ (seed >> 32)));
    noise_.seedWith(seed);
}

void ParticleFilter::initialize()
{
    const size_t N = cfg_.particles;
    particles_.resize(N);
    for (size_t i = 0; i < N; ++i)
    {
        if (cfg_.init == FilterConfig::Init::Uniform)
        {
            particles_.x[i] = rng_.drawUniform(cfg_.init_x_min_m, cfg_.init_x_max_m);
            particles_.y[i] = rng_.drawUniform(cfg_.init_y_min_m, cfg_.init_y_max_m);
            particles_.yaw[i] = motion::wrapToPi(rng_.drawUniform(-M_PI, M_PI));
        }
        else
        {
            particles_.x[i] = cfg_.init_x_m + cfg_.init_std_xy_m * rng_.drawGaussian1D_normalized();
            particles_.y[i] = cfg_.init_y_m + cfg_.init_std_xy_m * rng_.drawGaussian1D_normalized();
            particles_.yaw[i] = motion::wrapToPi(cfg_.init_yaw_deg * kDeg +
                                                 cfg_.init_std_yaw_deg * kDeg * rng_.drawGaussian1D_normalized());
        }
    }
    updateTrig();
    logw_.assign(N, -std::log(static_cast<double>(N)));
    ancestors_.resize(N);
    for (size_t i = 0; i < N; ++i) ancestors_[i] = static_cast<uint32_t>(i);
    t_ = 0;
    log_evidence_ = 0;
    history_.clear();
    history_offset_ = 0;
    if (cfg_.keep_history) history_.push_back({particles_, logw_, {}, {}});
    normaliseLogWeights(logw_, w_);
    computeStats();
}

template <class Move>
void ParticleFilter::propagateWith(const double (&m)[3], const double (&sd)[3], double kvw, double kg, Move move)
{
    // Proposal q = (1 − α)·p + α·p_κ in the noise channels, p_κ with variances
    // multiplied by κ (κ_vw for the first two channels, κ_g for the third);
    // importance weight p/q = 1 / ((1 − α) + α·p_κ/p) with
    // log(p_κ/p) = Σ_c [½ (1 − 1/κ_c) z_c² − ½ log κ_c],  z_c = e_c / √s_c.
    const double alpha = (kvw != 1.0 || kg != 1.0) ? cfg_.proposal_mixture : 0.0;
    const double fvw = std::sqrt(kvw), fg = std::sqrt(kg);
    const double hvw = 0.5 * (1.0 - 1.0 / kvw), hg = 0.5 * (1.0 - 1.0 / kg);
    const double logk = -std::log(kvw) - 0.5 * std::log(kg);
    // Local copies: the writes to logw_ below could otherwise alias m and sd.
    const double m0 = m[0], m1 = m[1], m2 = m[2], sd0 = sd[0], sd1 = sd[1], sd2 = sd[2];
    const size_t N = particles_.size();
    for (size_t i = 0; i < N; ++i)
    {
        double z0 = noise_.gaussian(), z1 = noise_.gaussian(), z2 = noise_.gaussian();
        if (alpha > 0.0)
        {
            if (alpha >= 1.0 || noise_.uniform() < alpha)
            {
                z0 *= fvw;  // drawn from p_κ, in units of the model's std
                z1 *= fvw;
                z2 *= fg;
            }
            const double logRatio = hvw * (z0 * z0 + z1 * z1) + hg * z2 * z2 + logk;  // log p_κ/p
            logw_[i] -= std::log((1.0 - alpha) + alpha * std::exp(logRatio));
        }
        const motion::Pose2 p =
            move(particles_.pose(i), cyaw_[i], syaw_[i], m0 + sd0 * z0, m1 + sd1 * z1, m2 + sd2 * z2);
        particles_.x[i] = p.x;
        particles_.y[i] = p.y;
        particles_.yaw[i] = p.yaw;
    }
    updateTrig();
}

void ParticleFilter::propagate(const motion::Control& u)
{
    using motion::Channel;
    const bool odometry = params_.model == motion::MotionModel::Odometry;
    // Regressor values of the variances: (v, w), or (d, |Δφ|) for odometry.
    const double r1 = odometry ? motion::OdometryModel::translation(u) : u.v;
    const double r2 = odometry ? motion::OdometryModel::rotation(u) : u.w;
    double sd[3];
    for (int c = 0; c < 3; ++c) sd[c] = std::sqrt(params_.variance(static_cast<Channel>(c), r1, r2));
    if (odometry)
    {
        // Channels X, Y, P of OdometryModel.h. The mixture inflates all three
        // by κ_vw: unlike Γ, the heading channel P carries much of the
        // odometry's error, and EM can only learn a larger variance than the
        // current one from particles that explored it.
        const double m[3] = {u.odo_x + params_.b[0], u.odo_y + params_.b[1], u.odo_yaw + params_.b[2]};
        propagateWith(m, sd, cfg_.proposal_inflation_vw, cfg_.proposal_inflation_vw,
                      [](const motion::Pose2& x, double c, double s, double X, double Y, double P) {
                          return motion::OdometryModel::compose(x, c, s, {X, Y, P});
                      });
        return;
    }
    const double m[3] = {u.v + params_.bias(Channel::V), u.w + params_.bias(Channel::W), params_.bias(Channel::G)};
    const double dt = u.dt;
    propagateWith(m, sd, cfg_.proposal_inflation_vw, cfg_.proposal_inflation_g,
                  [dt](const motion::Pose2& x, double c, double s, double V, double W, double G) {
                      return motion::VelocityModel::propagate(x, c, s, {V, W, G}, dt);
                  });
}

void ParticleFilter::updateTrig()
{
    const size_t N = particles_.size();
    cyaw_.resize(N);
    syaw_.resize(N);
    for (size_t i = 0; i < N; ++i)
    {
        cyaw_[i] = std::cos(particles_.yaw[i]);
        syaw_[i] = std::sin(particles_.yaw[i]);
    }
}

bool ParticleFilter::observationLogLik(const data::Step& s)
{
    const size_t N = particles_.size();
    loglik_.assign(N, 0.0);
    term_.resize(N);
    bool any = false;
    // Outlier gate: a measurement whose residual exceeds kOutlierGate standard
    // deviations at every particle (or is not finite) is skipped and counted;
    // otherwise one such value would put all the weight on the particle
    // least far from it (a collapse, not a rejection). The gate is far beyond
    // any plausible error, so it never touches usable data.
    constexpr double kOutlierGate = 1000.0;
    constexpr double kMinTerm = -0.5 * kOutlierGate * kOutlierGate;
    auto accept = [&](double best, const char* kind, int id, double value) {
        if (best >= kMinTerm) return true;
        stats_.observation_rejected = true;
        if (rejected_++ < 10)
            std::cerr << "warning: step " << t_ << ": " << kind << " measurement to landmark " << id << " ("
                      << value << " m) is more than " << kOutlierGate
                      << " standard deviations from every particle; skipped\n";
        return false;
    };
    const double rstd = cfg_.range_std_from_observation && s.range_std_m > 0 ? s.range_std_m : cfg_.range_std_m;
    const double kr = 0.5 / (rstd * rstd);
    const double eps = cfg_.range_outlier_probability;
    const double log_c = eps > 0 ? std::log(eps / cfg_.range_outlier_span_m * rstd * std::sqrt(2 * M_PI) / (1 - eps))
                                 : kNegInf;
    const double* px = particles_.x.data();
    const double* py = particles_.y.data();
    double* ll = loglik_.data();
    for (const auto& m : s.ranges)
    {
        const int bi = map_.indexOf(m.beacon_id);
        if (bi < 0)
        {
            ++unknown_beacons_;
            continue;
        }
        const auto& b = map_.beacons[bi];
        const double bz2 = b.z * b.z, r = m.range_m;
        // Added in place (one pass); undone in the rare case the gate rejects it.
        double* t = term_.data();
        double best = kNegInf;
        for (size_t i = 0; i < N; ++i)
        {
            const double dx = px[i] - b.x, dy = py[i] - b.y;
            const double e = std::sqrt(dx * dx + dy * dy + bz2) - r;
            t[i] = ll[i];
            ll[i] -= kr * e * e;
            const double ti = -kr * e * e;
            best = ti > best ? ti : best;  // NaN never counts
        }
        if (!accept(best, "range", m.beacon_id, m.range_m))
        {
            std::copy(t, t + N, ll);
            continue;
        }
        if (eps > 0)
        {
            // Robust form: (1 − ε)·N(e; 0, σ²) + ε/span. Relative to the
            // Gaussian's kernel exp(−k e²): log(1 + c·exp(k e²)) with
            // c = ε/span · σ√(2π)/(1 − ε), i.e. log(exp(−k e²) + c) + k e².
            for (size_t i = 0; i < N; ++i)
            {
                const double g = ll[i] - t[i];  // −k e²
                ll[i] = t[i] + (g > log_c ? g + std::log1p(std::exp(log_c - g)) : log_c + std::log1p(std::exp(g - log_c)));
            }
        }
        any = true;
    }
    const double kb = 0.5 / std::pow(cfg_.bearing_std_deg * kDeg, 2);
    for (const auto& m : s.bearings)
    {
        const int li = m.landmark_id >= 0 ? map_.indexOf(m.landmark_id) : -1;
        if (li < 0)
        {
            ++unknown_beacons_;
            continue;
        }
        const auto& b = map_.beacons[li];
        double* t = term_.data();
        double best = kNegInf;
        for (size_t i = 0; i < N; ++i)
        {
            const double dx = b.x - px[i], dy = b.y - py[i];
            const double er = std::hypot(dx, dy) - m.range_m;
            const double eb = motion::wrapToPi(std::atan2(dy, dx) - particles_.yaw[i] - m.yaw_rad);
            t[i] = -(kr * er * er + kb * eb * eb);
            best = t[i] > best ? t[i] : best;
        }
        if (!accept(best, "range-bearing", m.landmark_id, m.range_m)) continue;
        for (size_t i = 0; i < N; ++i) ll[i] += t[i];
        any = true;
    }
    if (extra_ && extra_(s, particles_, loglik_)) any = true;
    return any;
}

const StepStats& ParticleFilter::step(const data::Step& s)
{
    if (particles_.size() == 0) initialize();
    const bool odometry = s.motion_kind == data::Step::Motion::Odometry;
    if (odometry != (params_.model == motion::MotionModel::Odometry))
        throw InputError("step " + std::to_string(t_ + 1) + ": " +
                             (odometry ? "odometry" : "velocity") + " motion input needs [motion] model = " +
                             (odometry ? "odometry" : "velocity") + " (the configuration has " +
                             motion::motionModelName(params_.model) + ")");
    ++t_;
    if (propagator_)
    {
        propagator_(s, particles_);
        updateTrig();
    }
    else
        propagate(s.u);
    stats_ = {};
    bool zero_likelihood = false;
    if (observationLogLik(s))
    {
        const size_t N = particles_.size();
        double best = kNegInf;
        for (size_t i = 0; i < N; ++i)
        {
            if (std::isnan(loglik_[i])) loglik_[i] = kNegInf;
            best = std::max(best, logw_[i] + loglik_[i]);
        }
        if (best == kNegInf)
        {
            zero_likelihood = true;
            // No particle explains this observation (outlier, landmarks out of
            // range): keep the prediction, count and report it.
            stats_.observation_rejected = true;
            if (rejected_++ < 10)
                std::cerr << "warning: step " << t_ << ": every particle has zero likelihood; observation skipped\n";
        }
        else
            for (size_t i = 0; i < N; ++i) logw_[i] += loglik_[i];
    }
    // Normalise: log w_i − log Σ_j w_j. The previous weights were normalised,
    // so the log-sum is the log predictive likelihood of this observation.
    const double lse = normaliseLogWeights(logw_, w_);
    for (auto& l : logw_) l -= lse;
    if (!zero_likelihood && std::isfinite(lse)) log_evidence_ += lse;
    if (cfg_.keep_history) history_.push_back({particles_, logw_, ancestors_, s.u});
    computeStats();

    const size_t N = particles_.size();
    if (stats_.ess < cfg_.resample_beta * static_cast<double>(N))
    {
        const std::vector<uint32_t> a = resample(cfg_.resampling, w_, N, rng_);
        scratch_.resize(N);
        scratch_c_.resize(N);
        scratch_s_.resize(N);
        for (size_t i = 0; i < N; ++i)
        {
            scratch_.x[i] = particles_.x[a[i]];
            scratch_.y[i] = particles_.y[a[i]];
            scratch_.yaw[i] = particles_.yaw[a[i]];
            scratch_c_[i] = cyaw_[a[i]];
            scratch_s_[i] = syaw_[a[i]];
        }
        std::swap(particles_, scratch_);
        std::swap(cyaw_, scratch_c_);
        std::swap(syaw_, scratch_s_);
        // MRPT 2.5.8's CParticleFilter leaves weights unequal after resampling;
        // here they are reset explicitly.
        logw_.assign(N, -std::log(static_cast<double>(N)));
        ancestors_ = a;
        stats_.resampled = true;
    }
    else
        for (size_t i = 0; i < N; ++i) ancestors_[i] = static_cast<uint32_t>(i);
    return stats_;
}

void ParticleFilter::computeStats()
{
    // w_ holds the normalised weights of logw_.
    const size_t N = w_.size();
    double sx = 0, sy = 0, sc = 0, ss = 0, wmax = 0;
    for (size_t i = 0; i < N; ++i)
    {
        sx += w_[i] * particles_.x[i];
        sy += w_[i] * particles_.y[i];
        sc += w_[i] * cyaw_[i];
        ss += w_[i] * syaw_[i];
        wmax = std::max(wmax, w_[i]);
    }
    stats_.estimate = {sx, sy, std::atan2(ss, sc)};
    stats_.ess = effectiveSampleSize(w_);
    stats_.max_minus_mean_w = wmax - 1.0 / static_cast<double>(N);
}

void ParticleFilter::trimHistory(size_t keep_last)
{
    if (history_.size() <= keep_last) return;
    const size_t drop = history_.size() - keep_last;
    history_.erase(history_.begin(), history_.begin() + static_cast<long>(drop));
    history_offset_ += drop;
}

}  // namespace amm::filter
