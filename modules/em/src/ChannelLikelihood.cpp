#include "amm/em/ChannelLikelihood.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "amm/core/Math.h"

namespace amm::em
{
ChannelLikelihood::ChannelLikelihood(const ChannelRows& rows)
{
    rows_.reserve(rows.size());
    for (const auto& r : rows)
    {
        if (!(r.w > 0) || !std::isfinite(r.w))
            throw std::invalid_argument("ChannelLikelihood: row weight " + std::to_string(r.w) + " is not > 0");
        rows_.push_back({Eigen::Vector3d(r.r1sq, r.r2sq, 1.0), r.m1, r.m2, r.w});
        weight_ += r.w;
    }
}

double ChannelLikelihood::value(const Eigen::Vector3d& a, double b) const
{
    double L = 0;
    for (const auto& row : rows_)
    {
        const double s = row.r.dot(a);
        if (!(s > 0)) return -std::numeric_limits<double>::infinity();
        const double q = row.m2 - 2.0 * b * row.m1 + b * b;
        L -= 0.5 * row.w * (kLog2Pi + std::log(s) + q / s);
    }
    return L;
}

ChannelLikelihood::Eval ChannelLikelihood::evaluate(const Eigen::Vector3d& a, double b) const
{
    Eval ev;
    Eigen::Vector3d ga = Eigen::Vector3d::Zero(), hab = Eigen::Vector3d::Zero();
    Eigen::Matrix3d haa = Eigen::Matrix3d::Zero();
    double gb = 0, hbb = 0;
    for (const auto& row : rows_)
    {
        const double s = row.r.dot(a);
        if (!(s > 0))
        {
            ev.value = -std::numeric_limits<double>::infinity();
            return ev;
        }
        const double is = 1.0 / s, is2 = is * is, w = row.w;
        const double q = row.m2 - 2.0 * b * row.m1 + b * b;
        const double res = row.m1 - b;
        ev.value -= 0.5 * w * (kLog2Pi + std::log(s) + q * is);
        ga -= (0.5 * w * (is - q * is2)) * row.r;
        haa.noalias() += (0.5 * w * (is2 - 2.0 * q * is2 * is)) * (row.r * row.r.transpose());
        gb += w * res * is;
        hbb -= w * is;
        hab -= (w * res * is2) * row.r;
    }
    ev.grad << ga, gb;
    ev.hess.topLeftCorner<3, 3>() = haa;
    ev.hess.topRightCorner<3, 1>() = hab;
    ev.hess.bottomLeftCorner<1, 3>() = hab.transpose();
    ev.hess(3, 3) = hbb;
    return ev;
}

ChannelLikelihood::Eval ChannelLikelihood::evaluateLog(const Eigen::Vector3d& eta, double b) const
{
    const Eigen::Vector3d a = eta.array().exp();
    Eval ev = evaluate(a, b);
    if (!std::isfinite(ev.value)) return ev;
    Eigen::Vector4d J;
    J << a, 1.0;  // ∂(a, b)/∂(η, b) is diagonal
    Eigen::Matrix4d H = J.asDiagonal() * ev.hess * J.asDiagonal();
    for (int k = 0; k < 3; ++k) H(k, k) += a(k) * ev.grad(k);
    ev.grad = J.cwiseProduct(ev.grad);
    ev.hess = H;
    return ev;
}

double ChannelLikelihood::optimalBias(const Eigen::Vector3d& a) const
{
    double num = 0, den = 0;
    for (const auto& row : rows_)
    {
        const double is = row.w / row.r.dot(a);
        num += row.m1 * is;
        den += is;
    }
    return den > 0 ? num / den : 0.0;
}

double ChannelLikelihood::meanSquaredError(double b) const
{
    if (rows_.empty()) return 0.0;
    double sum = 0;
    for (const auto& row : rows_) sum += row.w * (row.m2 - 2.0 * b * row.m1 + b * b);
    return sum / weight_;
}

Eigen::Vector3d ChannelLikelihood::meanRegressor() const
{
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (const auto& row : rows_) m += row.w * row.r;
    return rows_.empty() ? m : Eigen::Vector3d(m / weight_);
}

Eigen::Vector4d ChannelLikelihood::rowScore(size_t i, const Eigen::Vector3d& a, double b) const
{
    const auto& row = rows_[i];
    const double s = row.r.dot(a);
    if (!(s > 0)) throw std::invalid_argument("ChannelLikelihood: variance not positive at row " + std::to_string(i));
    const double is = 1.0 / s;
    const double q = row.m2 - 2.0 * b * row.m1 + b * b;
    Eigen::Vector4d g;
    g << -(0.5 * (is - q * is * is)) * row.r, (row.m1 - b) * is;
    return row.w * g;
}

void ChannelLikelihood::checkGroups(const std::vector<uint32_t>& group, size_t groups) const
{
    if (group.size() != rows_.size())
        throw std::invalid_argument("ChannelLikelihood: " + std::to_string(group.size()) + " group indices for " +
                                    std::to_string(rows_.size()) + " rows");
    for (size_t i = 0; i < group.size(); ++i)
        if (group[i] >= groups)
            throw std::invalid_argument("ChannelLikelihood: row " + std::to_string(i) + " in group " +
                                        std::to_string(group[i]) + " of " + std::to_string(groups));
}

Eigen::Matrix<double, 4, Eigen::Dynamic> ChannelLikelihood::groupScores(const Eigen::Vector3d& a, double b,
                                                                        const std::vector<uint32_t>& group,
                                                                        size_t groups) const
{
    checkGroups(group, groups);
    Eigen::Matrix<double, 4, Eigen::Dynamic> S = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, groups);
    for (size_t i = 0; i < rows_.size(); ++i) S.col(group[i]) += rowScore(i, a, b);
    return S;
}

