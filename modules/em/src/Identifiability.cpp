#include "amm/em/Identifiability.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace amm::em
{
namespace
{
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt(double x)
{
    if (std::isinf(x)) return "inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return buf;
}
}  // namespace

Identifiability Identifiability::analyse(int channel, const motion::NoiseNames& names, const Eigen::MatrixXd& fisher,
                                         const std::array<double, 3>& a, double b, bool has_bias, size_t samples,
                                         const motion::Regressor& op, double rel_se_max,
                                         const std::array<bool, 3>& at_floor)
{
    Identifiability id;
    id.channel = channel;
    id.names = names;
    id.has_bias = has_bias;
    id.samples = samples;
    id.a = a;
    id.b = b;
    id.a_at_floor = at_floor;
    id.op = op;
    id.rel_se_max = rel_se_max;
    const int n = has_bias ? 4 : 3;
    id.fisher = 0.5 * (fisher.topLeftCorner(n, n) + fisher.topLeftCorner(n, n).transpose());

    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> raw(id.fisher, Eigen::EigenvaluesOnly);
    id.eigenvalues = raw.eigenvalues();
    id.smallest_eigenvalue = id.eigenvalues(0);
    id.condition_number =
        id.eigenvalues(0) > 0 ? id.eigenvalues(n - 1) / id.eigenvalues(0) : kInf;

    // Scale-free form: coefficients of v², w² and 1 differ by orders of magnitude.
    id.scale.resize(n);
    for (int k = 0; k < n; ++k)
    {
        const double d = id.fisher(k, k);
        id.scale(k) = d > 0 ? std::sqrt(d) : 0.0;
    }
    Eigen::MatrixXd Is = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            if (id.scale(i) > 0 && id.scale(j) > 0)
                Is(i, j) = id.fisher(i, j) / (id.scale(i) * id.scale(j));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Is);
    const Eigen::VectorXd lam = es.eigenvalues();
    const Eigen::MatrixXd U = es.eigenvectors();
    id.scaled_condition_number = lam(0) > id.null_tol ? lam(n - 1) / lam(0) : kInf;

    Eigen::MatrixXd Ipinv = Eigen::MatrixXd::Zero(n, n);
    std::vector<int> nulls;
    for (int i = 0; i < n; ++i)
    {
        if (lam(i) > id.null_tol)
            Ipinv += (1.0 / lam(i)) * U.col(i) * U.col(i).transpose();
        else
            nulls.push_back(i);
    }
    id.rank = n - static_cast<int>(nulls.size());
    id.null_basis.resize(n, static_cast<Eigen::Index>(nulls.size()));
    for (size_t i = 0; i < nulls.size(); ++i) id.null_basis.col(static_cast<Eigen::Index>(i)) = U.col(nulls[i]);
    Eigen::VectorXd Dinv(n);
    for (int k = 0; k < n; ++k) Dinv(k) = id.scale(k) > 0 ? 1.0 / id.scale(k) : 0.0;
    id.covariance = Dinv.asDiagonal() * Ipinv * Dinv.asDiagonal();

    // Indefinite (a negative direction, or a negative diagonal entry, which the scaling zeroes).
    if (lam(0) < -id.null_tol || (id.fisher.diagonal().array() < 0).any()) id.holdUntilPositive();
    for (int k = 0; k < n; ++k)
    {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
        e(k) = 1.0;
        bool conditional = false;
        const double se = id.stdError(e, conditional);
        (k < 3 ? id.a_std_error[k] : id.b_std_error) = se;
        (k < 3 ? id.a_conditional[k] : id.b_conditional) = conditional;
    }
    for (int k = 0; k < 3; ++k)
        id.a_determined[k] = std::isfinite(id.a_std_error[k]) && !at_floor[k] &&
                             id.a_std_error[k] < rel_se_max * std::abs(a[k]);
    id.op_variance = id.variance(op);
    id.op_variance_std_error = id.stdError(id.varianceFunctional(op), id.op_variance_conditional);
    id.op_variance_determined = id.varianceDetermined(op);
    if (has_bias)
        id.b_determined = std::isfinite(id.b_std_error) &&
                          id.b_std_error < rel_se_max * std::sqrt(std::max(id.op_variance, 0.0));
    return id;
}

