// Standard errors from Louis' identity against a model whose answer is known in
// closed form: a linear-Gaussian random walk, where the Kalman filter gives the
// exact log-likelihood ℓ(a) (so the exact observed information −∂²ℓ/∂a²) and
// forward filtering–backward sampling draws exact smoothed trajectories.
//
//   x_0 = 0;  x_t = x_{t−1} + u_t + e_t,  e_t ~ N(0, s_t),  s_t = a_v u_t² + a_w w_t² + a_1
//   y_t = x_t + n_t,  n_t ~ N(0, R)                                   t = 1..T
//
// The rows the M-step reads are those of a velocity channel with regressor
// (u², w², 1) and deviation d_t = x_t − x_{t−1} − u_t.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "amm/core/Random.h"
#include "amm/em/ChannelLikelihood.h"
#include "amm/em/MStep.h"
#include "amm/motion/VelocityModel.h"

using namespace amm;

namespace
{
constexpr double kR = 0.02;  // observation-noise variance
const Eigen::Vector3d kTruth(0.01, 0.02, 0.01);

struct World
{
    std::vector<double> u, w, y;  // index t = 1..T (0 unused)
    size_t T() const { return u.size() - 1; }
    double s(const Eigen::Vector3d& a, size_t t) const { return a(0) * u[t] * u[t] + a(1) * w[t] * w[t] + a(2); }
};

World simulate(size_t T, uint64_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test);
    World wd;
    wd.u.assign(T + 1, 0.0);
    wd.w.assign(T + 1, 0.0);
    wd.y.assign(T + 1, 0.0);
    double x = 0;
    for (size_t t = 1; t <= T; ++t)
    {
        wd.u[t] = rng.uniform(0.2, 2.0);
        wd.w[t] = rng.uniform(-1.5, 1.5);
        x += wd.u[t] + rng.gaussian(0.0, std::sqrt(wd.s(kTruth, t)));
        wd.y[t] = x + rng.gaussian(0.0, std::sqrt(kR));
    }
    return wd;
}

struct Filtered
{
    std::vector<double> m, P;  // x_t | y_1:t, t = 0..T
    double loglik = 0;
};

Filtered kalman(const World& wd, const Eigen::Vector3d& a)
{
    Filtered f;
    f.m.assign(wd.T() + 1, 0.0);
    f.P.assign(wd.T() + 1, 0.0);
    for (size_t t = 1; t <= wd.T(); ++t)
    {
        const double mp = f.m[t - 1] + wd.u[t], Pp = f.P[t - 1] + wd.s(a, t);
        const double S = Pp + kR, innov = wd.y[t] - mp;
        f.loglik -= 0.5 * (std::log(2 * M_PI * S) + innov * innov / S);
        const double K = Pp / S;
        f.m[t] = mp + K * innov;
        f.P[t] = (1 - K) * Pp;
    }
    return f;
}

/// Exact observed information −∂²ℓ/∂a² by central differences of the Kalman log-likelihood.
Eigen::Matrix3d exactInformation(const World& wd, const Eigen::Vector3d& a)
{
    Eigen::Matrix3d H;
    const Eigen::Vector3d h = 1e-3 * a;
    const auto ll = [&](const Eigen::Vector3d& x) { return kalman(wd, x).loglik; };
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
        {
            Eigen::Vector3d pp = a, pm = a, mp = a, mm = a;
            pp(i) += h(i), pp(j) += h(j);
            pm(i) += h(i), pm(j) -= h(j);
            mp(i) -= h(i), mp(j) += h(j);
            mm(i) -= h(i), mm(j) -= h(j);
            H(i, j) = (ll(pp) - ll(pm) - ll(mp) + ll(mm)) / (4 * h(i) * h(j));
        }
    return -H;
}

/// J exact smoothed trajectories under a (FFBS) as the rows of one channel.
em::MStepInput smoothedRows(const World& wd, const Eigen::Vector3d& a, size_t J, Rng& rng)
{
    const Filtered f = kalman(wd, a);
    const size_t T = wd.T();
    em::MStepInput in;
    std::vector<double> x(T + 1);
    for (size_t j = 0; j < J; ++j)
    {
        x[T] = rng.gaussian(f.m[T], std::sqrt(f.P[T]));
        for (size_t t = T; t-- > 0;)
        {
            const double G = f.P[t] / (f.P[t] + wd.s(a, t + 1));
            x[t] = rng.gaussian(f.m[t] + G * (x[t + 1] - f.m[t] - wd.u[t + 1]), std::sqrt((1 - G) * f.P[t]));
        }
        for (size_t t = 1; t <= T; ++t)
        {
            const double d = x[t] - x[t - 1] - wd.u[t];
            in.rows[0].push_back({wd.u[t] * wd.u[t], wd.w[t] * wd.w[t], d, d * d});
            in.group.push_back(static_cast<uint32_t>(j));
        }
    }
    in.rows[1] = in.rows[2] = in.rows[0];  // not learned; MStepInput keeps all three channels
    in.groups = J;
    in.mean_regressor = {1.1, 0.0};
    return in;
}

