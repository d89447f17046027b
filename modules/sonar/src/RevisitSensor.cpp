#include "amm/sonar/RevisitSensor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "amm/sonar/CObservationSideScan.h"

namespace amm::sonar
{
namespace
{
const CObservationSideScan* sideScan(const std::shared_ptr<mrpt::obs::CObservation>& o)
{
    const auto* b = dynamic_cast<const CObservationSideScan*>(o.get());
    return b && !b->pings.empty() ? b : nullptr;
}
}  // namespace

RevisitSensor::RevisitSensor(const LandmarkConfig& landmarks, const RevisitConfig& revisit,
                             std::shared_ptr<FeatureCache> cache)
    : lcfg_(landmarks), rcfg_(revisit), cache_(std::move(cache))
{
}

void RevisitSensor::setObservation(double t, const motion::VelocityControl& u,
                                   const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& observations)
{
    t_.push_back(t);
    u_.push_back(u);
    dr_.push_back(motion::VelocityModel::propagate(dr_.back(), motion::Velocities{u.v, u.w, 0}, u.dt));
    std::shared_ptr<mrpt::obs::CObservation> block;
    for (const auto& o : observations)
        if (sideScan(o)) block = o;
    blocks_.push_back(block);
}

const BlockFeatures& RevisitSensor::process(size_t first, size_t ref)
{
    // Steps first..step_ (1-based); the window is keyed by its first block.
    static const BlockFeatures none;
    const auto& key = blocks_[first - 1];
    if (!key) return none;
    if (const BlockFeatures* f = cache_->window(key.get())) return *f;
    BlockFeatures f;
    std::vector<SideScanPing> pings;
    const auto& p0 = sideScan(key)->pings.front();
    for (size_t k = first; k <= step_; ++k)
    {
        const auto* b = sideScan(blocks_[k - 1]);
        if (!b) return cache_->storeWindow(key, f);
        for (const auto& p : b->pings)
            if (p.port.size() != p0.port.size() || p.stbd.size() != p0.stbd.size() || p.slant_range_m != p0.slant_range_m)
                return cache_->storeWindow(key, f);
        pings.insert(pings.end(), b->pings.begin(), b->pings.end());
    }
    ProcessingParams prm = cache_->params();
    prm.max_keypoints_per_block = rcfg_.max_keypoints_per_window;
    const BlockResult r = processBlock(pings, 0, pings.size(), prm);
    f.ok = r.ok;
    if (!r.ok) return cache_->storeWindow(key, f);
    f.landmarks = r.landmarks;
    f.t = keypointTimes(pings, f.landmarks);
    // Each keypoint on the DVL arc of its ping's step, in the reference frame.
    for (size_t j = 0; j < f.landmarks.size(); ++j)
    {
        size_t k = first;
        while (k < step_ && t_[k - 1] < f.t[j]) ++k;
        const auto& u = u_[k - 1];
        const double into = std::clamp(f.t[j] - (t_[k - 1] - u.dt), 0.0, u.dt);
        const motion::Pose2 at = motion::VelocityModel::propagate(dr_[k - 1], motion::Velocities{u.v, u.w, 0}, into);
        double qx, qy;
        composePoint(relativePose(dr_[ref], at), 0, f.landmarks[j].y_m, qx, qy);
        f.landmarks[j].x_m = qx;
        f.landmarks[j].y_m = qy;
    }
    return cache_->storeWindow(key, std::move(f));
}

void RevisitSensor::store(const filter::ParticleView& view, const BlockFeatures& f, size_t ref,
                          const std::vector<double>& w)
{
    // x_r^i = x_k^i ⊕ (x̂_k ⊖ x̂_r): one rigid motion back for every particle.
    const auto& ps = view.particles;
    const size_t N = ps.size();
    const motion::Pose2 back = relativePose(dr_[step_], dr_[ref]);
    Window win;
    win.ref_step = ref;
    win.t_ref = ref == 0 ? t_[0] - u_[0].dt : t_[ref - 1];
    win.landmarks = f.landmarks;
    win.x.resize(N), win.y.resize(N), win.yaw.resize(N);
    double mx = 0, my = 0, mc = 0, ms = 0;
    for (size_t i = 0; i < N; ++i)
    {
        const motion::Pose2 p = motion::compose(ps.pose(i), ps.cos_yaw[i], ps.sin_yaw[i], back.x, back.y, back.yaw);
        win.x[i] = static_cast<float>(p.x), win.y[i] = static_cast<float>(p.y), win.yaw[i] = static_cast<float>(p.yaw);
        mx += w[i] * p.x, my += w[i] * p.y, mc += w[i] * std::cos(p.yaw), ms += w[i] * std::sin(p.yaw);
    }
    win.mean = {mx, my, std::atan2(ms, mc)};
    windows_.push_back(std::move(win));
}

bool RevisitSensor::sameSide(const Window& a, const std::vector<SeabedLandmark>& b, const BlockMotion& m,
                             bool opposite_headings)
{
    // Same side: the seabed on the same side of both sonars when the headings
    // agree, on opposite sides of them when they are opposite (a fit between
    // views from opposite sides matched highlights with shadows).
    size_t agree = 0, n = 0;
    for (const auto& mt : m.matches)
        if (mt.inlier)
        {
            const bool same_sign = (a.landmarks[static_cast<size_t>(mt.a)].y_m > 0) == (b[static_cast<size_t>(mt.b)].y_m > 0);
            agree += same_sign != opposite_headings;
            ++n;
        }
    return n > 0 && 2 * agree > n;
}

std::pair<BlockMotion, size_t> RevisitSensor::bestFit(double cloud_std)
{
    const Window& c = windows_.back();
    const double maxTurn = rcfg_.max_heading_difference_deg * kDegToRad;
    const double reach = rcfg_.max_distance_m + 3 * cloud_std;
    std::vector<std::pair<double, size_t>> cand;  // (distance, window)
    for (size_t p = 0; p + 1 < windows_.size(); ++p)
    {
        const Window& a = windows_[p];
        if (a.landmarks.empty() || c.t_ref - a.t_ref < rcfg_.min_time_gap_s) continue;
        const double d = std::hypot(c.mean.x - a.mean.x, c.mean.y - a.mean.y);
        const double turn = std::abs(motion::wrapToPi(c.mean.yaw - a.mean.yaw));
        const bool same = turn <= maxTurn, opposite = rcfg_.opposite_headings && kPi - turn <= maxTurn;
        if (d < reach && (same || opposite)) cand.emplace_back(d, p);
    }
    std::sort(cand.begin(), cand.end());
    if (cand.size() > static_cast<size_t>(lcfg_.revisit_max_fits)) cand.resize(static_cast<size_t>(lcfg_.revisit_max_fits));
    BlockMotion best;
    size_t best_p = 0;
    for (const auto& [d, p] : cand)
    {
        const Window& a = windows_[p];
        const bool opposite = std::abs(motion::wrapToPi(c.mean.yaw - a.mean.yaw)) > maxTurn;
        std::vector<SeabedLandmark> b = c.landmarks;
        if (opposite)  // B's image of the seabed is A's turned by 180°
            for (auto& L : b) L.descriptor = L.descriptor_turned;
        BlockMotion m = estimateBlockMotion(a.landmarks, b, rcfg_.match);
        ++attempts_;
        if (!m.ok) continue;
        if (!sameSide(a, b, m, opposite))
        {
            ++rejected_side_;
            continue;
        }
        if (!best.ok || m.inliers > best.inliers) best = std::move(m), best_p = p;
    }
    return {best, best_p};
}

bool RevisitSensor::addLogLikelihood(const filter::ParticleView& view, double* loglik)
{
    ++step_;
    const auto& ps = view.particles;
    const size_t N = ps.size();
    if (N == 0 || step_ > t_.size()) return false;
    if (!windows_.empty() && windows_.front().x.size() != N)
        throw std::logic_error("RevisitSensor: the number of particles changed");
    if (view.ancestors.size() == N)
    {
        std::vector<std::vector<float>*> cols;
        for (auto& w : windows_)
            for (auto* v : {&w.x, &w.y, &w.yaw}) cols.push_back(v);
        followAncestors(view.ancestors, cols);
    }
    const size_t W = static_cast<size_t>(rcfg_.window_blocks), S = static_cast<size_t>(rcfg_.window_stride_blocks);
    if (step_ < W || (step_ - W) % S != 0) return false;
    const size_t first = step_ - W + 1, ref = first - 1 + W / 2;
    const BlockFeatures& f = process(first, ref);
    if (!f.ok || f.landmarks.empty()) return false;
    // The previous posterior's weights and the cloud's spread.
    std::vector<double> w;
    normalisedWeights(view, w);
    store(view, f, ref, w);
    double mx = 0, my = 0, vxx = 0;
    for (size_t i = 0; i < N; ++i) mx += w[i] * ps.x[i], my += w[i] * ps.y[i];
    for (size_t i = 0; i < N; ++i) vxx += w[i] * ((ps.x[i] - mx) * (ps.x[i] - mx) + (ps.y[i] - my) * (ps.y[i] - my));
    const auto [fit, p] = bestFit(std::sqrt(0.5 * vxx));
    if (!fit.ok) return false;
    ++fits_;
    const Window& a = windows_[p];
    const Window& c = windows_.back();
    fit_log_.push_back({c.ref_step, a.ref_step, fit.inliers});
    const double st2 = lcfg_.revisit_std_m * lcfg_.revisit_std_m;
    const double sh = lcfg_.revisit_std_deg * kDegToRad, sh2 = sh * sh;
    std::vector<double> ll(N);
    double best = -std::numeric_limits<double>::infinity(), px = 0, py = 0, pc = 0, pss = 0;
    for (size_t i = 0; i < N; ++i)
    {
        const motion::Pose2 pred = relativePose({a.x[i], a.y[i], a.yaw[i]}, {c.x[i], c.y[i], c.yaw[i]});
        const double ex = fit.dx_m - pred.x, ey = fit.dy_m - pred.y, eh = motion::wrapToPi(fit.dheading_rad - pred.yaw);
        ll[i] = -0.5 * (ex * ex + ey * ey) / st2 - 0.5 * eh * eh / sh2;
        best = std::max(best, ll[i]);
        px += w[i] * pred.x, py += w[i] * pred.y, pc += w[i] * std::cos(pred.yaw), pss += w[i] * std::sin(pred.yaw);
    }
    for (size_t i = 0; i < N; ++i) loglik[i] += std::log(lcfg_.outlier_weight + std::exp(ll[i] - best));
    if (observer_) observer_({step_, c.ref_step, a.ref_step, fit, {px, py, std::atan2(pss, pc)}});
    return true;
}

}  // namespace amm::sonar
