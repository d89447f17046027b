#include "amm/sim/SurveyPlan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace amm::sim
{
namespace
{
double mod2pi(double a)
{
    a = std::fmod(a, 2 * kPi);
    return a < 0 ? a + 2 * kPi : a;
}

/// Flies pieces (length, curvature) at unit speed from a.
motion::Pose2 fly(motion::Pose2 a, const std::vector<std::pair<double, double>>& pieces)
{
    for (const auto& [len, kappa] : pieces) a = motion::VelocityModel::propagate(a, motion::Velocities{1, kappa, 0}, len);
    return a;
}

/// The six Dubins words in the normalised frame (Shkel and Lumelsky 2001):
/// lengths (t, p, q) of the three pieces in units of r, curvature signs per
/// piece; a word that does not exist has a negative or NaN length.
struct Word
{
    std::array<double, 3> len;
    std::array<int, 3> turn;  ///< +1 left, 0 straight, −1 right
};

std::array<Word, 6> dubinsWords(double d, double al, double be)
{
    const double sa = std::sin(al), sb = std::sin(be), ca = std::cos(al), cb = std::cos(be);
    const double cab = std::cos(al - be), nan = std::numeric_limits<double>::quiet_NaN();
    std::array<Word, 6> w{};
    {  // LSL
        const double p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb);
        const double t1 = std::atan2(cb - ca, d + sa - sb);
        w[0] = {{mod2pi(t1 - al), p2 >= 0 ? std::sqrt(p2) : nan, mod2pi(be - t1)}, {1, 0, 1}};
    }
    {  // RSR
        const double p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa);
        const double t1 = std::atan2(ca - cb, d - sa + sb);
        w[1] = {{mod2pi(al - t1), p2 >= 0 ? std::sqrt(p2) : nan, mod2pi(t1 - be)}, {-1, 0, -1}};
    }
    {  // LSR
        const double p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb);
        const double p = p2 >= 0 ? std::sqrt(p2) : nan;
        const double t0 = std::atan2(-ca - cb, d + sa + sb) - std::atan2(-2.0, p);
        w[2] = {{mod2pi(t0 - al), p, mod2pi(t0 - be)}, {1, 0, -1}};
    }
    {  // RSL
        const double p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb);
        const double p = p2 >= 0 ? std::sqrt(p2) : nan;
        const double t0 = std::atan2(ca + cb, d - sa - sb) - std::atan2(2.0, p);
        w[3] = {{mod2pi(al - t0), p, mod2pi(be - t0)}, {-1, 0, 1}};
    }
    {  // RLR
        const double c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8;
        const double phi = std::atan2(ca - cb, d - sa + sb);
        const double p = std::abs(c) <= 1 ? mod2pi(2 * kPi - std::acos(c)) : nan;
        const double t = mod2pi(al - phi + mod2pi(p / 2));
        w[4] = {{t, p, mod2pi(al - be - t + mod2pi(p))}, {-1, 1, -1}};
    }
    {  // LRL
        const double c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8;
        const double phi = std::atan2(ca - cb, d + sa - sb);
        const double p = std::abs(c) <= 1 ? mod2pi(2 * kPi - std::acos(c)) : nan;
        const double t = mod2pi(-al - phi + p / 2);
        w[5] = {{t, p, mod2pi(mod2pi(be) - al - t + mod2pi(p))}, {1, -1, 1}};
    }
    return w;
}
}  // namespace

std::vector<std::pair<double, double>> dubinsPath(const motion::Pose2& a, const motion::Pose2& b, double r)
{
    if (!(r > 0)) throw std::invalid_argument("dubinsPath: the turn radius must be > 0");
    const double dx = b.x - a.x, dy = b.y - a.y, D = std::hypot(dx, dy);
    const double th = D > 0 ? std::atan2(dy, dx) : 0.0;
    const double tol = 1e-6 * std::max(1.0, D + r);
    std::vector<std::pair<double, double>> best;
    double best_len = std::numeric_limits<double>::infinity();
    for (const Word& w : dubinsWords(D / r, mod2pi(a.yaw - th), mod2pi(b.yaw - th)))
    {
        const double len = r * (w.len[0] + w.len[1] + w.len[2]);
        if (!std::isfinite(len) || w.len[0] < 0 || w.len[1] < 0 || w.len[2] < 0 || len >= best_len) continue;
        std::vector<std::pair<double, double>> pieces;
        for (int k = 0; k < 3; ++k)
            if (w.len[k] * r > 1e-12) pieces.emplace_back(w.len[k] * r, w.turn[k] / r);
        // Every word is checked by flying it: a sign slip in a formula drops
        // that word instead of steering the vehicle elsewhere.
        const motion::Pose2 e = fly(a, pieces);
        if (std::hypot(e.x - b.x, e.y - b.y) > tol || std::abs(motion::wrapToPi(e.yaw - b.yaw)) > 1e-6) continue;
        best = std::move(pieces);
        best_len = len;
    }
    if (!std::isfinite(best_len)) throw std::logic_error("dubinsPath: no path reaches the goal");
    return best;
}

