// Tests of the backward smoothers against a known answer (particles' book/kalman
// check_kalman.py): on a 1-D linear-Gaussian model the smoothed moments must match
// the Kalman + RTS smoother within the Monte Carlo spread of the estimator itself.
//
// Model LinearGaussian1D, a smoother model of its own (BackwardSmoother.h):
//   x_0 ~ N(0, P0),  x_t = ρ x_{t−1} + N(0, q),  y_t = x_t + N(0, r),  t = 1..T
// (no observation at t = 0, as in the filter: record 0 is the initial set).
#include "amm/filter/BackwardSmoother.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "TestWorld.h"
#include "amm/config/IniReader.h"
#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/filter/Resampling.h"

using namespace amm;

namespace
{
constexpr double kRho = 0.9, kQ = 1.0, kR = 0.5, kP0 = 4.0;

/// The 1-D linear-Gaussian transition x' = ρ x + N(0, q) as a smoother model:
/// the state is a double, a step's particles a vector of them.
struct LinearGaussian1D
{
    using State = double;
    using Particles = std::vector<double>;
    /// The step index t of u_t (only to check which control a result reports).
    struct Control
    {
        size_t step = 0;
    };
    struct Noise
    {
        double rho = kRho, q = kQ;
    };
    static double state(const Particles& ps, size_t i) { return ps[i]; }
    /// log f(x' | x_t^i) = log N(x' − ρ·x_t^i; q) over one step's particles.
    class Kernel
    {
       public:
        Kernel(const Particles& ps, const Control&, const Noise& n) : ps_(&ps), n_(n) {}
        double operator()(size_t i, double xn) const { return logNormal(xn - n_.rho * (*ps_)[i], n_.q); }

       private:
        const Particles* ps_;
        Noise n_;
    };
};
using Model = LinearGaussian1D;
using Record = filter::StepRecord<std::vector<double>, Model::Control>;
using Result = filter::SmootherResultOf<Model>;
using Window = filter::HistoryWindow<Record>;
const Model::Noise kTheta{};

std::vector<double> simulateObservations(size_t T, uint32_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test);
    double x = std::sqrt(kP0) * rng.gaussian();
    std::vector<double> y(T + 1, 0.0);  // y[0] unused
    for (size_t t = 1; t <= T; ++t)
    {
        x = kRho * x + std::sqrt(kQ) * rng.gaussian();
        y[t] = x + std::sqrt(kR) * rng.gaussian();
    }
    return y;
}

/// Kalman filter + RTS smoother: exact smoothed means and variances, steps 0..T.
void rtsSmoother(const std::vector<double>& y, std::vector<double>& ms, std::vector<double>& Ps,
                 std::vector<double>* mf = nullptr)
{
    const size_t T = y.size() - 1;
    std::vector<double> m(T + 1), P(T + 1), mp(T + 1), Pp(T + 1);
    m[0] = 0;
    P[0] = kP0;
    for (size_t t = 1; t <= T; ++t)
    {
        mp[t] = kRho * m[t - 1];
        Pp[t] = kRho * kRho * P[t - 1] + kQ;
        const double K = Pp[t] / (Pp[t] + kR);
        m[t] = mp[t] + K * (y[t] - mp[t]);
        P[t] = (1 - K) * Pp[t];
    }
    ms = m;
    Ps = P;
    for (size_t t = T; t-- > 0;)
    {
        const double G = P[t] * kRho / Pp[t + 1];
        ms[t] = m[t] + G * (ms[t + 1] - mp[t + 1]);
        Ps[t] = P[t] + G * G * (Ps[t + 1] - Pp[t + 1]);
    }
    if (mf) *mf = m;
}