double Identifiability::linearStdError(const Eigen::VectorXd& f) const
{
    const Eigen::Index n = f.size();
    // f has a null component iff it is not determined; test in scaled coordinates.
    Eigen::VectorXd fs(n);
    for (Eigen::Index k = 0; k < n; ++k)
    {
        if (scale(k) > 0)
            fs(k) = f(k) / scale(k);
        else if (f(k) != 0)
            return kInf;  // a coordinate the data carry no information about
        else
            fs(k) = 0;
    }
    const double norm = fs.norm();
    if (norm == 0) return 0.0;
    if (null_basis.cols() > 0 && (null_basis.transpose() * fs).norm() > 1e-6 * norm) return kInf;
    const double var = f.dot(covariance * f);
    return std::sqrt(std::max(var, 0.0));
}

void Identifiability::holdUntilPositive()
{
    const int n = static_cast<int>(fisher.rows());
    const double s = std::max(variance(op), 0.0);
    // Information relative to each coordinate's own size: (θ_k / conditional se_k)².
    Eigen::VectorXd rel(n);
    for (int k = 0; k < n; ++k) rel(k) = fisher(k, k) * (k < 3 ? a[k] * a[k] : s);
    // Is the information of the coordinates outside `mask` positive definite?
    const auto positive = [&](unsigned mask, Eigen::MatrixXd& inv)
    {
        std::vector<int> kept;
        for (int k = 0; k < n; ++k)
            if (!(mask >> k & 1u)) kept.push_back(k);
        const auto m = static_cast<Eigen::Index>(kept.size());
        Eigen::MatrixXd block(m, m);
        for (Eigen::Index i = 0; i < m; ++i)
            for (Eigen::Index j = 0; j < m; ++j) block(i, j) = fisher(kept[size_t(i)], kept[size_t(j)]);
        if (!(block.diagonal().array() > 0).all()) return false;
        const Eigen::VectorXd dinv = block.diagonal().array().sqrt().inverse();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dinv.asDiagonal() * block * dinv.asDiagonal(),
                                                          Eigen::EigenvaluesOnly);
        if (!(es.eigenvalues()(0) > null_tol)) return false;
        const Eigen::MatrixXd block_inv = block.inverse();
        inv = Eigen::MatrixXd::Zero(n, n);
        for (Eigen::Index i = 0; i < m; ++i)
            for (Eigen::Index j = 0; j < m; ++j) inv(kept[size_t(i)], kept[size_t(j)]) = block_inv(i, j);
        return true;
    };
    // The fewest coordinates, and of those the least informed, whose holding leaves
    // the others' information positive definite (n ≤ 4: at most 14 subsets).
    held.clear();
    held_covariance = Eigen::MatrixXd::Zero(n, n);
    for (int size = 1; size < n && held.empty(); ++size)
    {
        double best = std::numeric_limits<double>::infinity();
        for (unsigned mask = 1; mask < (1u << n) - 1; ++mask)
        {
            if (__builtin_popcount(mask) != size) continue;
            double lost = 0;
            for (int k = 0; k < n; ++k)
                if (mask >> k & 1u) lost += rel(k);
            Eigen::MatrixXd inv;
            if (lost < best && positive(mask, inv))
            {
                best = lost;
                held_covariance = inv;
                held.clear();
                for (int k = 0; k < n; ++k)
                    if (mask >> k & 1u) held.push_back(k);
            }
        }
    }
    if (held.empty())  // nothing short of all is positive: every se stays ∞
        for (int k = 0; k < n; ++k) held.push_back(k);
}

double Identifiability::stdError(const Eigen::VectorXd& f, bool& conditional) const
{
    // A negative diagonal entry zeroes its row in the scaled form, so the
    // pseudo-inverse would silently hold that coefficient: such an error is a
    // conditional one, and gets its guard and its mark.
    const bool negative_diagonal = (fisher.diagonal().array() < 0).any();
    const double se = negative_diagonal ? kInf : linearStdError(f);
    conditional = false;
    if (std::isfinite(se)) return se;
    const double cse = conditionalStdError(f);
    conditional = std::isfinite(cse);
    return cse;
}