SurveyPath::SurveyPath(const SurveyPlan& plan, const motion::Pose2& start) : v_(plan.v), end_(start)
{
    if (!(plan.v > 0) || plan.lines < 1 || !(plan.line_length_m > 0) || !(plan.spacing_m > 0) || plan.passes < 1 ||
        plan.tie_lines < 0 || !(plan.radius() > 0))
        throw std::invalid_argument("SurveyPath: invalid plan");
    const double c = std::cos(start.yaw), s = std::sin(start.yaw), L = plan.line_length_m, r = plan.radius();
    auto world = [&](double x, double y, double yaw) { return motion::compose(start, c, s, x, y, yaw); };
    double ymin = 0, ymax = 0;
    for (int p = 0; p < plan.passes; ++p)
        for (int i = 0; i < plan.lines; ++i)
        {
            const double y = i * plan.spacing_m + p * plan.pass_offset_m;
            ymin = std::min(ymin, y), ymax = std::max(ymax, y);
            const bool back = i % 2 == 1;
            const motion::Pose2 from = world(back ? L : 0, y, back ? kPi : 0), to = world(back ? 0 : L, y, back ? kPi : 0);
            if (p > 0 || i > 0) transitTo(from, r);
            const double t0 = duration_;
            straightTo(to);
            lines_.push_back({SurveyLine::Kind::Survey, p, i, t0, duration_, from, to});
        }
    for (int j = 0; j < plan.tie_lines; ++j)
    {
        const double x = L * (j + 1) / (plan.tie_lines + 1), lo = ymin - 0.5 * plan.spacing_m,
                     hi = ymax + 0.5 * plan.spacing_m;
        const bool back = j % 2 == 1;
        const motion::Pose2 from = world(x, back ? hi : lo, back ? -kPi / 2 : kPi / 2);
        const motion::Pose2 to = world(x, back ? lo : hi, back ? -kPi / 2 : kPi / 2);
        transitTo(from, r);
        const double t0 = duration_;
        straightTo(to);
        lines_.push_back({SurveyLine::Kind::Tie, -1, j, t0, duration_, from, to});
    }
}

void SurveyPath::add(double duration, double w)
{
    if (!(duration > 0)) return;
    pieces_.push_back({duration_, duration, w, end_});
    end_ = motion::VelocityModel::propagate(end_, motion::Velocities{v_, w, 0}, duration);
    duration_ += duration;
}

void SurveyPath::straightTo(const motion::Pose2& to)
{
    add(std::hypot(to.x - end_.x, to.y - end_.y) / v_, 0);
    end_ = to;
}

void SurveyPath::transitTo(const motion::Pose2& to, double r)
{
    for (const auto& [len, kappa] : dubinsPath(end_, to, r)) add(len / v_, kappa * v_);
    end_ = to;
}

int SurveyPath::steps(double dt) const { return static_cast<int>(std::ceil(duration_ / dt - 1e-9)); }

motion::Pose2 SurveyPath::poseAt(double t) const
{
    if (pieces_.empty()) return end_;
    t = std::clamp(t, 0.0, duration_);
    auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t, [](double x, const Piece& p) { return x < p.t0; });
    const Piece& p = *std::prev(it == pieces_.begin() ? std::next(it) : it);
    return motion::VelocityModel::propagate(p.start, motion::Velocities{v_, p.w, 0}, t - p.t0);
}

motion::VelocityControl SurveyPath::control(int k, double dt) const
{
    motion::VelocityControl u;
    u.dt = dt;
    u.v = v_;
    const double t0 = (k - 1) * dt, t1 = k * dt;
    if (t0 >= duration_) return u;
    // The heading change over the step (less than π: validate() bounds v·dt/r).
    u.w = motion::wrapToPi(poseAt(t1).yaw - poseAt(t0).yaw) / dt;
    return u;
}

std::vector<int> SurveyPath::passStartSteps(double dt) const
{
    std::vector<int> out;
    for (const auto& l : lines_)
        if (l.kind == SurveyLine::Kind::Survey && l.index == 0)
            out.push_back(static_cast<int>(std::floor(l.t_start / dt + 1e-9)) + 1);
    return out;
}

}  // namespace amm::sim
