#include "amm/sonar/DynamicLandmarkMap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "amm/io/IniReader.h"
#include "amm/sonar/CObservationSideScan.h"

namespace amm::sonar
{
void LandmarkConfig::fromIni(io::IniReader& ini)
{
    const std::string s = kSection;
    ini.claimSection(s);
    range_std_m = ini.getDouble(s, "range_std_m", range_std_m, io::Bounds::gt(0));
    along_std_m = ini.getDouble(s, "along_std_m", along_std_m, io::Bounds::ge(0));
    gate_m = ini.getDouble(s, "gate_m", gate_m, io::Bounds::gt(0));
    ratio = ini.getDouble(s, "ratio", ratio, io::Bounds::openClosed(0, 1));
    max_descriptor_distance = ini.getDouble(s, "max_descriptor_distance", max_descriptor_distance, io::Bounds::gt(0));
    outlier_weight = ini.getDouble(s, "outlier_weight", outlier_weight, io::Bounds::ge(0));
    max_landmarks = static_cast<int>(ini.getInt(s, "max_landmarks", max_landmarks, 0, 100000000));
    min_age_steps = static_cast<int>(ini.getInt(s, "min_age_steps", min_age_steps, 0, 100000000));
    same_point_m = ini.getDouble(s, "same_point_m", same_point_m, io::Bounds::ge(0));
}

void LandmarkConfig::toIni(io::IniWriter& out) const
{
    const std::string s = kSection;
    out.set(s, "range_std_m", range_std_m);
    out.set(s, "along_std_m", along_std_m);
    out.set(s, "gate_m", gate_m);
    out.set(s, "ratio", ratio);
    out.set(s, "max_descriptor_distance", max_descriptor_distance);
    out.set(s, "outlier_weight", outlier_weight);
    out.set(s, "max_landmarks", max_landmarks);
    out.set(s, "min_age_steps", min_age_steps);
    out.set(s, "same_point_m", same_point_m);
}

const BlockFeatures& FeatureCache::get(const std::shared_ptr<mrpt::obs::CObservation>& obs)
{
    auto it = cache_.find(obs.get());
    if (it != cache_.end()) return it->second.second;
    BlockFeatures f;
    if (const auto* ss = dynamic_cast<const CObservationSideScan*>(obs.get()); ss && !ss->pings.empty())
    {
        const auto b = processBlock(ss->pings, 0, ss->pings.size(), params_);
        f.ok = b.ok;
        if (b.ok)
        {
            f.landmarks = b.landmarks;
            const int n = static_cast<int>(ss->pings.size());
            for (const auto& L : b.landmarks)
            {
                const double r = std::clamp(static_cast<double>(L.row), 0.0, double(n - 1));
                const int r0 = static_cast<int>(std::floor(r)), r1 = std::min(r0 + 1, n - 1);
                const double t0 = mrpt::Clock::toDouble(ss->pings[r0].timestamp),
                             t1 = mrpt::Clock::toDouble(ss->pings[r1].timestamp);
                f.t.push_back(t0 + (r - r0) * (t1 - t0));
            }
        }
    }
    return cache_.emplace(obs.get(), std::make_pair(obs, std::move(f))).first->second.second;
}

DynamicLandmarkMap::DynamicLandmarkMap(LandmarkConfig cfg, std::shared_ptr<FeatureCache> cache)
    : cfg_(cfg), cache_(std::move(cache))
{
}

void DynamicLandmarkMap::install(filter::ParticleFilter& pf)
{
    filter::ParticleFilter* p = &pf;
    pf.setExtraLikelihood([this, p](const data::Step& s, const filter::ParticleSet& ps, std::vector<double>& ll) {
        return apply(s, ps, ll, p->lastStats().estimate);
    });
}

motion::Pose2 DynamicLandmarkMap::backAlongArc(const motion::Pose2& x, const motion::Control& u, double back)
{
    if (back <= 0) return x;
    return motion::VelocityModel::propagate(x, motion::Velocities{-u.v, -u.w, 0}, back);
}

void DynamicLandmarkMap::flushPending(const motion::Pose2& est)
{
    for (const auto& pd : pending_)
    {
        if (static_cast<int>(map_.size()) >= cfg_.max_landmarks) break;
        const auto p = backAlongArc(est, pd.u, pd.back);
        Landmark L;
        L.x = p.x - std::sin(p.yaw) * pd.kp.y_m;
        L.y = p.y + std::cos(p.yaw) * pd.kp.y_m;
        L.descriptor = pd.kp.descriptor;
        L.created_step = step_ - 1;
        map_.push_back(L);
    }
    pending_.clear();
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

bool DynamicLandmarkMap::apply(const data::Step& s, const filter::ParticleSet& ps, std::vector<double>& loglik,
                               const motion::Pose2& prev)
{
    ++step_;
    flushPending(prev);
    const motion::Pose2 pred = motion::VelocityModel::propagate(prev, motion::Velocities{s.u.v, s.u.w, 0}, s.u.dt);
    bool any = false;
    const size_t N = ps.size();
    std::vector<double> tmp(N);
    const double ir2 = 1.0 / (cfg_.range_std_m * cfg_.range_std_m);
    const double ia2 = cfg_.along_std_m > 0 ? 1.0 / (cfg_.along_std_m * cfg_.along_std_m) : 0.0;
    // Gate: gate_m at most, else 3 standard deviations of the predicted
    // particle cloud plus same_point_m (a wrong association is likely when the
    // gate is much wider than the real uncertainty).
    double mxp = 0, myp = 0, vxy = 0;
    for (size_t i = 0; i < N; ++i) mxp += ps.x[i] / N, myp += ps.y[i] / N;
    for (size_t i = 0; i < N; ++i) vxy += (std::pow(ps.x[i] - mxp, 2) + std::pow(ps.y[i] - myp, 2)) / N;
    const double gate = std::min(cfg_.gate_m, 3 * std::sqrt(vxy) + cfg_.same_point_m);
    for (const auto& obs : s.other)
    {
        if (!obs) continue;
        const BlockFeatures& f = cache_->get(obs);
        if (!f.ok) continue;
        for (size_t k = 0; k < f.landmarks.size(); ++k)
        {
            const auto& kp = f.landmarks[k];
            ++keypoints_;
            const double back = s.t - f.t[k];
            const auto pr = backAlongArc(pred, s.u, back);
            const double qx = pr.x - std::sin(pr.yaw) * kp.y_m, qy = pr.y + std::cos(pr.yaw) * kp.y_m;
            // Nearest descriptor among old and young landmarks in the gate.
            int best = -1, youngBest = -1;
            double d1 = std::numeric_limits<double>::infinity(), y1 = d1;
            std::vector<std::pair<double, int>> cand;
            for (size_t j = 0; j < map_.size(); ++j)
            {
                const auto& L = map_[j];
                if (std::hypot(L.x - qx, L.y - qy) > gate) continue;
                const double d = descDist(L.descriptor, kp.descriptor);
                if (L.created_step + cfg_.min_age_steps > step_)
                {
                    if (d < y1 && std::hypot(L.x - qx, L.y - qy) < cfg_.same_point_m) y1 = d, youngBest = static_cast<int>(j);
                    continue;
                }
                cand.push_back({d, static_cast<int>(j)});
                if (d < d1) d1 = d, best = static_cast<int>(j);
            }
            // Candidates: descriptor within max_descriptor_distance; if the
            // nearest passes the ratio test against another seabed point, it
            // alone is kept; otherwise every candidate is kept and each particle
            // is weighted by the mixture over them (soft association: the
            // particles near the truth explain the keypoint with the right
            // landmark, so an ambiguous descriptor cannot drag the estimate).
            std::vector<int> use;
            if (best >= 0 && d1 < cfg_.max_descriptor_distance)
            {
                double d2 = std::numeric_limits<double>::infinity();
                for (const auto& [d, j] : cand)
                    if (j != best && std::hypot(map_[j].x - map_[best].x, map_[j].y - map_[best].y) > cfg_.same_point_m)
                        d2 = std::min(d2, d);
                if (!(d2 < 1e300) || d1 < cfg_.ratio * d2)
                    use.push_back(best);
                else
                    for (const auto& [d, j] : cand)
                        if (d < cfg_.max_descriptor_distance) use.push_back(j);
            }
            if (use.empty())
            {
                if (!(youngBest >= 0 && y1 < cfg_.max_descriptor_distance)) pending_.push_back({kp, back, s.u});
                continue;
            }
            for (const int j : use) ++map_[j].observations;
            ++matched_;
            any = true;
            double mx = -std::numeric_limits<double>::infinity();
            const double lw = -std::log(double(use.size()));
            for (size_t i = 0; i < N; ++i)
            {
                const auto p = backAlongArc(ps.pose(i), s.u, back);
                const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
                double best_ll = -std::numeric_limits<double>::infinity(), sum = 0;
                double lls[64];
                const size_t nu = std::min<size_t>(use.size(), 64);
                for (size_t m = 0; m < nu; ++m)
                {
                    const auto& L = map_[use[m]];
                    const double dx = L.x - p.x, dy = L.y - p.y;
                    const double along = dx * c + dy * sn, across = -dx * sn + dy * c;
                    const double rho = (across >= 0 ? 1.0 : -1.0) * std::hypot(dx, dy);
                    const double e = rho - kp.y_m;
                    lls[m] = -0.5 * (e * e * ir2 + along * along * ia2);
                    best_ll = std::max(best_ll, lls[m]);
                }
                for (size_t m = 0; m < nu; ++m) sum += std::exp(lls[m] - best_ll);
                tmp[i] = best_ll + std::log(sum) + lw;
                mx = std::max(mx, tmp[i]);
            }
            // Robust: log(ε + exp(ll)) relative to the best particle, so a
            // wrong association flattens rather than empties the weights.
            for (size_t i = 0; i < N; ++i) loglik[i] += std::log(cfg_.outlier_weight + std::exp(tmp[i] - mx));
        }
    }
    return any;
}

}  // namespace amm::sonar