/// Bootstrap filter in exactly ParticleFilter's convention: record t holds the
/// particles after propagation, the normalised log-weights after the observation
/// and before resampling, and the ancestors a_t^i into record t−1 (identity when
/// step t−1 did not resample, weights then carried over).
std::vector<Record> bootstrapFilter(const std::vector<double>& y, size_t N, double beta, filter::Resampling scheme,
                                    uint32_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test, 1);
    const size_t T = y.size() - 1;
    std::vector<Record> h;
    Record r0;
    r0.particles.resize(N);
    for (size_t i = 0; i < N; ++i) r0.particles[i] = std::sqrt(kP0) * rng.gaussian();
    r0.logw.assign(N, -std::log(double(N)));
    h.push_back(r0);
    std::vector<double> w;
    for (size_t t = 1; t <= T; ++t)
    {
        const Record& prev = h.back();
        Record r;
        r.u = {t};
        r.particles.resize(N);
        filter::normaliseLogWeights(prev.logw, w);
        std::vector<uint32_t> a(N);
        std::vector<double> logw(N);
        if (filter::effectiveSampleSize(w) < beta * double(N))
        {
            a = filter::resample(scheme, w, N, rng);
            logw.assign(N, -std::log(double(N)));
        }
        else
        {
            std::iota(a.begin(), a.end(), 0u);
            logw = prev.logw;
        }
        for (size_t i = 0; i < N; ++i)
        {
            r.particles[i] = kRho * prev.particles[a[i]] + std::sqrt(kQ) * rng.gaussian();
            logw[i] += logNormal(y[t] - r.particles[i], kR);
        }
        const double lse = filter::normaliseLogWeights(logw, w);
        for (auto& l : logw) l -= lse;
        r.logw = logw;
        r.ancestors = a;
        h.push_back(std::move(r));
    }
    return h;
}

/// Per-step sample mean and variance (divisor M−1) of the trajectories' x.
void trajectoryMoments(const Result& res, std::vector<double>& mean, std::vector<double>& var)
{
    const size_t L = res.t1 - res.t0 + 1, M = res.trajectories.size();
    mean.assign(L, 0.0);
    var.assign(L, 0.0);
    for (size_t k = 0; k < L; ++k)
    {
        double s = 0, s2 = 0;
        for (const auto& tr : res.trajectories) s += tr.pose[k];
        const double m = s / double(M);
        for (const auto& tr : res.trajectories) s2 += (tr.pose[k] - m) * (tr.pose[k] - m);
        mean[k] = m;
        var[k] = s2 / double(M - 1);
    }
}

struct Agreement
{
    double max_abs_z_mean = 0, max_abs_z_var = 0;  // |avg − RTS| / SE, worst step
    double mean_z2 = 0;                             // average z² over steps and both moments
    double max_err_mean = 0, max_rel_err_var = 0;   // worst |avg − RTS|, |avg/RTS − 1|
};

/// R independent runs (filter + smoother, fresh seeds); per step the average of
/// the runs' estimates is compared with RTS in units of its standard error
/// (sd over runs / √R): the tolerance comes from the estimator's own spread.
template <class Smooth>
Agreement compareWithRts(const std::vector<double>& y, size_t N, double beta, filter::Resampling scheme,
                         size_t R, Smooth&& smooth, const char* label)
{
    std::vector<double> ms, Ps;
    rtsSmoother(y, ms, Ps);
    const size_t L = y.size();
    std::vector<std::vector<double>> em(R), ev(R);
    double acc = 0;
    for (size_t r = 0; r < R; ++r)
    {
        const auto h = bootstrapFilter(y, N, beta, scheme, 1000 + uint32_t(r));
        Rng rng = Rng::stream(5000 + r, Stream::Smoother);
        const Result res = smooth(Window(h, 0, 0, L - 1), rng);
        trajectoryMoments(res, em[r], ev[r]);
        acc += res.acceptanceRate() / double(R);
    }
    Agreement a;
    for (size_t k = 0; k < L; ++k)
    {
        for (int which = 0; which < 2; ++which)
        {
            const auto& e = which == 0 ? em : ev;
            double s = 0, s2 = 0;
            for (size_t r = 0; r < R; ++r) s += e[r][k];
            const double avg = s / double(R);
            for (size_t r = 0; r < R; ++r) s2 += (e[r][k] - avg) * (e[r][k] - avg);
            const double se = std::sqrt(s2 / double(R - 1) / double(R));
            const double truth = which == 0 ? ms[k] : Ps[k];
            const double z = (avg - truth) / se;
            a.mean_z2 += z * z / double(2 * L);
            if (which == 0)
            {
                a.max_abs_z_mean = std::max(a.max_abs_z_mean, std::abs(z));
                a.max_err_mean = std::max(a.max_err_mean, std::abs(avg - truth));
            }
            else
            {
                a.max_abs_z_var = std::max(a.max_abs_z_var, std::abs(z));
                a.max_rel_err_var = std::max(a.max_rel_err_var, std::abs(avg / truth - 1));
            }
        }
    }
    std::printf("%s: max|z| mean %.2f var %.2f, mean z² %.2f, max |mean err| %.4f, max rel var err %.3f%s",
                label, a.max_abs_z_mean, a.max_abs_z_var, a.mean_z2, a.max_err_mean, a.max_rel_err_var,
                acc > 0 ? "" : "\n");
    if (acc > 0) std::printf(", IMH acceptance %.3f\n", acc);
    return a;
}