motion::NoiseTable channelZero(const Eigen::Vector3d& a)
{
    motion::NoiseTable th;
    for (int c = 0; c < 3; ++c) th.a[c] = {a(0), a(1), a(2)};
    th.learn = {true, false, false};
    return th;
}

const motion::NoiseNames& names() { return motion::VelocityNoise::names(); }

/// Standard errors of (a_v, a_w, a_1) from an information matrix.
Eigen::Vector3d stdErrors(const Eigen::Matrix3d& I) { return I.inverse().diagonal().cwiseSqrt(); }
}  // namespace

TEST(ObservedInformation, GroupScoresSumToTheGradientAndLouisSubtractsTheirCovariance)
{
    const World wd = simulate(60, 3);
    Rng rng = Rng::stream(4, Stream::Test);
    const em::MStepInput in = smoothedRows(wd, kTruth, 5, rng);
    const em::ChannelLikelihood L(in.rows[0]);
    const auto S = L.groupScores(kTruth, 0.0, in.group, in.groups);
    const auto ev = L.evaluate(kTruth, 0.0);
    EXPECT_NEAR((S.rowwise().sum() - ev.grad).norm(), 0.0, 1e-9 * ev.grad.norm() + 1e-9);
    // All trajectories alike: nothing is missing, Louis = complete-data per trajectory.
    em::MStepInput same = in;
    for (size_t i = 0; i < same.rows[0].size(); ++i) same.rows[0][i] = in.rows[0][i % wd.T()];
    const em::ChannelLikelihood Ls(same.rows[0]);
    const Eigen::Matrix4d louis = Ls.louisInformation(kTruth, 0.0, same.group, same.groups, em::ChannelLikelihood::kAutoBand);
    const Eigen::Matrix4d complete = -Ls.evaluate(kTruth, 0.0).hess / 5.0;
    EXPECT_LT((louis - complete).norm(), 1e-9 * complete.norm());
    // Unbanded, it is −∂²L/J minus the sample covariance of the group scores.
    const Eigen::Matrix<double, 4, Eigen::Dynamic> centred = S.colwise() - S.rowwise().mean();
    const Eigen::Matrix4d plain = -ev.hess / 5.0 - centred * centred.transpose() / 4.0;
    const Eigen::Matrix4d unbanded = L.louisInformation(kTruth, 0.0, in.group, in.groups, 1000000);
    EXPECT_LT((unbanded - plain).norm(), 1e-9 * plain.norm());
    EXPECT_LT((L.louisInformation(kTruth, 0.0, in.group, in.groups, wd.T()) - plain).norm(), 1e-9 * plain.norm());
    // Band 0 keeps the same-step covariances only: less subtracted (their sum is the trace).
    const Eigen::Matrix4d band0 = L.louisInformation(kTruth, 0.0, in.group, in.groups, 0);
    EXPECT_NE((band0 - plain).norm(), 0.0);
    // Different trajectories: strictly less information than the complete data.
    const Eigen::Matrix4d louis_in = L.louisInformation(kTruth, 0.0, in.group, in.groups, em::ChannelLikelihood::kAutoBand);
    const Eigen::Matrix4d complete_in = -ev.hess / 5.0;
    EXPECT_LT(louis_in(2, 2), complete_in(2, 2));
    EXPECT_THROW(L.louisInformation(kTruth, 0.0, in.group, 1, 3), std::invalid_argument);
    std::vector<uint32_t> short_group(in.group.begin(), in.group.end() - 1);
    EXPECT_THROW(L.groupScores(kTruth, 0.0, short_group, 5), std::invalid_argument);
}

TEST(ObservedInformation, LouisMatchesTheKalmanObservedInformation)
{
    // 8 000 exact smoothed trajectories of one data set: Louis' standard errors
    // within 12 % of the exact ones, the complete-data ones far below them.
    // (The Monte Carlo error of the score covariance, √(2/J) = 1.6 %, is
    // amplified by complete/observed information − 1, up to 5 here: about 4 %
    // in the standard error of a_1.)
    const World wd = simulate(300, 11);
    Rng rng = Rng::stream(12, Stream::Test);
    const em::MStepInput in = smoothedRows(wd, kTruth, 8000, rng);
    const em::MStep mstep;
    const em::Uncertainty u = mstep.observedUncertainty(in, channelZero(kTruth), names());
    ASSERT_TRUE(u.channels[0] && u.complete_data[0]);
    EXPECT_EQ(u.trajectories, 8000u);
    EXPECT_EQ(u.method, "observed (Louis)");
    const Eigen::Vector3d exact = stdErrors(exactInformation(wd, kTruth));
    for (int k = 0; k < 3; ++k)
    {
        const double louis = u.channels[0]->a_std_error[k], complete = u.complete_data[0]->a_std_error[k];
        std::printf("a_%d: exact se %.4g, Louis %.4g (%.3f), complete-data %.4g (%.3f)\n", k, exact(k), louis,
                    louis / exact(k), complete, complete / exact(k));
        EXPECT_NEAR(louis / exact(k), 1.0, 0.12) << "coefficient " << k;
        EXPECT_LT(complete / exact(k), 0.9) << "coefficient " << k;
    }
}

