#include "amm/sonar/DynamicLandmarkMap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "amm/config/IniReader.h"
#include "amm/sonar/CObservationSideScan.h"

namespace amm::sonar
{
void LandmarkConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const LandmarkConfig before = *this;
    try
    {
        ini.claimSection(s);
        range_std_m = ini.getDouble(s, "range_std_m", range_std_m);
        along_std_m = ini.getDouble(s, "along_std_m", along_std_m);
        gate_m = ini.getDouble(s, "gate_m", gate_m);
        max_descriptor_distance = ini.getDouble(s, "max_descriptor_distance", max_descriptor_distance);
        outlier_weight = ini.getDouble(s, "outlier_weight", outlier_weight);
        max_landmarks = ini.getInt32(s, "max_landmarks", max_landmarks);
        min_age_steps = ini.getInt32(s, "min_age_steps", min_age_steps);
        same_point_m = ini.getDouble(s, "same_point_m", same_point_m);
        gate_sigma = ini.getDouble(s, "gate_sigma", gate_sigma);
        descriptor_scale = ini.getDouble(s, "descriptor_scale", descriptor_scale);
        association_margin = ini.getDouble(s, "association_margin", association_margin);
        context_blocks = ini.getInt32(s, "context_blocks", context_blocks);
        max_look_angle_deg = ini.getDouble(s, "max_look_angle_deg", max_look_angle_deg);
        revisit_fits = ini.getBool(s, "revisit_fits", revisit_fits);
        associate_keypoints = ini.getBool(s, "associate_keypoints", associate_keypoints);
        revisit_std_m = ini.getDouble(s, "revisit_std_m", revisit_std_m);
        revisit_std_deg = ini.getDouble(s, "revisit_std_deg", revisit_std_deg);
        revisit_max_fits = ini.getInt32(s, "revisit_max_fits", revisit_max_fits);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void LandmarkConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    using config::Bounds;
    const config::FieldCheck check(where, s, ini);
    for (const auto& [key, v] : {std::pair{"range_std_m", range_std_m}, {"along_std_m", along_std_m}, {"gate_m", gate_m},
                                 {"max_descriptor_distance", max_descriptor_distance}, {"gate_sigma", gate_sigma},
                                 {"descriptor_scale", descriptor_scale}})
        check.range(key, v, Bounds::gt(0));
    for (const auto& [key, v] : {std::pair{"outlier_weight", outlier_weight}, {"same_point_m", same_point_m},
                                 {"association_margin", association_margin}})
        check.range(key, v, Bounds::ge(0));
    check.range("max_landmarks", max_landmarks, 0, 100000000);
    check.range("min_age_steps", min_age_steps, 0, 100000000);
    check.range("context_blocks", context_blocks, 0, 10);
    check.range("max_look_angle_deg", max_look_angle_deg, Bounds::closed(0, 180));
    check.range("revisit_std_m", revisit_std_m, Bounds::gt(0));
    check.range("revisit_std_deg", revisit_std_deg, Bounds::gt(0));
    check.range("revisit_max_fits", revisit_max_fits, 1, 1000);
    check.that(associate_keypoints || revisit_fits, "associate_keypoints", "false",
               "needs revisit_fits = true (otherwise nothing weighs the particles)");
}

void LandmarkConfig::toIni(config::IniWriter& out, const std::string& s) const
{
    out.set(s, "range_std_m", range_std_m);
    out.set(s, "along_std_m", along_std_m);
    out.set(s, "gate_m", gate_m);
    out.set(s, "max_descriptor_distance", max_descriptor_distance);
    out.set(s, "outlier_weight", outlier_weight);
    out.set(s, "max_landmarks", max_landmarks);
    out.set(s, "min_age_steps", min_age_steps);
    out.set(s, "same_point_m", same_point_m);
    out.set(s, "gate_sigma", gate_sigma);
    out.set(s, "descriptor_scale", descriptor_scale);
    out.set(s, "association_margin", association_margin);
    out.set(s, "context_blocks", context_blocks);
    out.set(s, "max_look_angle_deg", max_look_angle_deg);
    out.set(s, "revisit_fits", revisit_fits);
    out.set(s, "associate_keypoints", associate_keypoints);
    out.set(s, "revisit_std_m", revisit_std_m);
    out.set(s, "revisit_std_deg", revisit_std_deg);
    out.set(s, "revisit_max_fits", revisit_max_fits);
}

const BlockFeatures& FeatureCache::get(const std::shared_ptr<mrpt::obs::CObservation>& obs)
{
    return get(std::vector<std::shared_ptr<mrpt::obs::CObservation>>{obs}, 0);
}

const BlockFeatures& FeatureCache::get(const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& window,
                                       size_t middle)
{
    const auto& obs = window.at(middle);
    auto it = cache_.find(obs.get());
    if (it != cache_.end()) return it->second.second;
    BlockFeatures f;
    const auto* mid = dynamic_cast<const CObservationSideScan*>(obs.get());
    if (mid && !mid->pings.empty())
    {
        // Context blocks must continue the middle one: same sample counts and
        // range, later in time; the first block that does not fit ends the
        // context on its side.
        const auto& m0 = mid->pings.front();
        auto fits = [&](const CObservationSideScan* b) {
            if (!b || b->pings.empty()) return false;
            for (const auto& p : b->pings)
                if (p.port.size() != m0.port.size() || p.stbd.size() != m0.stbd.size() ||
                    p.slant_range_m != m0.slant_range_m)
                    return false;
            return true;
        };
        size_t lo = middle, hi = middle;
        while (lo > 0 && fits(dynamic_cast<const CObservationSideScan*>(window[lo - 1].get())) &&
               dynamic_cast<const CObservationSideScan*>(window[lo - 1].get())->pings.back().timestamp <
                   dynamic_cast<const CObservationSideScan*>(window[lo].get())->pings.front().timestamp)
            --lo;
        while (hi + 1 < window.size() && fits(dynamic_cast<const CObservationSideScan*>(window[hi + 1].get())) &&
               dynamic_cast<const CObservationSideScan*>(window[hi + 1].get())->pings.front().timestamp >
                   dynamic_cast<const CObservationSideScan*>(window[hi].get())->pings.back().timestamp)
            ++hi;
        if (!fits(mid)) lo = hi = middle;
        std::vector<SideScanPing> pings;
        size_t row0 = 0;
        for (size_t j = lo; j <= hi; ++j)
        {
            const auto* b = dynamic_cast<const CObservationSideScan*>(window[j].get());
            if (j == middle) row0 = pings.size();
            pings.insert(pings.end(), b->pings.begin(), b->pings.end());
        }
        const size_t row1 = row0 + mid->pings.size();
        ProcessingParams all = params_;
        all.max_keypoints_per_block = std::numeric_limits<int>::max() / 2;
        const auto b = processBlock(pings, 0, pings.size(), all);
        f.ok = b.ok;
        if (b.ok)
        {
            // processBlock returns the keypoints strongest first.
            for (const auto& L : b.landmarks)
            {
                if (static_cast<int>(f.landmarks.size()) >= params_.max_keypoints_per_block) break;
                if (L.row >= row0 - 0.5 && L.row < row1 - 0.5) f.landmarks.push_back(L);
            }
            f.t = keypointTimes(pings, f.landmarks);
        }
    }
    return cache_.emplace(obs.get(), std::make_pair(obs, std::move(f))).first->second.second;
}

DynamicLandmarkMap::DynamicLandmarkMap(LandmarkConfig cfg, std::shared_ptr<FeatureCache> cache)
    : cfg_(cfg), cache_(std::move(cache))
{
}

void DynamicLandmarkMap::setObservation(double t, const motion::VelocityControl& u,
                                        const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& observations)
{
    controls_.emplace_back(t, u);
    while (controls_.size() > static_cast<size_t>(4 * cfg_.context_blocks + 8)) controls_.pop_front();
    block_.reset();
    for (const auto& o : observations)
        if (o && dynamic_cast<const CObservationSideScan*>(o.get())) block_ = o;
}

motion::Pose2 DynamicLandmarkMap::backAlongArc(const motion::Pose2& x, const motion::VelocityControl& u, double back)
{
    if (back <= 0) return x;
    return motion::VelocityModel::propagate(x, motion::Velocities{-u.v, -u.w, 0}, back);
}

motion::Pose2 DynamicLandmarkMap::relativePose(double t) const
{
    motion::Pose2 p{0, 0, 0};
    if (controls_.empty()) return p;
    double tau = controls_.back().first;
    for (auto it = controls_.rbegin(); it != controls_.rend(); ++it)
    {
        const double tj = it->first, start = tj - it->second.dt;
        const bool oldest = std::next(it) == controls_.rend();
        // The oldest control also covers anything before it.
        const double from = oldest ? t : std::max(t, start);
        const double back = std::min(tau, tj) - from;
        if (back > 0) p = backAlongArc(p, it->second, back);
        tau = std::min(tau, start);
        if (t >= start) break;
    }
    return p;
}

void followAncestors(const std::vector<uint32_t>& a, const std::vector<std::vector<float>*>& columns)
{
    const size_t N = a.size();
    bool identity = true;
    for (size_t i = 0; i < N && identity; ++i) identity = a[i] == i;
    if (identity) return;
    std::vector<float> tmp(N);
    for (auto* col : columns)
    {
        for (size_t i = 0; i < N; ++i) tmp[i] = (*col)[a[i]];
        col->swap(tmp);
    }
}

void normalisedWeights(const filter::ParticleView& view, std::vector<double>& w)
{
    const size_t N = view.particles.size();
    w.assign(N, 1.0 / static_cast<double>(N));
    if (view.logw.size() != N) return;
    double mx = -std::numeric_limits<double>::infinity(), sum = 0;
    for (double l : view.logw) mx = std::max(mx, l);
    if (!std::isfinite(mx)) return;
    for (size_t i = 0; i < N; ++i) sum += (w[i] = std::exp(view.logw[i] - mx));
    for (auto& x : w) x /= sum;
}

void DynamicLandmarkMap::refreshMean(size_t j, const std::vector<double>& w)
{
    double sx = 0, sy = 0;
    for (size_t i = 0; i < w.size(); ++i) sx += w[i] * lx_[j][i], sy += w[i] * ly_[j][i];
    map_[j].x = sx;
    map_[j].y = sy;
}

namespace
{
double descDist(const std::array<float, 128>& a, const std::array<float, 128>& b)
{
    double s = 0;
    for (int i = 0; i < 128; ++i)
    {
        const double d = double(a[i]) - b[i];
        s += d * d;
    }
    return std::sqrt(s);
}
}  // namespace

const BlockFeatures* DynamicLandmarkMap::windowFeatures()
{
    if (!block_) return nullptr;
    const size_t C = static_cast<size_t>(cfg_.context_blocks);
    window_.push_back(block_);
    while (window_.size() > 2 * C + 1) window_.pop_front();
    if (window_.size() < C + 1) return nullptr;
    const size_t middle = window_.size() - 1 - C;  // C blocks after it (fewer only while filling)
    const std::vector<std::shared_ptr<mrpt::obs::CObservation>> win(window_.begin(), window_.end());
    const BlockFeatures& f = cache_->get(win, middle);
    return f.ok ? &f : nullptr;
}

void DynamicLandmarkMap::predict(const SeabedLandmark& kp, double t, const filter::ParticleSet& ps,
                                 Prediction& pr) const
{
    // z_i = x_i ⊕ Δ ⊕ (0, y), and the measurement noise R in the world
    // frame at the mean sensor heading.
    const size_t N = ps.size();
    const double r2 = cfg_.range_std_m * cfg_.range_std_m, a2 = cfg_.along_std_m * cfg_.along_std_m;
    const motion::Pose2 d = relativePose(t);
    const double cd = std::cos(d.yaw), sd = std::sin(d.yaw);
    pr.zx.resize(N);
    pr.zy.resize(N);
    double qx = 0, qy = 0, qxx = 0, qyy = 0, mc = 0, ms = 0;
    for (size_t i = 0; i < N; ++i)
    {
        const double c = ps.cos_yaw[i], sn = ps.sin_yaw[i];
        const double px = ps.x[i] + c * d.x - sn * d.y, py = ps.y[i] + sn * d.x + c * d.y;
        const double cr = c * cd - sn * sd, sr = sn * cd + c * sd;  // heading of p_r
        pr.zx[i] = px - sr * kp.y_m;
        pr.zy[i] = py + cr * kp.y_m;
        qx += w_[i] * pr.zx[i], qy += w_[i] * pr.zy[i];
        qxx += w_[i] * pr.zx[i] * pr.zx[i], qyy += w_[i] * pr.zy[i] * pr.zy[i];
        mc += w_[i] * cr, ms += w_[i] * sr;
    }
    pr.qx = qx, pr.qy = qy;
    pr.qvar = std::max(0.0, 0.5 * ((qxx - qx * qx) + (qyy - qy * qy)));
    const double th = std::atan2(ms, mc), ct = std::cos(th), st = std::sin(th);
    // R = Rot·diag(σ_a², σ_r²)·Rotᵀ (along = heading, across = left).
    pr.Rxx = a2 * ct * ct + r2 * st * st;
    pr.Ryy = a2 * st * st + r2 * ct * ct;
    pr.Rxy = (a2 - r2) * ct * st;
    // Port (y > 0) looks to the left of the heading, starboard to the right.
    const double side = kp.y_m > 0 ? 1.0 : -1.0;
    pr.look_x = -side * st;
    pr.look_y = side * ct;
}

DynamicLandmarkMap::Association DynamicLandmarkMap::associate(const SeabedLandmark& kp, const Prediction& pr)
{
    // Candidates: old landmarks near the prediction; young ones within
    // same_point_m (this pass) only stop the keypoint from being stored twice.
    Association as;
    std::vector<std::pair<double, int>> score;  // (association score, index)
    const size_t N = pr.zx.size();
    const double pre = cfg_.gate_m + 3 * std::sqrt(pr.qvar) + 1;
    const double min_look_cos = std::cos(cfg_.max_look_angle_deg * kPi / 180) - 1e-12;
    for (size_t j = 0; j < map_.size(); ++j)
    {
        const auto& L = map_[j];
        if (std::abs(L.x - pr.qx) > pre || std::abs(L.y - pr.qy) > pre) continue;
        // Innovation statistics over the particles.
        double nx = 0, ny = 0, nxx = 0, nyy = 0;
        const float* lx = lx_[j].data();
        const float* ly = ly_[j].data();
        for (size_t i = 0; i < N; ++i)
        {
            const double ex = pr.zx[i] - lx[i], ey = pr.zy[i] - ly[i];
            nx += w_[i] * ex, ny += w_[i] * ey, nxx += w_[i] * ex * ex, nyy += w_[i] * ey * ey;
        }
        const double g = std::hypot(nx, ny);
        if (L.created_step + cfg_.min_age_steps > step_)
        {
            as.young = as.young || g < cfg_.same_point_m;
            continue;
        }
        const double v = 0.5 * (L.pxx + L.pyy + pr.Rxx + pr.Ryy) + std::max(0.0, 0.5 * ((nxx - nx * nx) + (nyy - ny * ny)));
        if (g > cfg_.gate_m || g * g > cfg_.gate_sigma * cfg_.gate_sigma * v)
        {
            if (observer_) as.gated.push_back({g, static_cast<int>(j)});
            continue;
        }
        const double look_cos = L.look_x * pr.look_x + L.look_y * pr.look_y;
        ++(look_cos >= 0 ? pairs_.same_side : pairs_.opposite_side);
        if (look_cos < min_look_cos) continue;
        // From the opposite side (allowed by max_look_angle_deg > 90) a flat
        // patch is seen turned by 180° in the frame away from the sonar.
        const double dd = descDist(L.descriptor, look_cos >= 0 ? georeferenced(kp) : otherSide(kp));
        as.candidates.push_back({dd, static_cast<int>(j)});
        if (dd >= cfg_.max_descriptor_distance) continue;
        const double sdd = dd / cfg_.descriptor_scale;
        score.push_back({g * g / v + sdd * sdd + std::log(v), static_cast<int>(j)});
    }
    std::sort(as.candidates.begin(), as.candidates.end());
    std::sort(score.begin(), score.end());
    // The best-scoring landmark alone if the best one of another seabed
    // point scores at least association_margin worse; else all within the
    // margin (soft association).
    if (score.empty()) return as;
    const auto& B = map_[score[0].second];
    as.use.push_back(score[0].second);
    for (size_t m = 1; m < score.size(); ++m)
    {
        if (score[m].first > score[0].first + cfg_.association_margin) break;
        const auto& L = map_[score[m].second];
        if (std::hypot(L.x - B.x, L.y - B.y) > cfg_.same_point_m) as.use.push_back(score[m].second);
    }
    return as;
}

void DynamicLandmarkMap::createLandmark(const SeabedLandmark& kp, const Prediction& pr)
{
    Landmark L;
    L.x = pr.qx, L.y = pr.qy;
    L.pxx = pr.Rxx, L.pxy = pr.Rxy, L.pyy = pr.Ryy;
    L.var = 0.5 * (pr.Rxx + pr.Ryy);
    L.descriptor = georeferenced(kp);
    L.look_x = pr.look_x, L.look_y = pr.look_y;
    L.created_step = step_;
    map_.push_back(L);
    lx_.emplace_back(pr.zx.begin(), pr.zx.end());
    ly_.emplace_back(pr.zy.begin(), pr.zy.end());
}

bool DynamicLandmarkMap::addMixtureLikelihood(const std::vector<int>& use, const Prediction& pr, double* loglik)
{
    // Per-particle likelihood, an equal-weight mixture over the associated
    // landmarks, each Gaussian with S = P_j + R.
    const size_t N = pr.zx.size(), M = use.size();
    gauss_.resize(4 * M);
    for (size_t m = 0; m < M; ++m)
    {
        const auto& L = map_[use[m]];
        const double sxx = L.pxx + pr.Rxx, sxy = L.pxy + pr.Rxy, syy = L.pyy + pr.Ryy;
        const double det = sxx * syy - sxy * sxy;
        gauss_[4 * m] = syy / det, gauss_[4 * m + 1] = -sxy / det, gauss_[4 * m + 2] = sxx / det;
        gauss_[4 * m + 3] = -0.5 * std::log(4 * kPi * kPi * det);
    }
    lls_.resize(M);
    tmp_.resize(N);
    double mx = -std::numeric_limits<double>::infinity();
    const double lw = -std::log(double(M));
    for (size_t i = 0; i < N; ++i)
    {
        double best = -std::numeric_limits<double>::infinity();
        for (size_t m = 0; m < M; ++m)
        {
            const double ex = pr.zx[i] - lx_[use[m]][i], ey = pr.zy[i] - ly_[use[m]][i];
            const double* G = &gauss_[4 * m];
            lls_[m] = G[3] - 0.5 * (G[0] * ex * ex + 2 * G[1] * ex * ey + G[2] * ey * ey);
            best = std::max(best, lls_[m]);
        }
        double sum = 0;
        for (size_t m = 0; m < M; ++m) sum += std::exp(lls_[m] - best);
        tmp_[i] = best + std::log(sum) + lw;
        mx = std::max(mx, tmp_[i]);
    }
    if (!std::isfinite(mx)) return false;
    // Robust: log(ε + ℓ_i/ℓ_max), so one wrong association cannot empty the particle set.
    for (size_t i = 0; i < N; ++i) loglik[i] += std::log(cfg_.outlier_weight + std::exp(tmp_[i] - mx));
    return true;
}

void DynamicLandmarkMap::update(int j, const Prediction& pr)
{
    auto& L = map_[j];
    const double sxx = L.pxx + pr.Rxx, sxy = L.pxy + pr.Rxy, syy = L.pyy + pr.Ryy;
    const double det = sxx * syy - sxy * sxy;
    const double ixx = syy / det, ixy = -sxy / det, iyy = sxx / det;
    // K = P S⁻¹
    const double kxx = L.pxx * ixx + L.pxy * ixy, kxy = L.pxx * ixy + L.pxy * iyy;
    const double kyx = L.pxy * ixx + L.pyy * ixy, kyy = L.pxy * ixy + L.pyy * iyy;
    float* lx = lx_[j].data();
    float* ly = ly_[j].data();
    for (size_t i = 0; i < pr.zx.size(); ++i)
    {
        const double ex = pr.zx[i] - lx[i], ey = pr.zy[i] - ly[i];
        lx[i] = static_cast<float>(lx[i] + kxx * ex + kxy * ey);
        ly[i] = static_cast<float>(ly[i] + kyx * ex + kyy * ey);
    }
    // P ← (I − K) P
    const double pxx = (1 - kxx) * L.pxx - kxy * L.pxy, pxy = (1 - kxx) * L.pxy - kxy * L.pyy;
    const double pyy = -kyx * L.pxy + (1 - kyy) * L.pyy;
    L.pxx = pxx, L.pxy = pxy, L.pyy = pyy;
    L.var = 0.5 * (pxx + pyy);
    refreshMean(j, w_);
}

bool DynamicLandmarkMap::addLogLikelihood(const filter::ParticleView& view, double* loglik)
{
    ++step_;
    const size_t N = view.particles.size();
    if (N == 0) return false;
    if (!lx_.empty() && lx_.front().size() != N)
        throw std::logic_error("DynamicLandmarkMap: the number of particles changed");
    if (view.ancestors.size() == N)
    {
        std::vector<std::vector<float>*> cols;
        for (auto* v : {&lx_, &ly_})
            for (auto& col : *v) cols.push_back(&col);
        followAncestors(view.ancestors, cols);
    }
    normalisedWeights(view, w_);
    const BlockFeatures* f = windowFeatures();
    if (!f) return false;
    bool any = false;
    for (size_t k = 0; k < f->landmarks.size(); ++k)
    {
        const auto& kp = f->landmarks[k];
        ++keypoints_;
        predict(kp, f->t[k], view.particles, pred_);
        const Association as = associate(kp, pred_);
        if (as.use.empty())
        {
            int created = -1;
            if (!as.young && static_cast<int>(map_.size()) < cfg_.max_landmarks)
            {
                createLandmark(kp, pred_);
                created = static_cast<int>(map_.size() - 1);
            }
            if (observer_) observer_({step_, f->t[k], kp.y_m, created, {}, as.candidates, as.gated, pred_.qx, pred_.qy});
            continue;
        }
        if (observer_) observer_({step_, f->t[k], kp.y_m, -1, as.use, as.candidates, as.gated, pred_.qx, pred_.qy});
        if (as.use.size() > 1) ++ambiguous_;
        for (const int j : as.use) ++map_[j].observations;
        ++matched_;
        any = true;
        if (!addMixtureLikelihood(as.use, pred_, loglik)) continue;
        if (as.use.size() == 1) update(as.use[0], pred_);  // unique association only
    }
    return any;
}

}  // namespace amm::sonar