// With R = 20 runs z is t-distributed with 19 d.o.f.: P(|z| > 4.5) ≈ 2.5e-4 per
// step and moment, ≈ 1.5 % over the 2 × 31 comparisons; mean z² over 62 (partly
// correlated) steps has mean ≈ 1.1 and rarely exceeds 2.
void expectAgrees(const Agreement& a)
{
    EXPECT_LT(a.max_abs_z_mean, 4.5);
    EXPECT_LT(a.max_abs_z_var, 4.5);
    EXPECT_LT(a.mean_z2, 2.5);
}

constexpr size_t kT = 30, kN = 500, kRuns = 20, kM = 200;
}  // namespace

TEST(BackwardSmoother, FfbsiMatchesRtsOnLinearGaussian)
{
    const auto y = simulateObservations(kT, 7);
    const Agreement a = compareWithRts(
        y, kN, 0.5, filter::Resampling::Systematic, kRuns,
        [](const Window& w, Rng& rng)
        { return filter::ffbsi<Model>(w, kM, kTheta, rng); },
        "FFBSi (ESS 0.5, systematic)");
    expectAgrees(a);
}

TEST(BackwardSmoother, ImhMatchesRtsWithMultinomialResamplingEveryStep)
{
    // The exact case of Dau & Chopin: the genealogy ancestor is a draw from B_t.
    const auto y = simulateObservations(kT, 7);
    for (size_t K : {1, 3})
    {
        const Agreement a = compareWithRts(
            y, kN, 1.0, filter::Resampling::Multinomial, kRuns,
            [K](const Window& w, Rng& rng)
            { return filter::imhBackward<Model>(w, kM, K, kTheta, rng); },
            K == 1 ? "IMH K=1 (multinomial every step)" : "IMH K=3 (multinomial every step)");
        expectAgrees(a);
    }
}

TEST(BackwardSmoother, ImhMatchesRtsWithTheFiltersDefaultResampling)
{
    // ESS-triggered systematic resampling (the filter's default): the start is
    // only approximately a draw from B_t; the K MH steps must make that invisible.
    const auto y = simulateObservations(kT, 7);
    const Agreement a = compareWithRts(
        y, kN, 0.5, filter::Resampling::Systematic, kRuns,
        [](const Window& w, Rng& rng)
        { return filter::imhBackward<Model>(w, kM, 2, kTheta, rng); },
        "IMH K=2 (ESS 0.5, systematic)");
    expectAgrees(a);
}

TEST(BackwardSmoother, IgnoringTheWeightsGivesTheWrongAnswer)
{
    // The same comparison with the filtering weights replaced by uniform ones must fail by far.
    const auto y = simulateObservations(kT, 7);
    const Agreement a = compareWithRts(
        y, kN, 1.0, filter::Resampling::Multinomial, kRuns,
        [](const Window& w, Rng& rng)
        {
            std::vector<Record> flat = *w.history;
            for (auto& r : flat) r.logw.assign(r.logw.size(), -std::log(double(r.logw.size())));
            return filter::ffbsi<Model>(Window(flat, 0, w.t0, w.t1), kM, kTheta, rng);
        },
        "FFBSi with uniform weights");
    EXPECT_GT(a.max_abs_z_mean, 20.0);
    EXPECT_GT(a.mean_z2, 100.0);
}