TEST(ObservedInformation, TheBandedCovarianceNeedsTensOfTrajectoriesNotThousands)
{
    // 40 trajectories, as many as batch EM smooths, drawn 9 times: with the
    // automatic band the median standard error is within −10 %/+20 % of the
    // exact one (the inverse of a noisy information errs high); the unbanded
    // estimate is printed beside it.
    const World wd = simulate(300, 11);
    const Eigen::Vector3d exact = stdErrors(exactInformation(wd, kTruth));
    em::MStepOptions wide;
    wide.information_band_steps = 1000000;
    std::array<std::vector<double>, 3> banded, unbanded;
    for (uint64_t draw = 0; draw < 9; ++draw)
    {
        Rng rng = Rng::stream(20 + draw, Stream::Test);
        const em::MStepInput in = smoothedRows(wd, kTruth, 40, rng);
        const em::Uncertainty u = em::MStep().observedUncertainty(in, channelZero(kTruth), names());
        const em::Uncertainty v = em::MStep(wide).observedUncertainty(in, channelZero(kTruth), names());
        EXPECT_LE(u.band_steps[0], 10u);
        for (int k = 0; k < 3; ++k)
        {
            banded[k].push_back(u.channels[0]->a_std_error[k] / exact(k));
            unbanded[k].push_back(v.channels[0]->a_std_error[k] / exact(k));
        }
    }
    const auto median = [](std::vector<double> x) {
        std::nth_element(x.begin(), x.begin() + 4, x.end());
        return x[4];
    };
    for (int k = 0; k < 3; ++k)
    {
        std::printf("a_%d: se ÷ exact over 9 draws of 40 trajectories, median: banded %.3f, unbanded %.3f\n", k,
                    median(banded[k]), median(unbanded[k]));
        EXPECT_GT(median(banded[k]), 0.9) << "coefficient " << k;
        EXPECT_LT(median(banded[k]), 1.2) << "coefficient " << k;
    }
}

TEST(ObservedInformation, NinetyPercentIntervalsCoverTheTruthInNinetyPercentOfSeeds)
{
    // Monte Carlo EM to the maximum-likelihood estimate on each of 100 seeds,
    // then Louis' standard errors at it: the intervals â ± 1.645 se cover the
    // true a in 80–98 % of the seeds (a binomial(100, 0.9) count falls outside
    // with probability 0.3 %); the complete-data intervals are narrower and
    // cover less.
    constexpr int kSeeds = 100;
    constexpr double z = 1.6449;
    em::MStepOptions opt;
    opt.prior_weight = 0.0;
    const em::MStep mstep(opt);
    std::array<int, 4> louis_hits{}, complete_hits{};
    const motion::Regressor op{1.1, 0.0};
    for (int seed = 1; seed <= kSeeds; ++seed)
    {
        const World wd = simulate(300, 1000 + static_cast<uint64_t>(seed));
        Rng rng = Rng::stream(static_cast<uint64_t>(seed), Stream::Test, 1);
        motion::NoiseTable th = channelZero(kTruth);
        for (int it = 0; it < 15; ++it)
        {
            const em::MStepInput in = smoothedRows(wd, Eigen::Vector3d(th.a[0][0], th.a[0][1], th.a[0][2]), 100, rng);
            th.a[0] = mstep.runChannel(in.rows[0], 0, th, false, op, names(), in.groups).a;
        }
        const Eigen::Vector3d est(th.a[0][0], th.a[0][1], th.a[0][2]);
        const em::Uncertainty u = mstep.observedUncertainty(smoothedRows(wd, est, 40, rng), th, names(), op);
        const double s_true = op.r1 * op.r1 * kTruth(0) + kTruth(2);
        for (int k = 0; k < 4; ++k)
        {
            const auto covers = [&](const em::Identifiability& id) {
                if (k == 3) return std::abs(id.op_variance - s_true) <= z * id.op_variance_std_error;
                return std::abs(est(k) - kTruth(k)) <= z * id.a_std_error[k];
            };
            louis_hits[k] += covers(*u.channels[0]);
            complete_hits[k] += covers(*u.complete_data[0]);
        }
    }
    const char* label[] = {"a_v", "a_w", "a_1", "s(op)"};
    for (int k = 0; k < 4; ++k)
    {
        std::printf("%s: Louis covers %d/%d, complete-data %d/%d\n", label[k], louis_hits[k], kSeeds,
                    complete_hits[k], kSeeds);
        EXPECT_GE(louis_hits[k], 80) << label[k];
        EXPECT_LE(louis_hits[k], 98) << label[k];
        EXPECT_LT(complete_hits[k], louis_hits[k]) << label[k];
    }
}
