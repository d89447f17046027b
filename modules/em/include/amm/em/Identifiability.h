// Identifiability of one channel's coefficients from the Fisher information
// (docs/em.md#identifiability).
//
// Glossary
//   θ             learned parameters of channel c: (a_cv, a_cw, a_c1) and, with
//                 learn_bias, b_c
//   I             observed Fisher information of the data at the optimum,
//                 I = −∂²L/∂θ² (no prior), in the natural coordinates (a, b)
//   D             diag(√I_kk);  I_s = D⁻¹ I D⁻¹ the scale-free (unit-diagonal) form
//   N             null space of I_s: eigenvectors with eigenvalue ≤ null_tol
//   Σ             D⁻¹ I_s⁺ D⁻¹, covariance of θ̂ on the determined subspace
//   s_op          effective variance r_opᵀ a at an operating point (r₁, r₂) of the
//                 model's regressors, r_op = (r₁², r₂², 1); se(s_op)² = r_opᵀ Σ r_op
//
// A linear function fᵀθ is determined by the data iff D⁻¹f has no component in N
// (otherwise the data say nothing about it: its standard error is ∞). A
// coefficient is reported "determined" when se(θ_k)/|θ_k| < rel_se_max (for the
// bias: se(b)/√s_op). With constant controls r_t ≡ r, I = r rᵀ·κ has rank one:
// no coefficient is determined, but s = rᵀa is.
//
// An estimate of I that is indefinite (Louis' identity on few informative
// steps: docs/em.md#observed-information) gives no unconditional standard
// error along its negative directions. Effective variances and the other
// coefficients then get a conditional one: the fewest coefficients whose
// holding at their estimates leaves the information of the others positive
// definite (of those, the least informed relative to their size: smallest
// Σ I_kk·a_k²) are held, and se(fᵀθ)² = f_Kᵀ (I_KK)⁻¹ f_K over the kept set K —
// only while the held coefficients carry at most max_held_fraction of the
// variance at the operating point (and of fᵀa, for a variance); otherwise ∞.
// A held coefficient itself has no standard error. A negative diagonal entry
// makes the estimate indefinite too: the scaled form zeroes its row, so the
// errors the pseudo-inverse gives the others are conditional on it, and are
// marked and guarded as such.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "amm/motion/NoiseTable.h"

namespace amm::em
{
struct Identifiability
{
    int channel = 0;  ///< the model's channel index
    /// The model's names, for summary(): a_Vv … (velocity) or a_Xt … (odometry).
    motion::NoiseNames names{"?", {{"?", "?", "?"}}, {{"?", "?", "?"}}, {{"?", "?"}}};
    bool has_bias = false;  ///< θ includes b_c (4 coordinates instead of 3)
    size_t samples = 0;

    Eigen::MatrixXd fisher;       ///< I in (a_v, a_w, a_1[, b])
    Eigen::VectorXd eigenvalues;  ///< of I, ascending
    double smallest_eigenvalue = 0;
    double condition_number = std::numeric_limits<double>::infinity();  ///< of I (unit-dependent)
    double scaled_condition_number = std::numeric_limits<double>::infinity();  ///< of I_s
    int rank = 0;  ///< dim θ − dim N

    std::array<double, 3> a{};                 ///< estimate
    std::array<double, 3> a_std_error{};       ///< ∞ where the information gives none
    std::array<bool, 3> a_determined{};        ///< se/a < rel_se_max and no null component
    std::array<bool, 3> a_at_floor{};          ///< held at a_min by the bound
    std::array<bool, 3> a_conditional{};       ///< a_std_error is conditional on `held`
    double b = 0, b_std_error = std::numeric_limits<double>::infinity();
    bool b_determined = false;
    bool b_conditional = false;  ///< b_std_error is conditional on `held`

    motion::Regressor op;  ///< operating point (mean regressor unless given)
    double op_variance = 0, op_variance_std_error = std::numeric_limits<double>::infinity();
    bool op_variance_determined = false;
    /// op_variance_std_error is conditional on the `held` coefficients.
    bool op_variance_conditional = false;

    /// Coordinates held at their estimates for conditional standard errors of
    /// effective variances; empty unless the information is indefinite.
    std::vector<int> held;

    double rel_se_max = 0.3;
    double null_tol = 1e-9;
    double max_held_fraction = 0.25;

    /// Builds the report from the information matrix (3×3 or 4×4) at θ̂.
    static Identifiability analyse(int channel, const motion::NoiseNames& names, const Eigen::MatrixXd& fisher,
                                   const std::array<double, 3>& a, double b, bool has_bias, size_t samples,
                                   const motion::Regressor& op, double rel_se_max,
                                   const std::array<bool, 3>& at_floor = {});

    /// Effective variance rᵀ a at regressor values r and its standard error (∞
    /// when the data do not determine it); `determined` tells whether r lies in
    /// the determined subspace and the relative error is below rel_se_max.
    /// Where the information is indefinite the standard error may be the
    /// conditional one (see the top of this file; varianceConditional says so).
    double variance(const motion::Regressor& r) const;
    double varianceStdError(const motion::Regressor& r) const;
    bool varianceDetermined(const motion::Regressor& r) const;
    bool varianceConditional(const motion::Regressor& r) const;

    /// Names of the held coefficients (and bias), e.g. {"a_Vw"}.
    std::vector<std::string> heldNames() const;
    /// The same joined with `separator`, e.g. "a_Vw, a_V1" (empty when none).
    std::string heldList(const std::string& separator) const;

    /// True iff every coefficient a_k (k = 0..2) is determined.
    bool allCoefficientsDetermined() const
    {
        return a_determined[0] && a_determined[1] && a_determined[2];
    }

    /// Several lines of plain text, e.g. "only the total variance is determined".
    std::string summary() const;

    // Internals kept for variance(v, w): Σ, D and the null basis in scaled coordinates.
    Eigen::MatrixXd covariance;
    Eigen::VectorXd scale;       ///< D
    Eigen::MatrixXd null_basis;  ///< columns span N (scaled coordinates)
    Eigen::MatrixXd held_covariance;  ///< (I_KK)⁻¹ in place, zero rows and columns for `held`

   private:
    /// Standard error of fᵀθ (∞ if f has a null component).
    double linearStdError(const Eigen::VectorXd& f) const;
    /// linearStdError, or where that is ∞ or the information has a negative
    /// diagonal entry the conditional one (`conditional` says which).
    double stdError(const Eigen::VectorXd& f, bool& conditional) const;
    /// Chooses `held` and held_covariance when the information is indefinite.
    void holdUntilPositive();
    /// f's standard error conditional on `held` (∞ if they carry too much of s,
    /// or f depends on held coordinates alone).
    double conditionalStdError(const Eigen::VectorXd& f) const;
    Eigen::VectorXd varianceFunctional(const motion::Regressor& r) const;
};

}  // namespace amm::em
