#include "amm/motion/MrptNoise.h"

#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPosePDFGaussian.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "amm/config/IniReader.h"
#include "amm/motion/OdometryModel.h"

namespace amm::motion
{
namespace
{
using Mrpt = mrpt::obs::CActionRobotMovement2D;
constexpr double kFloor = 1e-9;  // smallest fitted parameter (keeps σ > 0 in log space)

/// The six free numbers of a model, in a fixed order.
std::array<double, 6> pack(const MrptMotionOptions& o)
{
    if (o.modelSelection == Mrpt::mmGaussian)
    {
        const auto& g = o.gaussianModel;
        return {g.a1, g.a2, g.a3, g.a4, g.minStdXY, g.minStdPHI};
    }
    const auto& t = o.thrunModel;
    return {t.alfa1_rot_rot, t.alfa2_rot_trans, t.alfa3_trans_trans, t.alfa4_trans_rot, t.additional_std_XY,
            t.additional_std_phi};
}

void unpack(const std::array<double, 6>& v, MrptMotionOptions& o)
{
    if (o.modelSelection == Mrpt::mmGaussian)
    {
        auto& g = o.gaussianModel;
        g.a1 = v[0], g.a2 = v[1], g.a3 = v[2], g.a4 = v[3], g.minStdXY = v[4], g.minStdPHI = v[5];
        return;
    }
    auto& t = o.thrunModel;
    t.alfa1_rot_rot = static_cast<float>(v[0]);
    t.alfa2_rot_trans = static_cast<float>(v[1]);
    t.alfa3_trans_trans = static_cast<float>(v[2]);
    t.alfa4_trans_rot = static_cast<float>(v[3]);
    t.additional_std_XY = static_cast<float>(v[4]);
    t.additional_std_phi = static_cast<float>(v[5]);
}

MrptFit fitImpl(const OdometryNoise& p, const std::vector<OdometryControl>& us, MrptMotionOptions start,
                const std::array<bool, 6>& free_param)
{
    if (us.empty()) throw std::invalid_argument("fitMrpt: no odometry increments");
    // At most ~300 increments, evenly spread over the dataset.
    std::vector<OdometryControl> sub;
    const size_t stride = std::max<size_t>(1, us.size() / 300);
    for (size_t i = 0; i < us.size(); i += stride) sub.push_back(us[i]);
    std::vector<double> target;
    for (const auto& u : sub)
    {
        const AxisStd s = axisStd(p, u);
        target.insert(target.end(), {std::log(s.x), std::log(s.y), std::log(s.yaw)});
    }
    std::vector<int> idx;
    for (int k = 0; k < 6; ++k)
        if (free_param[k]) idx.push_back(k);
    std::array<double, 6> v = pack(start);
    auto residuals = [&](const std::array<double, 6>& vv) {
        MrptMotionOptions o = start;
        unpack(vv, o);
        Eigen::VectorXd r(static_cast<Eigen::Index>(target.size()));
        for (size_t i = 0; i < sub.size(); ++i)
        {
            const AxisStd s = axisStd(o, sub[i]);
            r(3 * i) = std::log(std::max(s.x, 1e-300)) - target[3 * i];
            r(3 * i + 1) = std::log(std::max(s.y, 1e-300)) - target[3 * i + 1];
            r(3 * i + 2) = std::log(std::max(s.yaw, 1e-300)) - target[3 * i + 2];
        }
        return r;
    };
    // Levenberg–Marquardt in η = log v (numeric Jacobian).
    std::array<double, 6> eta{};
    for (int k = 0; k < 6; ++k) eta[k] = std::log(std::max(v[k], kFloor));
    auto fromEta = [&](const std::array<double, 6>& e) {
        std::array<double, 6> out = v;
        for (int k : idx) out[k] = std::exp(e[k]);
        return out;
    };
    Eigen::VectorXd r = residuals(fromEta(eta));
    double cost = r.squaredNorm(), lambda = 1e-3;
    const int m = static_cast<int>(idx.size());
    for (int it = 0; it < 200 && m > 0; ++it)
    {
        Eigen::MatrixXd J(r.size(), m);
        for (int j = 0; j < m; ++j)
        {
            std::array<double, 6> e2 = eta;
            e2[idx[j]] += 1e-6;
            J.col(j) = (residuals(fromEta(e2)) - r) / 1e-6;
        }
        const Eigen::MatrixXd A = J.transpose() * J;
        const Eigen::VectorXd g = J.transpose() * r;
        bool improved = false;
        for (int tries = 0; tries < 20; ++tries)
        {
            Eigen::MatrixXd Ad = A;
            Ad.diagonal() += lambda * (A.diagonal().array() + 1e-12).matrix();
            const Eigen::VectorXd step = Ad.ldlt().solve(-g);
            std::array<double, 6> e2 = eta;
            for (int j = 0; j < m; ++j)
                e2[idx[j]] = std::max(eta[idx[j]] + std::clamp(step(j), -3.0, 3.0), std::log(kFloor));
            const Eigen::VectorXd r2 = residuals(fromEta(e2));
            if (r2.squaredNorm() < cost)
            {
                const double gain = cost - r2.squaredNorm();
                eta = e2, r = r2, cost = r2.squaredNorm();
                lambda = std::max(lambda / 3, 1e-9);
                improved = gain > 1e-14 * (1 + cost);
                break;
            }
            lambda *= 4;
        }
        if (!improved) break;
    }
    MrptFit fit;
    fit.options = start;
    unpack(fromEta(eta), fit.options);
    double s2 = 0;
    for (Eigen::Index i = 0; i < r.size(); ++i)
    {
        const double rel = std::abs(std::exp(r(i)) - 1.0);
        s2 += rel * rel;
        fit.max_rel_error = std::max(fit.max_rel_error, rel);
    }
    fit.rms_rel_error = std::sqrt(s2 / static_cast<double>(r.size()));
    fit.increments = sub.size();
    return fit;
}
}  // namespace

AxisStd axisStd(const OdometryNoise& p, const OdometryControl& u)
{
    const Regressor r = OdometryModel::regressor(u);
    return {std::sqrt(p.variance(OdometryModel::X, r)), std::sqrt(p.variance(OdometryModel::Y, r)),
            std::sqrt(p.variance(OdometryModel::P, r))};
}

AxisStd axisStd(const MrptMotionOptions& o, const OdometryControl& u)
{
    if (o.modelSelection == Mrpt::mmGaussian)
    {
        // MRPT's own closed form (computeFromOdometry_modelGaussian).
        Mrpt act;
        act.computeFromOdometry(mrpt::poses::CPose2D(u.dx, u.dy, u.dyaw), o);
        const auto* g = dynamic_cast<const mrpt::poses::CPosePDFGaussian*>(act.poseChange.get());
        if (!g) throw std::logic_error("axisStd: MRPT's Gaussian model gave no CPosePDFGaussian");
        return {std::sqrt(g->cov(0, 0)), std::sqrt(g->cov(1, 1)), std::sqrt(g->cov(2, 2))};
    }
    // mmThrun (MRPT draws particles): its covariance linearised at the odometry.
    const auto& t = o.thrunModel;
    const double r1 = (u.dx != 0 || u.dy != 0) ? std::atan2(u.dy, u.dx) : 0.0;
    const double tr = std::hypot(u.dx, u.dy), r2 = wrapToPi(u.dyaw - r1);
    const double s1 = t.alfa1_rot_rot * std::abs(r1) + t.alfa2_rot_trans * tr;
    const double st = t.alfa3_trans_trans * tr + t.alfa4_trans_rot * (std::abs(r1) + std::abs(r2));
    const double s2 = t.alfa1_rot_rot * std::abs(r2) + t.alfa2_rot_trans * tr;
    const double c = std::cos(r1), s = std::sin(r1), axy = t.additional_std_XY, aphi = t.additional_std_phi;
    return {std::sqrt(c * c * st * st + tr * tr * s * s * s1 * s1 + axy * axy),
            std::sqrt(s * s * st * st + tr * tr * c * c * s1 * s1 + axy * axy),
            std::sqrt(s1 * s1 + s2 * s2 + aphi * aphi)};
}

MrptFit fitMrpt(const OdometryNoise& p, const std::vector<OdometryControl>& us, Mrpt::TDrawSampleMotionModel model)
{
    MrptMotionOptions start;  // MRPT's defaults as the starting point
    start.modelSelection = model;
    return fitImpl(p, us, start, {true, true, true, true, true, true});
}

MrptFit fitMrptDummyOdometry(const OdometryNoise& p, const std::vector<OdometryControl>& us)
{
    MrptMotionOptions start;
    start.modelSelection = Mrpt::mmGaussian;
    return fitImpl(p, us, start, {false, false, false, false, true, true});
}

std::string mrptFitIni(const MrptFit& fit, const std::string& section)
{
    config::IniWriter w;
    const auto& o = fit.options;
    if (o.modelSelection == Mrpt::mmGaussian)
    {
        const auto& g = o.gaussianModel;
        w.set(section, "a1", g.a1);
        w.set(section, "a2", g.a2);
        w.set(section, "a3", g.a3);
        w.set(section, "a4", g.a4);
        w.set(section, "minStdXY", g.minStdXY);
        w.set(section, "minStdPHI", g.minStdPHI);
    }
    else
    {
        const auto& t = o.thrunModel;
        w.set(section, "alfa1_rot_rot", static_cast<double>(t.alfa1_rot_rot));
        w.set(section, "alfa2_rot_trans", static_cast<double>(t.alfa2_rot_trans));
        w.set(section, "alfa3_trans_trans", static_cast<double>(t.alfa3_trans_trans));
        w.set(section, "alfa4_trans_rot", static_cast<double>(t.alfa4_trans_rot));
        w.set(section, "additional_std_XY", static_cast<double>(t.additional_std_XY));
        w.set(section, "additional_std_phi", static_cast<double>(t.additional_std_phi));
    }
    char c[200];
    std::snprintf(c, sizeof c, "# Fitted over %zu increments: per-axis std within %.1f %% RMS (max %.1f %%) of the learned model.\n",
                  fit.increments, fit.rms_rel_error * 100, fit.max_rel_error * 100);
    return c + w.str();
}

}  // namespace amm::motion