namespace
{
/// Exact marginals of FFBSi given one particle system (forward filtering–backward
/// smoothing, O(N²·T)): ω_{t|T}^i = w_t^i Σ_j ω_{t+1|T}^j f(x_{t+1}^j|x_t^i) / Σ_k w_t^k f(x_{t+1}^j|x_t^k).
std::vector<std::vector<double>> ffbsmMarginals(const std::vector<Record>& h, const Model::Noise& theta = kTheta)
{
    const size_t L = h.size(), N = h[0].particles.size();
    std::vector<std::vector<double>> om(L, std::vector<double>(N));
    for (size_t i = 0; i < N; ++i) om[L - 1][i] = std::exp(h[L - 1].logw[i]);
    for (size_t t = L - 1; t-- > 0;)
    {
        std::vector<double> f(N);
        for (size_t j = 0; j < N; ++j)
        {
            double den = 0;
            for (size_t k = 0; k < N; ++k)
                den += std::exp(h[t].logw[k]) * std::exp(logNormal(h[t + 1].particles[j] - theta.rho * h[t].particles[k], theta.q));
            f[j] = om[t + 1][j] / den;
        }
        for (size_t i = 0; i < N; ++i)
        {
            double s = 0;
            for (size_t j = 0; j < N; ++j)
                s += f[j] * std::exp(logNormal(h[t + 1].particles[j] - theta.rho * h[t].particles[i], theta.q));
            om[t][i] = std::exp(h[t].logw[i]) * s;
        }
    }
    return om;
}

/// max over steps of |trajectory mean − exact marginal mean| / (sd_ω/√M).
double maxZAgainstMarginals(const Result& res, const std::vector<Record>& h,
                            const std::vector<std::vector<double>>& om)
{
    std::vector<double> m, v;
    trajectoryMoments(res, m, v);
    double worst = 0;
    for (size_t k = 0; k < m.size(); ++k)
    {
        double mu = 0, s2 = 0;
        for (size_t i = 0; i < om[k].size(); ++i) mu += om[k][i] * h[k].particles[i];
        for (size_t i = 0; i < om[k].size(); ++i) s2 += om[k][i] * std::pow(h[k].particles[i] - mu, 2);
        worst = std::max(worst, std::abs(m[k] - mu) / std::sqrt(s2 / double(res.trajectories.size())));
    }
    return worst;
}
}  // namespace

TEST(BackwardSmoother, ImhWithManyStepsApproachesFfbsiMarginalsOnOneParticleSystem)
{
    // Conditionally on one particle system FFBSi's per-step marginals are known
    // exactly (FFBSm). FFBSi and IMH with K large must reproduce them; the IMH
    // start (the genealogy) is conditionally far from them, so K small may not.
    const size_t T = 20, N = 200, M = 4000;
    const auto y = simulateObservations(T, 11);
    const auto h = bootstrapFilter(y, N, 0.5, filter::Resampling::Systematic, 3);
    const auto om = ffbsmMarginals(h);
    const Window w(h, 0, 0, T);
    Rng rng = Rng::stream(17, Stream::Smoother);
    const double zf = maxZAgainstMarginals(filter::ffbsi<Model>(w, M, kTheta, rng), h, om);
    const auto imh50 = filter::imhBackward<Model>(w, M, 50, kTheta, rng);
    const double z50 = maxZAgainstMarginals(imh50, h, om);
    const double z1 = maxZAgainstMarginals(filter::imhBackward<Model>(w, M, 1, kTheta, rng), h, om);
    std::printf("max z vs FFBSm marginals over %zu steps: FFBSi %.2f, IMH K=50 %.2f (acceptance %.3f), IMH K=1 %.2f\n",
                T + 1, zf, z50, imh50.acceptanceRate(), z1);
    // 21 steps, z ~ N(0, 1) (M = 4000 i.i.d. draws): P(max |z| > 4) ≈ 1.3e-3.
    EXPECT_LT(zf, 4.0);
    EXPECT_LT(z50, 4.0);
}

