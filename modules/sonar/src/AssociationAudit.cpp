#include "amm/sonar/AssociationAudit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <variant>

#include "amm/sim/Simulator.h"

namespace amm::sonar
{
TrueTrack::TrueTrack(std::vector<double> t, std::vector<motion::Pose2> poses) : t_(std::move(t)), poses_(std::move(poses))
{
    if (t_.size() != poses_.size()) throw std::invalid_argument("TrueTrack: one pose per time");
    for (size_t i = 1; i < t_.size(); ++i)
        if (!(t_[i] > t_[i - 1])) throw std::invalid_argument("TrueTrack: times must increase strictly");
}

TrueTrack TrueTrack::ofSimulation(const sim::SimResult& s)
{
    const auto& steps = s.dataset.steps;
    if (steps.empty() || s.truth.size() != steps.size() + 1) return {};
    const auto* u = std::get_if<motion::VelocityControl>(&steps[0].u);
    const double dt = u ? u->dt : steps.size() > 1 ? steps[1].t - steps[0].t : 1.0;
    std::vector<double> t{steps[0].t - dt};
    for (const auto& st : steps) t.push_back(st.t);
    return {std::move(t), s.truth};
}

std::optional<motion::Pose2> TrueTrack::at(double t) const
{
    if (t_.empty() || t < t_.front() || t > t_.back()) return std::nullopt;
    const size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
    if (i >= t_.size()) return poses_.back();
    const auto& a = poses_[i - 1];
    const auto& b = poses_[i];
    const double f = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
    return motion::Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                         motion::wrapToPi(a.yaw + f * motion::wrapToPi(b.yaw - a.yaw))};
}

AuditCounts& AuditCounts::operator+=(const AuditCounts& o)
{
    keypoints += o.keypoints;
    right += o.right, wrong += o.wrong, soft_right += o.soft_right, soft_wrong += o.soft_wrong;
    missed_descriptor += o.missed_descriptor, missed_gate += o.missed_gate, unseen += o.unseen;
    missed_gate_sigma_only += o.missed_gate_sigma_only;
    return *this;
}

AuditCounts sum(const std::vector<AuditCounts>& steps)
{
    AuditCounts s;
    for (const auto& c : steps) s += c;
    return s;
}

AssociationAudit::AssociationAudit(TrueTrack truth, const LandmarkConfig& cfg, double tolerance_m)
    : truth_(std::move(truth)),
      tol_(tolerance_m),
      gate_m_(cfg.gate_m),
      min_look_cos_(std::cos(cfg.max_look_angle_deg * kPi / 180) - 1e-12),
      min_age_(static_cast<size_t>(std::max(0, cfg.min_age_steps)))
{
    if (!(tolerance_m > 0)) throw std::invalid_argument("AssociationAudit: tolerance_m must be > 0");
}

void AssociationAudit::attach(DynamicLandmarkMap& map)
{
    map.setObserver([this](const DynamicLandmarkMap::Event& e) { observe(e); });
}

int AssociationAudit::rightLandmark(double x, double y, double look_x, double look_y, size_t step) const
{
    int best = -1;
    double bd = tol_;
    for (size_t j = 0; j < landmarks_.size(); ++j)
    {
        const auto& L = landmarks_[j];
        if (!L || L->created_step + min_age_ > step) continue;
        if (L->look_x * look_x + L->look_y * look_y < min_look_cos_) continue;
        const double d = std::hypot(L->x - x, L->y - y);
        if (d <= bd) bd = d, best = static_cast<int>(j);
    }
    return best;
}

void AssociationAudit::observe(const DynamicLandmarkMap::Event& e)
{
    const size_t step = std::max<size_t>(e.step, 1);
    if (steps_.size() < step) steps_.resize(step);
    if (e.created >= 0 && landmarks_.size() <= static_cast<size_t>(e.created))
        landmarks_.resize(static_cast<size_t>(e.created) + 1);
    const auto p = truth_.at(e.t);
    // A landmark is known when its keypoint was judged (its time on the track).
    const auto known = [&](int j) {
        return j >= 0 && static_cast<size_t>(j) < landmarks_.size() && landmarks_[static_cast<size_t>(j)];
    };
    if (!p || !std::all_of(e.associated.begin(), e.associated.end(), known))
    {
        ++untimed_;
        return;
    }
    // z* = x*(t_r) ⊕ (0, y); the look direction is the heading turned +90° for port.
    const double c = std::cos(p->yaw), s = std::sin(p->yaw);
    const double x = p->x - s * e.y_m, y = p->y + c * e.y_m;
    const double side = e.y_m > 0 ? 1.0 : -1.0;
    const double lx = -side * s, ly = side * c;
    auto& n = steps_[step - 1];
    ++n.keypoints;
    const auto distance = [&](int j) {
        if (!known(j)) return std::numeric_limits<double>::infinity();
        const auto& L = *landmarks_[static_cast<size_t>(j)];
        return std::hypot(L.x - x, L.y - y);
    };
    const auto isRight = [&](int j) { return distance(j) <= tol_; };
    if (e.associated.size() == 1)
    {
        distances_.push_back(distance(e.associated[0]));
        ++(isRight(e.associated[0]) ? n.right : n.wrong);
    }
    else if (!e.associated.empty())
        ++(std::any_of(e.associated.begin(), e.associated.end(), isRight) ? n.soft_right : n.soft_wrong);
    else if (const int r = rightLandmark(x, y, lx, ly, step); r >= 0)
    {
        const auto holdsRight = [&](const std::pair<double, int>& dc) { return isRight(dc.second); };  // r or a twin
        if (std::any_of(e.candidates.begin(), e.candidates.end(), holdsRight))
            ++n.missed_descriptor;
        else
        {
            ++n.missed_gate;
            // Refused by the gate in standard deviations although within gate_m.
            if (std::any_of(e.gated.begin(), e.gated.end(),
                            [&](const auto& g) { return holdsRight(g) && g.first <= gate_m_; }))
                ++n.missed_gate_sigma_only;
        }
    }
    else
        ++n.unseen;
    if (e.created >= 0) landmarks_[static_cast<size_t>(e.created)] = TrueLandmark{x, y, lx, ly, step};
}

}  // namespace amm::sonar
