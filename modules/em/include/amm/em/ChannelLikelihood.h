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
// Observed information by Louis' identity (docs/em.md#standard-errors): with the
// rows grouped by the J smoothed trajectories they come from, L = Σ_j L_j, and
//   I_obs(θ) = E[−∂²ℓ_c | y] − Cov[∂ℓ_c | y] ≈ −∂²L/J − Cov_j(∂L_j)
// (sample covariance over the trajectories, divisor J − 1). The first term is
// the complete-data information of one data set; the second is the information
// the smoothing leaves missing. Within a trajectory the two velocity branches
// are averaged (their own variance is not subtracted).
#pragma once

#include <Eigen/Core>
#include <cstdint>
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
    /// −∂²L/J − Cov_j(∂L_j). Throws std::invalid_argument on a bad grouping.
    Eigen::Matrix4d louisInformation(const Eigen::Vector3d& a, double b, const std::vector<uint32_t>& group,
                                     size_t groups) const;

    /// Expected Fisher information in (a, b) at (a, b): ½ Σ r rᵀ/s² and Σ 1/s,
    /// zero cross terms. (The M-step's report uses the observed one, −Hessian.)
    Eigen::Matrix4d expectedFisher(const Eigen::Vector3d& a) const;

   private:
    struct Row
    {
        Eigen::Vector3d r;
        double m1, m2;
    };
    std::vector<Row> rows_;
};

}  // namespace amm::em
