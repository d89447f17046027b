// Expected complete-data log-likelihood of one noise channel (docs/em.md#the-m-step;
// corrects the bracket and sign of thesis eq. 3.38).
//
// Glossary
//   c             a channel of the motion model (velocity: V, W, Γ; odometry: X, Y, P)
//   r_t           regressor (r₁², r₂², 1) of the control (velocity: (v², w², 1))
//   a             coefficients (a_cv, a_cw, a_c1);  s_t(a) = r_tᵀ a  (variance)
//   b             bias b_c;  e_t = d_t − b  with d_t = V − v, W − w or Γ
//   q_t(b)        E[e_t²] over the two branches = m2_t − 2·b·m1_t + b²  (MStepData.h)
//   η             log a (the M-step's coordinates)
//
//   L(a, b) = −½ Σ_t [log 2π + log s_t + q_t(b)/s_t]
//   ∂L/∂a_k      = −½ Σ r_tk (1/s_t − q_t/s_t²)
//   ∂²L/∂a_k∂a_l =  ½ Σ r_tk r_tl (1/s_t² − 2 q_t/s_t³)
//   ∂L/∂b        =    Σ (m1_t − b)/s_t,    ∂²L/∂b² = −Σ 1/s_t
//   ∂²L/∂a_k∂b   =  − Σ r_tk (m1_t − b)/s_t²
// In η = log a:  ∂L/∂η_k = a_k ∂L/∂a_k,  ∂²L/∂η_k∂η_l = a_k a_l ∂²L/∂a_k∂a_l + δ_kl a_k ∂L/∂a_k,
//                ∂²L/∂η_k∂b = a_k ∂²L/∂a_k∂b.
// Given a, L is quadratic in b with maximiser b*(a) = Σ (m1_t/s_t) / Σ (1/s_t)
// (weighted least squares).
//
// Observed information by Louis' identity (docs/em.md#observed-information): with the
// rows grouped by the J smoothed trajectories they come from, L = Σ_j L_j, and
//   I_obs(θ) = E[−∂²ℓ_c | y] − Cov[∂ℓ_c | y] ≈ −∂²L/J − Cov_j(∂L_j)
// (sample covariance over the trajectories, divisor J − 1). The first term is
// the complete-data information of one data set; the second is the information
// the smoothing leaves missing. Within a trajectory the two velocity branches
// are averaged (their own variance is not subtracted).
//
// Banded covariance: with c_jt = ∂ℓ_jt − mean_j ∂ℓ_jt the centred score of
// trajectory j's t-th row, Cov_j(∂L_j) = 1/(J−1) Σ_j Σ_t Σ_t' c_jt c_jt'ᵀ. Steps
// far apart are nearly independent under the smoothing distribution, but each
// of their T² terms adds Monte Carlo noise: with few trajectories (tens) and most
// of the information missing, the difference of the two terms is then noise.
// Keeping |t − t'| ≤ band only (a lag window, as in spectral variance
// estimators) removes that noise at the price of the correlations beyond the
// band; band ≥ T gives the plain sample covariance. The automatic band is
// Geyer's (1992) initial positive sequence on the lag sums
// γ(ℓ) = tr(D⁻¹ C(ℓ) D⁻¹), C(ℓ) = 1/(J−1) Σ_j Σ_t c_jt c_j,t+ℓᵀ (symmetrised),
// D² = diag of the complete-data information on a: pairs Γ_m = γ(2m) + γ(2m+1) are
// added while they stay positive, so the band is 2m + 1 at the first Γ_m ≤ 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "amm/em/MStepData.h"

namespace amm::em
{
class ChannelLikelihood
{
   public:
    /// Value, gradient and Hessian in the coordinates (a_v, a_w, a_1, b) or (η_v, η_w, η_1, b).
    struct Eval
    {
        double value = 0;
        Eigen::Vector4d grad = Eigen::Vector4d::Zero();
        Eigen::Matrix4d hess = Eigen::Matrix4d::Zero();
    };

    explicit ChannelLikelihood(const ChannelRows& rows);

    size_t size() const { return rows_.size(); }
    /// Σ w over the rows: the number of transitions they stand for.
    double weight() const { return weight_; }

    /// L(a, b); −∞ if some s_t ≤ 0.
    double value(const Eigen::Vector3d& a, double b) const;
    /// L with its analytic derivatives in (a, b).
    Eval evaluate(const Eigen::Vector3d& a, double b) const;
    /// L with its analytic derivatives in (η = log a, b).
    Eval evaluateLog(const Eigen::Vector3d& eta, double b) const;

    /// Closed-form maximiser of L over b for fixed a (weighted least squares).
    double optimalBias(const Eigen::Vector3d& a) const;
    /// Mean over samples of E[e²](b) — the prototype's effective-variance M-step.
    double meanSquaredError(double b) const;
    /// Mean regressor (1/n) Σ r_t.
    Eigen::Vector3d meanRegressor() const;

    /// Score of each group in (a, b): column g = ∂L_g/∂(a, b), where L_g sums
    /// the rows i with group[i] == g (g < groups; group.size() == size()).
    Eigen::Matrix<double, 4, Eigen::Dynamic> groupScores(const Eigen::Vector3d& a, double b,
                                                         const std::vector<uint32_t>& group, size_t groups) const;
    /// Louis' identity in (a, b) at (a, b) from `groups` ≥ 2 trajectories:
    /// −∂²L/J − Cov_j(∂L_j), the covariance banded at `band` rows (the t-th row
    /// of every group is taken to be the same step; kAutoBand: Geyer's rule
    /// above). The band used goes to *band_used if given. Throws
    /// std::invalid_argument on a bad grouping.
    static constexpr size_t kAutoBand = std::numeric_limits<size_t>::max();
    Eigen::Matrix4d louisInformation(const Eigen::Vector3d& a, double b, const std::vector<uint32_t>& group,
                                     size_t groups, size_t band, size_t* band_used = nullptr) const;

    /// Expected Fisher information in (a, b) at (a, b): ½ Σ r rᵀ/s² and Σ 1/s,
    /// zero cross terms. (The M-step's report uses the observed one, −Hessian.)
    Eigen::Matrix4d expectedFisher(const Eigen::Vector3d& a) const;

   private:
    Eigen::Vector4d rowScore(size_t i, const Eigen::Vector3d& a, double b) const;
    void checkGroups(const std::vector<uint32_t>& group, size_t groups) const;
    struct Row
    {
        Eigen::Vector3d r;
        double m1, m2;
        double w;  ///< ChannelRow::w
    };
    std::vector<Row> rows_;
    double weight_ = 0;
};

}  // namespace amm::em