TEST(BackwardSmoother, TheKernelIsBuiltFromTheGivenNoise)
{
    // θ reaches the model's Kernel: with θ' = (ρ = −0.9, q = 0.5) instead of
    // the filter's (0.9, 1), FFBSi reproduces the FFBSm marginals under θ' and
    // not those under θ (on the same particle system).
    const size_t T = 10, N = 150, M = 4000;
    const auto y = simulateObservations(T, 12);
    const auto h = bootstrapFilter(y, N, 0.5, filter::Resampling::Systematic, 4);
    const Model::Noise other{-0.9, 0.5};
    const Window w(h, 0, 0, T);
    Rng rng = Rng::stream(18, Stream::Smoother);
    const auto r = filter::ffbsi<Model>(w, M, other, rng);
    EXPECT_EQ(r.density_evaluations, M * N * T);
    const double z_other = maxZAgainstMarginals(r, h, ffbsmMarginals(h, other));
    const double z_theta = maxZAgainstMarginals(r, h, ffbsmMarginals(h, kTheta));
    std::printf("max z of FFBSi(θ') vs FFBSm(θ'): %.2f, vs FFBSm(θ): %.2f\n", z_other, z_theta);
    // 11 steps, z ~ N(0, 1): P(max |z| > 4) ≈ 7e-4.
    EXPECT_LT(z_other, 4.0);
    EXPECT_GT(z_theta, 10.0);
}

TEST(BackwardSmoother, AliasTableDrawsWithTheRightFrequencies)
{
    const std::vector<double> w{0.5, 0.0, 0.2, 0.25, 0.05};
    std::vector<double> lw;
    for (double x : w) lw.push_back(std::log(x) + 3.0);  // unnormalised, one −inf
    filter::AliasTable a;
    ASSERT_TRUE(a.build(lw));
    Rng rng = Rng::stream(1, Stream::Test);
    const size_t n = 200000;
    std::vector<size_t> c(w.size(), 0);
    for (size_t k = 0; k < n; ++k) ++c[a.draw(rng)];
    EXPECT_EQ(c[1], 0u);
    for (size_t i = 0; i < w.size(); ++i)  // 5 binomial sd
        EXPECT_NEAR(double(c[i]) / n, w[i], 5 * std::sqrt(w[i] * (1 - w[i]) / n) + 1e-12) << i;
    EXPECT_FALSE(a.build({-INFINITY, std::nan("")}));
}

TEST(BackwardSmoother, DrawFromLogWeightsNeverPicksAZeroWeight)
{
    Rng rng = Rng::stream(2, Stream::Test);
    std::vector<double> scratch;
    uint32_t j = 99;
    const std::vector<double> lw{-INFINITY, 0.0, -INFINITY};
    for (int k = 0; k < 1000; ++k)
    {
        ASSERT_TRUE(filter::drawFromLogWeights(lw, rng, scratch, j));
        ASSERT_EQ(j, 1u);
    }
    EXPECT_FALSE(filter::drawFromLogWeights({-INFINITY, -INFINITY}, rng, scratch, j));
}

TEST(BackwardSmoother, WindowsAreCheckedAndControlsReturned)
{
    const auto y = simulateObservations(10, 1);
    auto h = bootstrapFilter(y, 50, 0.5, filter::Resampling::Systematic, 1);
    for (size_t t = 0; t < h.size(); ++t) ASSERT_EQ(h[t].u.step, t);
    EXPECT_THROW(Window(h, 0, 3, 11), std::out_of_range);
    EXPECT_THROW(Window(h, 5, 3, 8), std::out_of_range);
    EXPECT_THROW(Window(h, 0, 6, 5), std::out_of_range);
    EXPECT_THROW(Window(std::vector<Record>{}, 0, 0, 0), std::out_of_range);
    // A trimmed history: records 0..6 are steps 4..10.
    std::vector<Record> tail(h.begin() + 4, h.end());
    const Window w(tail, 4, 6, 10);
    EXPECT_EQ(&w.at(6), &tail[2]);
    EXPECT_EQ(w.length(), 5u);
    Rng rng = Rng::stream(3, Stream::Smoother);
    for (int method = 0; method < 2; ++method)
    {
        const auto r = method == 0 ? filter::ffbsi<Model>(w, 5, kTheta, rng)
                                   : filter::imhBackward<Model>(w, 5, 2, kTheta, rng);
        ASSERT_EQ(r.t0, 6u);
        ASSERT_EQ(r.t1, 10u);
        ASSERT_EQ(r.controls.size(), 5u);
        EXPECT_EQ(r.controls[0].step, 6u);
        EXPECT_EQ(r.controls[4].step, 10u);
        ASSERT_EQ(r.trajectories.size(), 5u);
        for (const auto& tr : r.trajectories)
            for (size_t k = 0; k < 5; ++k) EXPECT_EQ(tr.pose[k], h[6 + k].particles[tr.index[k]]);
    }
    // All weights zero at a step: a clear error naming the step.
    tail[2].logw.assign(tail[2].logw.size(), -INFINITY);
    try
    {
        filter::imhBackward<Model>(w, 5, 2, kTheta, rng);
        ADD_FAILURE() << "no throw";
    }
    catch (const std::runtime_error& e)
    {
        EXPECT_NE(std::string(e.what()).find("step 6"), std::string::npos) << e.what();
    }
}