double Identifiability::conditionalStdError(const Eigen::VectorXd& f) const
{
    if (held.empty() || held_covariance.rows() != f.size()) return kInf;
    bool outside_held = false;  // f that depends on held coordinates alone has no error
    for (Eigen::Index k = 0; k < f.size(); ++k)
        if (f(k) != 0 && std::find(held.begin(), held.end(), static_cast<int>(k)) == held.end()) outside_held = true;
    if (!outside_held) return kInf;
    // The held coefficients' share of rᵀa: of f's own (when f is a variance) and of
    // the variance at the operating point, the data's own regime.
    const Eigen::VectorXd f_op = varianceFunctional(op);
    for (const Eigen::VectorXd* g : {&f, &f_op})
    {
        double held_part = 0, total = 0;
        for (int k = 0; k < 3; ++k) total += (*g)(k) * a[k];
        for (const int k : held)
        {
            if (k < 3)
                held_part += (*g)(k) * a[k];
            else if ((*g)(k) != 0)
                return kInf;  // the bias itself is held
        }
        if (g == &f_op && !(total > 0)) return kInf;
        if (total > 0 && held_part > max_held_fraction * total) return kInf;
    }
    return std::sqrt(std::max(f.dot(held_covariance * f), 0.0));
}

Eigen::VectorXd Identifiability::varianceFunctional(const motion::Regressor& r) const
{
    Eigen::VectorXd f = Eigen::VectorXd::Zero(has_bias ? 4 : 3);
    f(0) = r.r1 * r.r1, f(1) = r.r2 * r.r2, f(2) = 1.0;
    return f;
}

double Identifiability::variance(const motion::Regressor& r) const
{
    return r.r1 * r.r1 * a[0] + r.r2 * r.r2 * a[1] + a[2];
}

double Identifiability::varianceStdError(const motion::Regressor& r) const
{
    bool conditional = false;
    return stdError(varianceFunctional(r), conditional);
}

bool Identifiability::varianceConditional(const motion::Regressor& r) const
{
    bool conditional = false;
    stdError(varianceFunctional(r), conditional);
    return conditional;
}

std::vector<std::string> Identifiability::heldNames() const
{
    std::vector<std::string> out;
    for (const int k : held) out.push_back(k < 3 ? names.coefficientName(channel, k) : names.biasName(channel));
    return out;
}

std::string Identifiability::heldList(const std::string& separator) const
{
    std::string out;
    for (const auto& h : heldNames()) out += (out.empty() ? "" : separator) + h;
    return out;
}

bool Identifiability::varianceDetermined(const motion::Regressor& r) const
{
    const double se = varianceStdError(r);
    return std::isfinite(se) && se < rel_se_max * variance(r);
}

std::string Identifiability::summary() const
{
    const std::string ch = names.channel[channel];
    std::ostringstream o;
    o << ch << ": " << samples << " samples, Fisher information rank " << rank << "/"
      << (has_bias ? 4 : 3) << ", smallest eigenvalue " << fmt(smallest_eigenvalue)
      << ", condition number " << fmt(condition_number) << " (scaled " << fmt(scaled_condition_number)
      << ")\n";
    for (int k = 0; k < 3; ++k)
        o << "  " << names.coefficientName(channel, k) << " = " << fmt(a[k]) << " +- " << fmt(a_std_error[k])
          << (a_conditional[k] ? " (conditional)" : "") << (a_at_floor[k] ? " at floor a_min," : "")
          << (a_determined[k] ? " determined by the data\n" : " NOT determined by the data\n");
    if (has_bias)
        o << "  " << names.biasName(channel) << " = " << fmt(b) << " +- " << fmt(b_std_error)
          << (b_conditional ? " (conditional)" : "") << (b_determined ? " determined by the data\n" : " NOT determined by the data\n");
    o << "  effective variance s_" << ch << "(" << names.regressor[0] << "=" << fmt(op.r1) << ", " << names.regressor[1]
      << "=" << fmt(op.r2)
      << ") = " << fmt(op_variance) << " +- " << fmt(op_variance_std_error)
      << (op_variance_conditional ? " (conditional)" : "")
      << (op_variance_determined ? " determined by the data" : " NOT determined by the data");
    const bool any_conditional =
        op_variance_conditional || a_conditional[0] || a_conditional[1] || a_conditional[2] || b_conditional;
    if (any_conditional)
    {
        o << "\n  (the standard errors marked conditional are conditional on " << heldList(", ");
        o << (held.size() == 1 ? " held at its estimate: the estimated information is indefinite unless it is held)"
                            : " held at their estimates: the estimated information is indefinite unless they are held)");
    }
    const bool any_a = a_determined[0] || a_determined[1] || a_determined[2];
    if (!any_a && op_variance_determined)
        o << "\n  only the total variance at the operating point is identifiable; the three "
             "coefficients are not separately determined "
          << (held.empty() ? "(controls do not vary enough)"
                           : "(the estimated information is indefinite: each step says too little; "
                             "docs/em.md#observed-information)");
    return o.str();
}

}  // namespace amm::em
