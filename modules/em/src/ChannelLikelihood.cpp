#include "amm/em/ChannelLikelihood.h"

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
    for (const auto& r : rows) rows_.push_back({Eigen::Vector3d(r.r1sq, r.r2sq, 1.0), r.m1, r.m2});
}

double ChannelLikelihood::value(const Eigen::Vector3d& a, double b) const
{
    double L = 0;
    for (const auto& row : rows_)
    {
        const double s = row.r.dot(a);
        if (!(s > 0)) return -std::numeric_limits<double>::infinity();
        const double q = row.m2 - 2.0 * b * row.m1 + b * b;
        L -= 0.5 * (kLog2Pi + std::log(s) + q / s);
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
        const double is = 1.0 / s, is2 = is * is;
        const double q = row.m2 - 2.0 * b * row.m1 + b * b;
        const double res = row.m1 - b;
        ev.value -= 0.5 * (kLog2Pi + std::log(s) + q * is);
        ga -= 0.5 * (is - q * is2) * row.r;
        haa.noalias() += (0.5 * (is2 - 2.0 * q * is2 * is)) * (row.r * row.r.transpose());
        gb += res * is;
        hbb -= is;
        hab -= (res * is2) * row.r;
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
        const double is = 1.0 / row.r.dot(a);
        num += row.m1 * is;
        den += is;
    }
    return den > 0 ? num / den : 0.0;
}

double ChannelLikelihood::meanSquaredError(double b) const
{
    if (rows_.empty()) return 0.0;
    double sum = 0;
    for (const auto& row : rows_) sum += row.m2 - 2.0 * b * row.m1 + b * b;
    return sum / static_cast<double>(rows_.size());
}

Eigen::Vector3d ChannelLikelihood::meanRegressor() const
{
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (const auto& row : rows_) m += row.r;
    return rows_.empty() ? m : Eigen::Vector3d(m / static_cast<double>(rows_.size()));
}

Eigen::Matrix<double, 4, Eigen::Dynamic> ChannelLikelihood::groupScores(const Eigen::Vector3d& a, double b,
                                                                        const std::vector<uint32_t>& group,
                                                                        size_t groups) const
{
    if (group.size() != rows_.size())
        throw std::invalid_argument("ChannelLikelihood::groupScores: " + std::to_string(group.size()) +
                                    " group indices for " + std::to_string(rows_.size()) + " rows");
    Eigen::Matrix<double, 4, Eigen::Dynamic> S = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, groups);
    for (size_t i = 0; i < rows_.size(); ++i)
    {
        const auto& row = rows_[i];
        if (group[i] >= groups)
            throw std::invalid_argument("ChannelLikelihood::groupScores: row " + std::to_string(i) + " in group " +
                                        std::to_string(group[i]) + " of " + std::to_string(groups));
        const double s = row.r.dot(a);
        if (!(s > 0)) throw std::invalid_argument("ChannelLikelihood::groupScores: variance not positive");
        const double is = 1.0 / s;
        const double q = row.m2 - 2.0 * b * row.m1 + b * b;
        S.col(group[i]).head<3>() -= (0.5 * (is - q * is * is)) * row.r;
        S(3, group[i]) += (row.m1 - b) * is;
    }
    return S;
}

Eigen::Matrix4d ChannelLikelihood::louisInformation(const Eigen::Vector3d& a, double b,
                                                    const std::vector<uint32_t>& group, size_t groups) const
{
    if (groups < 2)
        throw std::invalid_argument("ChannelLikelihood::louisInformation: needs at least 2 trajectories, got " +
                                    std::to_string(groups));
    const Eval ev = evaluate(a, b);
    if (!std::isfinite(ev.value))
        throw std::invalid_argument("ChannelLikelihood::louisInformation: variance not positive");
    const Eigen::Matrix<double, 4, Eigen::Dynamic> S = groupScores(a, b, group, groups);
    const double J = static_cast<double>(groups);
    const Eigen::Matrix<double, 4, Eigen::Dynamic> centred = S.colwise() - S.rowwise().mean();
    const Eigen::Matrix4d cov = centred * centred.transpose() / (J - 1.0);
    return -ev.hess / J - cov;
}

Eigen::Matrix4d ChannelLikelihood::expectedFisher(const Eigen::Vector3d& a) const
{
    Eigen::Matrix4d F = Eigen::Matrix4d::Zero();
    for (const auto& row : rows_)
    {
        const double is = 1.0 / row.r.dot(a);
        F.topLeftCorner<3, 3>().noalias() += (0.5 * is * is) * (row.r * row.r.transpose());
        F(3, 3) += is;
    }
    return F;
}

}  // namespace amm::em
