#include "amm/sonar/BlockMotion.h"

#include <limits>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "amm/config/IniReader.h"

namespace amm::sonar
{
void MatchParams::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const MatchParams before = *this;
    try
    {
        ini.claimSection(s);
        ratio = ini.getDouble(s, "ratio", ratio);
        ransac_threshold_m = ini.getDouble(s, "ransac_threshold_m", ransac_threshold_m);
        min_inliers = ini.getInt32(s, "min_inliers", min_inliers);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void MatchParams::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    check.range("ratio", ratio, config::Bounds::openClosed(0, 1));
    check.range("ransac_threshold_m", ransac_threshold_m, config::Bounds::gt(0));
    check.range("min_inliers", min_inliers, 2, 1000000);
}

void MatchParams::toIni(config::IniWriter& out, const std::string& s) const
{
    out.set(s, "ratio", ratio);
    out.set(s, "ransac_threshold_m", ransac_threshold_m);
    out.set(s, "min_inliers", min_inliers);
}

void OverlapMotionConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    const OverlapMotionConfig before = *this;
    try
    {
        ini.claimSection(s);
        max_keypoints_per_block = ini.getInt32(s, "max_keypoints_per_block", max_keypoints_per_block);
        match.fromIni(ini, s);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void OverlapMotionConfig::toIni(config::IniWriter& out, const std::string& s) const
{
    out.set(s, "max_keypoints_per_block", max_keypoints_per_block);
    match.toIni(out, s);
}

void OverlapMotionConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    check.range("max_keypoints_per_block", max_keypoints_per_block, 1, 100000);
    match.validate(where, s, ini);
}

namespace
{
cv::Mat descriptors(const std::vector<SeabedLandmark>& v)
{
    cv::Mat d(static_cast<int>(v.size()), 128, CV_32F);
    for (int i = 0; i < d.rows; ++i)
        for (int k = 0; k < 128; ++k) d.at<float>(i, k) = v[i].descriptor[k];
    return d;
}
}  // namespace

std::vector<LandmarkMatch> matchLandmarks(const std::vector<SeabedLandmark>& a,
                                          const std::vector<SeabedLandmark>& b, double ratio)
{
    std::vector<LandmarkMatch> out;
    if (a.empty() || b.empty()) return out;
    cv::BFMatcher bf(cv::NORM_L2);
    std::vector<std::vector<cv::DMatch>> knn;
    bf.knnMatch(descriptors(b), descriptors(a), knn, 2);
    for (const auto& m : knn)
    {
        if (m.empty()) continue;
        if (m.size() >= 2 && !(m[0].distance < ratio * m[1].distance)) continue;
        out.push_back({m[0].trainIdx, m[0].queryIdx, m[0].distance, false});
    }
    return out;
}

void fitRigid2D(const std::vector<std::pair<double, double>>& pa, const std::vector<std::pair<double, double>>& pb,
                double& dx, double& dy, double& dpsi)
{
    const size_t n = pa.size();
    double ax = 0, ay = 0, bx = 0, by = 0;
    for (size_t i = 0; i < n; ++i) ax += pa[i].first, ay += pa[i].second, bx += pb[i].first, by += pb[i].second;
    ax /= n, ay /= n, bx /= n, by /= n;
    double sxx = 0, sxy = 0;  // Σ (b − b̄)·(a − ā) and Σ (b − b̄)×(a − ā)
    for (size_t i = 0; i < n; ++i)
    {
        const double ux = pb[i].first - bx, uy = pb[i].second - by;
        const double vx = pa[i].first - ax, vy = pa[i].second - ay;
        sxx += ux * vx + uy * vy;
        sxy += ux * vy - uy * vx;
    }
    dpsi = std::atan2(sxy, sxx);
    const double c = std::cos(dpsi), s = std::sin(dpsi);
    dx = ax - (c * bx - s * by);
    dy = ay - (s * bx + c * by);
}

BlockMotion estimateBlockMotion(const std::vector<SeabedLandmark>& a, const std::vector<SeabedLandmark>& b,
                                const MatchParams& prm)
{
    BlockMotion r;
    r.matches = matchLandmarks(a, b, prm.ratio);
    if (static_cast<int>(r.matches.size()) < prm.min_inliers)
    {
        r.why = std::to_string(r.matches.size()) + " matches, fewer than min_inliers = " +
                std::to_string(prm.min_inliers);
        return r;
    }
    std::vector<std::pair<double, double>> to, from;  // A and B points of the matches
    for (const auto& m : r.matches)
    {
        to.emplace_back(a[m.a].x_m, a[m.a].y_m);
        from.emplace_back(b[m.b].x_m, b[m.b].y_m);
    }
    // RANSAC with the rigid model itself: every pair of matches (or 2000 random
    // pairs, fixed seed, when there are many) proposes a motion; the one with
    // most inliers (residual < ransac_threshold_m) is refitted on its inliers.
    const size_t n = to.size();
    auto inliersOf = [&](double dx, double dy, double psi) {
        std::vector<char> in(n, 0);
        const double c = std::cos(psi), s = std::sin(psi);
        for (size_t i = 0; i < n; ++i)
        {
            const double ex = c * from[i].first - s * from[i].second + dx - to[i].first;
            const double ey = s * from[i].first + c * from[i].second + dy - to[i].second;
            in[i] = std::hypot(ex, ey) < prm.ransac_threshold_m;
        }
        return in;
    };
    std::vector<std::pair<size_t, size_t>> hyp;
    if (n <= 64)
    {
        for (size_t i = 0; i < n; ++i)
            for (size_t j = i + 1; j < n; ++j) hyp.emplace_back(i, j);
    }
    else
    {
        cv::RNG rng(12345);
        for (int k = 0; k < 2000; ++k)
        {
            const size_t i = rng.uniform(0, static_cast<int>(n)), j = rng.uniform(0, static_cast<int>(n));
            if (i != j) hyp.emplace_back(i, j);
        }
    }
    std::vector<char> best;
    size_t bestCount = 0;
    for (const auto& [i, j] : hyp)
    {
        double dx, dy, psi;
        fitRigid2D({to[i], to[j]}, {from[i], from[j]}, dx, dy, psi);
        auto in = inliersOf(dx, dy, psi);
        const size_t c = static_cast<size_t>(std::count(in.begin(), in.end(), 1));
        if (c > bestCount) bestCount = c, best = std::move(in);
    }
    std::vector<std::pair<double, double>> pa, pb;
    for (size_t i = 0; i < n && !best.empty(); ++i)
        if (best[i])
        {
            pa.push_back(to[i]);
            pb.push_back(from[i]);
        }
    if (pa.size() >= 2)  // refit on the inliers, then take the final inlier set
    {
        double dx, dy, psi;
        fitRigid2D(pa, pb, dx, dy, psi);
        best = inliersOf(dx, dy, psi);
        pa.clear(), pb.clear();
        for (size_t i = 0; i < n; ++i)
            if (best[i])
            {
                pa.push_back(to[i]);
                pb.push_back(from[i]);
            }
    }
    for (size_t i = 0; i < n && !best.empty(); ++i) r.matches[i].inlier = best[i];
    r.inliers = pa.size();
    if (static_cast<int>(r.inliers) < prm.min_inliers)
    {
        r.why = std::to_string(r.inliers) + " RANSAC inliers of " + std::to_string(n) +
                " matches, fewer than min_inliers = " + std::to_string(prm.min_inliers);
        return r;
    }
    fitRigid2D(pa, pb, r.dx_m, r.dy_m, r.dheading_rad);
    const double c = std::cos(r.dheading_rad), s = std::sin(r.dheading_rad);
    double ss = 0;
    for (size_t i = 0; i < pa.size(); ++i)
    {
        const double ex = c * pb[i].first - s * pb[i].second + r.dx_m - pa[i].first;
        const double ey = s * pb[i].first + c * pb[i].second + r.dy_m - pa[i].second;
        ss += ex * ex + ey * ey;
    }
    r.rms_m = std::sqrt(ss / pa.size());
    r.ok = true;
    return r;
}

}  // namespace amm::sonar
