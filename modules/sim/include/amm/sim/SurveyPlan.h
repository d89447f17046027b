// Survey line plans for simulated missions: a lawnmower, the same lines flown
// again, a second set of lines offset across track (200 % coverage) and cross
// (tie) lines, joined by shortest turns of a given radius (ini/sonar_survey_*.ini).
//
// Glossary
//   start frame   the vehicle's initial pose: x along the first line, y to its left
//   n, L, s       lines per pass, line length [m], spacing between lines [m]
//   r             turn radius [m]; s = 2r gives the usual half-circle turns
//   P, o          passes; each pass's lines are shifted o [m] to the left of the previous pass's
//   line (p, i)   y = i·s + p·o; flown from x = 0 to x = L when i is even, back when odd.
//                 Every pass flies its lines in the same order and directions, so
//                 with o = 0 each patch is seen again from the same side and
//                 direction, and with o = s/2 from the same side by the line
//                 half a spacing away.
//   tie line j    j = 0..T−1 across all lines at x = L·(j + 1)/(T + 1), from
//                 y = −s/2 to y_max + s/2 (alternating direction), flown after the passes
//   transit       the shortest path of radius r from the end of one line to the
//                 start of the next (Dubins 1957: two arcs and a straight, or three arcs)
//
// The path is continuous in time at speed v. Per step the commanded (v, w) is
// v and the heading change over the step divided by dt, so the heading is exact
// at every step and positions are within O(v·w·dt²) of the plan.
#pragma once

#include <string>
#include <vector>

#include "amm/motion/Pose2.h"
#include "amm/motion/VelocityModel.h"

namespace amm::sim
{
/// [controls] profile = survey: the line plan.
struct SurveyPlan
{
    double v = 3;                 ///< speed [m/s], > 0
    int lines = 7;                ///< n, lines per pass, ≥ 1
    double line_length_m = 120;   ///< L, > 0
    double spacing_m = 30;        ///< s, > 0
    double turn_radius_m = 0;     ///< r, 0 = s/2
    int passes = 1;               ///< P, ≥ 1
    double pass_offset_m = 0;     ///< o: across-track shift of each pass [m]
    int tie_lines = 0;            ///< T, ≥ 0

    double radius() const { return turn_radius_m > 0 ? turn_radius_m : 0.5 * spacing_m; }
};

/// One straight line of the plan, in world coordinates and mission time.
struct SurveyLine
{
    enum class Kind
    {
        Survey,
        Tie
    } kind = Kind::Survey;
    int pass = 0;   ///< survey lines: the pass; tie lines: −1
    int index = 0;  ///< line within the pass, or tie line number
    double t_start = 0, t_end = 0;  ///< [s]
    motion::Pose2 from, to;
};

/// A path of constant-speed pieces: straights (w = 0) and arcs (w = ±v/r).
class SurveyPath
{
   public:
    struct Piece
    {
        double t0 = 0, duration = 0;  ///< [s]
        double w = 0;                 ///< [rad/s]
        motion::Pose2 start;
    };

    SurveyPath(const SurveyPlan& plan, const motion::Pose2& start);

    double duration() const { return duration_; }
    /// Steps of dt needed to fly the whole plan: ⌈duration/dt⌉.
    int steps(double dt) const;
    const std::vector<SurveyLine>& lines() const { return lines_; }
    const std::vector<Piece>& pieces() const { return pieces_; }
    /// The planned pose at time t (clamped to [0, duration]).
    motion::Pose2 poseAt(double t) const;
    /// Commanded (v, w) of step k (1-based) over [(k−1)·dt, k·dt]; after the
    /// end of the plan (v, 0).
    motion::VelocityControl control(int k, double dt) const;
    /// Step (1-based) in which each pass's first line starts.
    std::vector<int> passStartSteps(double dt) const;

   private:
    void add(double duration, double w);
    void transitTo(const motion::Pose2& to, double r);
    void straightTo(const motion::Pose2& to);
    double headingAt(double t) const;

    double v_ = 0, duration_ = 0;
    motion::Pose2 end_;
    std::vector<Piece> pieces_;
    std::vector<SurveyLine> lines_;
};

/// The shortest path of turn radius r from a to b (Dubins): up to three
/// pieces as (signed arc length or straight length [m], curvature 1/r, 0 or −1/r).
/// Each candidate word is checked by flying it; throws std::logic_error if none
/// reaches b (cannot happen for r > 0).
std::vector<std::pair<double, double>> dubinsPath(const motion::Pose2& a, const motion::Pose2& b, double r);

}  // namespace amm::sim