TEST(BackwardSmootherConfig, IniRoundTripAndStrictErrors)
{
    filter::BackwardSmootherConfig c;
    c.trajectories = 7;
    c.method = filter::SmootherMethod::Imh;
    c.mh_steps = 3;
    config::IniWriter out;
    c.toIni(out);
    auto ini = config::IniReader::fromText(out.str(), "mem.ini");
    filter::BackwardSmootherConfig d;
    d.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(d.trajectories, 7u);
    EXPECT_EQ(d.method, filter::SmootherMethod::Imh);
    EXPECT_EQ(d.mh_steps, 3u);
    auto g = config::IniReader::fromText("[smoother]\nmethod = genealogy\n", "mem.ini");
    d.fromIni(g);
    EXPECT_EQ(d.method, filter::SmootherMethod::Genealogy);
    EXPECT_STREQ(filter::smootherMethodName(d.method), "genealogy");

    auto bad = config::IniReader::fromText("[smoother]\nmethod = rejection\n", "ini/x.ini");
    try
    {
        d.fromIni(bad);
        ADD_FAILURE() << "no throw";
    }
    catch (const InputError& e)
    {
        const std::string m = e.what();
        EXPECT_NE(m.find("ini/x.ini"), std::string::npos) << m;
        EXPECT_NE(m.find("ffbsi, imh"), std::string::npos) << m;
    }
    auto zero = config::IniReader::fromText("[smoother]\nmh_steps = 0\n", "ini/x.ini");
    EXPECT_THROW(d.fromIni(zero), InputError);
    auto junk = config::IniReader::fromText("[smoother]\ntrajectories = 3x\n", "ini/x.ini");
    EXPECT_THROW(d.fromIni(junk), InputError);
    auto typo = config::IniReader::fromText("[smoother]\nmh_step = 2\n", "ini/x.ini");
    filter::BackwardSmootherConfig e;  // fresh: see FailedFromIniLeavesTheConfigUnchanged
    e.fromIni(typo);
    EXPECT_THROW(typo.checkUnknown(), InputError);
    // validate() for values set in code.
    filter::BackwardSmootherConfig f;
    f.trajectories = 0;
    try
    {
        f.validate("smooth");
        ADD_FAILURE() << "no throw";
    }
    catch (const InputError& e)
    {
        EXPECT_STREQ(e.what(), "smooth: [smoother] trajectories = 0: must be >= 1 and <= 1000000");
    }
}

TEST(BackwardSmootherConfig, FailedFromIniLeavesTheConfigUnchanged)
{
    // A rejected value must not stay in the struct: the next fromIni of a
    // file that does not even contain the key would fail with
    // "[smoother] mh_steps = 0" (found while porting the tests).
    filter::BackwardSmootherConfig d;
    auto zero = config::IniReader::fromText("[smoother]\nmh_steps = 0\n", "ini/x.ini");
    EXPECT_THROW(d.fromIni(zero), InputError);
    EXPECT_EQ(d.mh_steps, filter::BackwardSmootherConfig{}.mh_steps);
    auto other = config::IniReader::fromText("[smoother]\ntrajectories = 5\n", "ini/y.ini");
    EXPECT_NO_THROW(d.fromIni(other));
}

// ---------------------------------------------------------------------------
// The real motion model on the thesis world.
namespace
{
using test::thesisWorld;
using test::World;
using VelocityFilter = filter::ParticleFilter<motion::VelocityModel>;

/// Runs `pf` over the world's T steps with the test-local range sensor.
void runFilter(VelocityFilter& pf, const World& w)
{
    test::RangeSensor sensor(w.beacons, 2.0);
    test::runOnWorld(pf, w, sensor, [](size_t, const filter::StepStats&) {});
}
}  // namespace