Eigen::Matrix4d ChannelLikelihood::louisInformation(const Eigen::Vector3d& a, double b,
                                                    const std::vector<uint32_t>& group, size_t groups,
                                                    size_t band, size_t* band_used) const
{
    if (groups < 2)
        throw std::invalid_argument("ChannelLikelihood::louisInformation: needs at least 2 trajectories, got " +
                                    std::to_string(groups));
    checkGroups(group, groups);
    const Eval ev = evaluate(a, b);
    if (!std::isfinite(ev.value))
        throw std::invalid_argument("ChannelLikelihood::louisInformation: variance not positive");
    const double J = static_cast<double>(groups);
    const Eigen::Matrix4d complete = -ev.hess / J;
    // Centred scores by (group, position in the group); position p of every group is one step.
    std::vector<std::vector<Eigen::Vector4d>> c(groups);
    for (size_t i = 0; i < rows_.size(); ++i) c[group[i]].push_back(rowScore(i, a, b));
    size_t steps = 0;
    for (const auto& cg : c) steps = std::max(steps, cg.size());
    std::vector<Eigen::Vector4d> mean(steps, Eigen::Vector4d::Zero());
    std::vector<double> count(steps, 0.0);
    for (const auto& cg : c)
        for (size_t p = 0; p < cg.size(); ++p) mean[p] += cg[p], count[p] += 1.0;
    for (auto& cg : c)
        for (size_t p = 0; p < cg.size(); ++p) cg[p] -= mean[p] / count[p];
    // C(ℓ) + C(ℓ)ᵀ (C(0) once): the lag-ℓ sum of centred score products.
    const auto lag = [&](size_t l) {
        Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
        for (const auto& cg : c)
            for (size_t p = 0; p + l < cg.size(); ++p) m.noalias() += cg[p] * cg[p + l].transpose();
        m /= (J - 1.0);
        return l == 0 ? Eigen::Matrix4d(0.5 * (m + m.transpose())) : Eigen::Matrix4d(m + m.transpose());
    };
    Eigen::Matrix4d cov = lag(0);
    size_t used = 0;
    if (band == kAutoBand)
    {
        Eigen::Vector4d inv_d2 = Eigen::Vector4d::Zero();  // D⁻² on the coefficients a (not the bias)
        for (int k = 0; k < 3; ++k)
            if (complete(k, k) > 0) inv_d2(k) = 1.0 / complete(k, k);
        const auto gamma = [&](const Eigen::Matrix4d& m) { return m.diagonal().dot(inv_d2); };
        // Γ_0 = γ(0) + γ(1); then pairs (2m, 2m + 1) while positive.
        Eigen::Matrix4d next = steps > 1 ? lag(1) : Eigen::Matrix4d::Zero();
        if (gamma(cov) + 0.5 * gamma(next) > 0)
        {
            cov += next;
            used = 1;
            for (size_t l = 2; l + 1 < steps; l += 2)
            {
                const Eigen::Matrix4d even = lag(l), odd = lag(l + 1);
                if (0.5 * gamma(even + odd) <= 0) break;
                cov += even + odd;
                used = l + 1;
            }
        }
    }
    else
    {
        // Σ_j Σ_p c_jp (Σ_{0 < |p'−p| ≤ band} c_jp')ᵀ by prefix sums over p'.
        used = std::min(band, steps > 0 ? steps - 1 : 0);
        Eigen::Matrix4d acc = Eigen::Matrix4d::Zero();
        std::vector<Eigen::Vector4d> prefix;
        for (const auto& cg : c)
        {
            const size_t n = cg.size();
            prefix.assign(n + 1, Eigen::Vector4d::Zero());
            for (size_t p = 0; p < n; ++p) prefix[p + 1] = prefix[p] + cg[p];
            for (size_t p = 0; p < n; ++p)
            {
                const size_t lo = p > used ? p - used : 0, hi = std::min(n, p + used + 1);
                acc.noalias() += cg[p] * (prefix[hi] - prefix[lo] - cg[p]).transpose();
            }
        }
        cov += 0.5 * (acc + acc.transpose()) / (J - 1.0);
    }
    if (band_used) *band_used = used;
    return complete - cov;
}

Eigen::Matrix4d ChannelLikelihood::expectedFisher(const Eigen::Vector3d& a) const
{
    Eigen::Matrix4d F = Eigen::Matrix4d::Zero();
    for (const auto& row : rows_)
    {
        const double is = 1.0 / row.r.dot(a);
        F.topLeftCorner<3, 3>().noalias() += (0.5 * row.w * is * is) * (row.r * row.r.transpose());
        F(3, 3) += row.w * is;
    }
    return F;
}

}  // namespace amm::em