TEST(BackwardSmoother, SmoothedTrajectoriesAreCloserToTheTruthOnTheThesisWorld)
{
    const size_t T = 60, M = 20;
    double err_f = 0, err_ffbsi = 0, err_imh = 0, acc = 0, distinct_f = 0, distinct_i = 0;
    size_t n = 0;
    const uint32_t seeds = 4;
    for (uint32_t seed = 1; seed <= seeds; ++seed)
    {
        const World w = thesisWorld(T, 2.0, seed);
        filter::FilterConfig cfg;
        cfg.init = filter::FilterConfig::Init::Gaussian;  // start at the truth (200, 170, 0)
        VelocityFilter pf(cfg, motion::VelocityNoise{}, 40 + seed);
        pf.initialize();
        runFilter(pf, w);
        const auto win = filter::windowOf(pf, 0, T);
        filter::BackwardSmootherConfig sc;
        sc.trajectories = M;
        Rng rng = Rng::stream(seed, Stream::Smoother);
        const auto rf = filter::backwardSmooth<motion::VelocityModel>(win, sc, motion::VelocityNoise{}, rng);
        sc.method = filter::SmootherMethod::Imh;
        const auto ri = filter::smoothWindow(pf, 0, T, sc, motion::VelocityNoise{}, rng);
        acc += ri.acceptanceRate() / seeds;
        // Diversity at the window's start: distinct particles among the M trajectories.
        for (const auto* r : {&rf, &ri})
        {
            std::vector<uint32_t> first;
            for (const auto& tr : r->trajectories) first.push_back(tr.index[5]);
            std::sort(first.begin(), first.end());
            (r == &rf ? distinct_f : distinct_i) +=
                double(std::unique(first.begin(), first.end()) - first.begin()) / seeds;
        }
        // Steps 5 .. T−5: away from the start (known) and the end (smoother = filter).
        for (size_t t = 5; t + 5 <= T; ++t)
        {
            const auto& rec = win.at(t);
            std::vector<double> wt;
            filter::normaliseLogWeights(rec.logw, wt);
            double fx = 0, fy = 0;
            for (size_t i = 0; i < wt.size(); ++i) fx += wt[i] * rec.particles.x[i], fy += wt[i] * rec.particles.y[i];
            err_f += std::hypot(fx - w.truth[t].x, fy - w.truth[t].y);
            for (const auto* r : {&rf, &ri})
            {
                double sx = 0, sy = 0;
                for (const auto& tr : r->trajectories) sx += tr.pose[t].x / M, sy += tr.pose[t].y / M;
                (r == &rf ? err_ffbsi : err_imh) += std::hypot(sx - w.truth[t].x, sy - w.truth[t].y);
            }
            ++n;
        }
    }
    err_f /= n;
    err_ffbsi /= n;
    err_imh /= n;
    std::printf("thesis world, mean position error: filter %.3f m, FFBSi %.3f m, IMH K=2 %.3f m (acceptance %.3f)\n",
                err_f, err_ffbsi, err_imh, acc);
    std::printf("distinct particles at step 5 among %zu trajectories: FFBSi %.1f, IMH %.1f\n", M, distinct_f,
                distinct_i);
    // The brief's criterion: closer to the truth on average than the filter. (The
    // IMH kernel's acceptance is low here — the transition density is far narrower
    // than the filtering spread, Γ's std being 0.01 rad — so IMH stays close to
    // the genealogy and gains less than FFBSi.)
    EXPECT_LT(err_ffbsi, err_f);
    EXPECT_LT(err_imh, err_f);
}

TEST(BackwardSmoother, GenealogyFollowsTheFiltersAncestorsExactly)
{
    // method = genealogy: every trajectory is one of the filter's own paths
    // (index[k] = a_{k+1}[index[k+1]]), whatever the transition density says;
    // the density is never evaluated.
    const size_t T = 40;
    const World w = thesisWorld(T, 2.0, 3);
    filter::FilterConfig cfg;
    cfg.init = filter::FilterConfig::Init::Gaussian;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 17);
    pf.initialize();
    size_t resampled = 0;
    test::RangeSensor sensor(w.beacons, 2.0);
    test::runOnWorld(pf, w, sensor, [&](size_t, const filter::StepStats& st) { resampled += st.resampled; });
    ASSERT_GT(resampled, 5u);  // otherwise the ancestors are the identity and the test says little
    const auto win = filter::windowOf(pf, 0, T);
    filter::BackwardSmootherConfig sc;
    sc.trajectories = 20;
    sc.method = filter::SmootherMethod::Genealogy;
    Rng rng = Rng::stream(5, Stream::Smoother);
    const auto r = filter::backwardSmooth<motion::VelocityModel>(win, sc, motion::VelocityNoise{}, rng);
    EXPECT_EQ(r.density_evaluations, 0u);
    ASSERT_EQ(r.trajectories.size(), 20u);
    for (const auto& tr : r.trajectories)
        for (size_t t = 0; t < T; ++t)
        {
            const auto& next = win.at(t + 1);
            EXPECT_EQ(tr.index[t], next.ancestors[tr.index[t + 1]]) << "step " << t;
            EXPECT_EQ(tr.pose[t].x, win.at(t).particles.x[tr.index[t]]);
        }
    // FFBSi, which re-selects ancestors by the transition density, leaves the
    // genealogy at some step.
    sc.method = filter::SmootherMethod::Ffbsi;
    const auto f = filter::backwardSmooth<motion::VelocityModel>(win, sc, motion::VelocityNoise{}, rng);
    size_t off = 0;
    for (const auto& tr : f.trajectories)
        for (size_t t = 0; t < T; ++t) off += tr.index[t] != win.at(t + 1).ancestors[tr.index[t + 1]];
    EXPECT_GT(off, 0u);
    EXPECT_EQ(f.density_evaluations, 20u * cfg.particles * T);  // M·N·T
}

TEST(BackwardSmoother, WindowOfATrimmedFilterHistory)
{
    const World w = thesisWorld(30, 2.0, 9);
    filter::FilterConfig cfg;
    cfg.particles = 200;
    cfg.init = filter::FilterConfig::Init::Gaussian;
    VelocityFilter pf(cfg, motion::VelocityNoise{}, 5);
    pf.initialize();
    runFilter(pf, w);
    pf.trimHistory(12);  // records are steps 19..30
    ASSERT_EQ(pf.firstHistoryStep(), 19u);
    const auto win = filter::lastWindow(pf, 8);
    EXPECT_EQ(win.t0, 22u);
    EXPECT_EQ(win.t1, 30u);
    const auto all = filter::lastWindow(pf, 100);  // clamped to the history
    EXPECT_EQ(all.t0, 19u);
    EXPECT_THROW(filter::windowOf(pf, 18, 30), std::out_of_range);
    filter::BackwardSmootherConfig sc;
    sc.method = filter::SmootherMethod::Imh;
    Rng rng = Rng::stream(4, Stream::Smoother);
    const auto r = filter::backwardSmooth<motion::VelocityModel>(win, sc, motion::VelocityNoise{}, rng);
    ASSERT_EQ(r.trajectories.size(), 3u);
    for (const auto& tr : r.trajectories)
        for (size_t k = 0; k < win.length(); ++k)
        {
            EXPECT_EQ(tr.pose[k].x, pf.history()[win.t0 - 19 + k].particles.x[tr.index[k]]);
            EXPECT_LT(std::hypot(tr.pose[k].x - w.truth[win.t0 + k].x, tr.pose[k].y - w.truth[win.t0 + k].y), 15.0);
        }
    // smoothWindow on the same window and stream gives the same trajectories.
    Rng a = Rng::stream(6, Stream::Smoother), b = Rng::stream(6, Stream::Smoother);
    const auto r1 = filter::smoothWindow(pf, win.t0, win.t1, sc, motion::VelocityNoise{}, a);
    const auto r2 = filter::backwardSmooth<motion::VelocityModel>(win, sc, motion::VelocityNoise{}, b);
    ASSERT_EQ(r1.trajectories.size(), r2.trajectories.size());
    for (size_t m = 0; m < r1.trajectories.size(); ++m) EXPECT_EQ(r1.trajectories[m].index, r2.trajectories[m].index);
    EXPECT_EQ(r1.controls.size(), win.length());
    EXPECT_EQ(r1.controls.back().v, 3.0);
}
