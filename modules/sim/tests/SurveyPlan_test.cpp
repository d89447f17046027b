#include "amm/sim/SurveyPlan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ParseSimConfig.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/SimConfig.h"

using namespace amm;

namespace
{
double pathLength(const std::vector<std::pair<double, double>>& p)
{
    double s = 0;
    for (const auto& piece : p) s += piece.first;
    return s;
}

motion::Pose2 flyUnit(motion::Pose2 a, const std::vector<std::pair<double, double>>& p)
{
    for (const auto& [len, kappa] : p) a = motion::VelocityModel::propagate(a, motion::Velocities{1, kappa, 0}, len);
    return a;
}

/// Flies the per-step commands of the plan from its start with the exact arcs.
std::vector<motion::Pose2> flyControls(const sim::SurveyPath& path, const motion::Pose2& start, double dt, int steps)
{
    std::vector<motion::Pose2> x{start};
    for (int k = 1; k <= steps; ++k)
    {
        const auto u = path.control(k, dt);
        x.push_back(motion::VelocityModel::propagate(x.back(), motion::Velocities{u.v, u.w, 0}, dt));
    }
    return x;
}

using sim::test::errorOf;
using sim::test::parse;
}  // namespace

TEST(SurveyPlan, DubinsPathsReachTheGoalAndAreShortest)
{
    const double r = 15;
    // A U-turn to the left onto a line 2r away: one half circle, π r.
    const auto u = sim::dubinsPath({0, 0, 0}, {0, 2 * r, kPi}, r);
    EXPECT_NEAR(pathLength(u), kPi * r, 1e-9);
    ASSERT_EQ(u.size(), 1u);
    EXPECT_NEAR(u[0].second, 1 / r, 1e-12);  // a left turn
    // The same to the right: a right turn.
    const auto ur = sim::dubinsPath({0, 0, 0}, {0, -2 * r, kPi}, r);
    EXPECT_NEAR(pathLength(ur), kPi * r, 1e-9);
    EXPECT_NEAR(ur[0].second, -1 / r, 1e-12);
    // Straight ahead.
    const auto s = sim::dubinsPath({1, 2, 0.3}, {1 + 50 * std::cos(0.3), 2 + 50 * std::sin(0.3), 0.3}, r);
    EXPECT_NEAR(pathLength(s), 50, 1e-9);
    // Random pairs: always reached, never shorter than the straight distance
    // and never longer than a full turn at each end plus the distance.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> pos(-100, 100), ang(-kPi, kPi);
    for (int n = 0; n < 2000; ++n)
    {
        const motion::Pose2 a{pos(rng), pos(rng), ang(rng)}, b{pos(rng), pos(rng), ang(rng)};
        const auto p = sim::dubinsPath(a, b, r);
        const motion::Pose2 e = flyUnit(a, p);
        ASSERT_NEAR(e.x, b.x, 1e-4) << n;
        ASSERT_NEAR(e.y, b.y, 1e-4) << n;
        ASSERT_NEAR(motion::wrapToPi(e.yaw - b.yaw), 0, 1e-6) << n;
        const double D = std::hypot(b.x - a.x, b.y - a.y);
        EXPECT_GE(pathLength(p), D - 1e-9);
        EXPECT_LE(pathLength(p), D + 4 * kPi * r + 1e-9);
    }
}

TEST(SurveyPlan, TheCommandsFlyTheLinesOfTheLawnmowerRepeatAndOffsetPlans)
{
    const motion::Pose2 start{100, 50, 0.4};
    for (double offset : {0.0, 15.0})
    {
        sim::SurveyPlan plan;
        plan.v = 3, plan.lines = 4, plan.line_length_m = 90, plan.spacing_m = 30, plan.passes = 2;
        plan.pass_offset_m = offset, plan.tie_lines = 1;
        const sim::SurveyPath path(plan, start);
        ASSERT_EQ(path.lines().size(), 9u);
        // Every line starts and ends where the plan puts it. A step that
        // holds a switch between an arc and a straight turns at its mean rate,
        // O(v·w·dt²) off per switch, so the error shrinks with dt.
        for (const auto& [dt, tol] : {std::pair{1.0, 1.0}, std::pair{0.1, 0.1}})
        {
            const auto x = flyControls(path, start, dt, path.steps(dt));
            for (const auto& l : path.lines())
            {
                const double len = std::hypot(l.to.x - l.from.x, l.to.y - l.from.y);
                EXPECT_NEAR(l.t_end - l.t_start, len / plan.v, 1e-9);
                for (double t : {l.t_start, l.t_end})
                {
                    const auto& xk = x[static_cast<size_t>(std::lround(t / dt))];
                    const auto p = path.poseAt(std::round(t / dt) * dt);
                    EXPECT_NEAR(xk.x, p.x, tol) << "dt " << dt << " pass " << l.pass << " line " << l.index;
                    EXPECT_NEAR(xk.y, p.y, tol) << "dt " << dt << " pass " << l.pass << " line " << l.index;
                    EXPECT_NEAR(motion::wrapToPi(xk.yaw - p.yaw), 0, 1e-9);
                }
            }
        }
        const double dt = 1;
        // Line (p, i) in the start frame: y = i·s + p·o, alternating direction,
        // the second pass in the same directions as the first.
        for (const auto& l : path.lines())
        {
            const auto f = motion::between(start, l.from), t = motion::between(start, l.to);
            if (l.kind == sim::SurveyLine::Kind::Tie)
            {
                EXPECT_NEAR(f.x, 45, 1e-6);
                EXPECT_NEAR(f.y, -15, 1e-6);
                EXPECT_NEAR(t.y, 3 * 30 + offset + 15, 1e-6);
                EXPECT_NEAR(f.yaw, kPi / 2, 1e-9);
                continue;
            }
            EXPECT_NEAR(f.y, l.index * 30 + l.pass * offset, 1e-6);
            EXPECT_NEAR(t.y, f.y, 1e-6);
            EXPECT_NEAR(f.x, l.index % 2 ? 90 : 0, 1e-6);
            EXPECT_NEAR(t.x, l.index % 2 ? 0 : 90, 1e-6);
            EXPECT_NEAR(std::abs(motion::wrapToPi(f.yaw)), l.index % 2 ? kPi : 0, 1e-9);
        }
        // Within a pass the turns are half circles of radius s/2 (π·15 m).
        EXPECT_NEAR(path.lines()[1].t_start - path.lines()[0].t_end, kPi * 15 / 3, 1e-6);
        const auto starts = path.passStartSteps(dt);
        ASSERT_EQ(starts.size(), 2u);
        EXPECT_EQ(starts[0], 1);
        EXPECT_EQ(starts[1], static_cast<int>(std::floor(path.lines()[4].t_start)) + 1);
        // The heading never changes by more than v·dt/r in one step.
        for (int k = 1; k <= path.steps(dt); ++k) EXPECT_LE(std::abs(path.control(k, dt).w), 3 / 15.0 + 1e-9) << k;
    }
}

TEST(SurveyPlan, ReadFromControlsWithItsErrorsNamed)
{
    const std::string base =
        "[simulation]\nsteps = 900\ninitial_x = 100\ninitial_y = 50\n[controls]\nprofile = survey\nv = 3\n"
        "survey_lines = 4\nsurvey_line_length_m = 90\nsurvey_spacing_m = 30\nsurvey_passes = 2\nsurvey_tie_lines = 1\n";
    const auto c = parse(base);
    ASSERT_TRUE(c.controls.survey_path);
    EXPECT_EQ(c.controls.survey.lines, 4);
    const auto u = c.controls.at(1, 1.0);
    EXPECT_EQ(u.v, 3.0);
    EXPECT_EQ(u.w, 0.0);
    // The first turn is a left turn at v/r.
    EXPECT_NEAR(c.controls.at(32, 1.0).w, 3 / 15.0, 1e-9);
    // Round trip through toIni.
    config::IniWriter w;
    c.toIni(w);
    const auto b = parse(w.str());
    EXPECT_EQ(b.controls.survey_path->steps(1.0), c.controls.survey_path->steps(1.0));
    // Errors name the key and say what is wrong.
    const std::string shortSteps = errorOf("[simulation]\nsteps = 100\n" + base.substr(base.find("initial_x")));
    EXPECT_NE(shortSteps.find("[simulation] steps"), std::string::npos) << shortSteps;
    EXPECT_NE(shortSteps.find("give steps >="), std::string::npos) << shortSteps;
    EXPECT_NE(errorOf(base + "w = 0.1\n").find("[controls] w"), std::string::npos);
    EXPECT_NE(errorOf(base + "survey_turn_radius_m = 1\n").find("survey_turn_radius_m"), std::string::npos);
    std::string zero = base;
    zero.replace(zero.find("survey_lines = 4"), 16, "survey_lines = 0");
    EXPECT_NE(errorOf(zero).find("survey_lines"), std::string::npos) << errorOf(zero);
    EXPECT_NE(errorOf("[controls]\nprofile = constant\nsurvey_lines = 3\n").find("only used with profile = survey"),
              std::string::npos);
}

TEST(SurveyPlan, ShippedSurveysChangeTheDvlWhenTheSecondPassStarts)
{
    for (const char* f : {"/ini/sonar_survey_repeat.ini", "/ini/sonar_survey_200.ini"})
    {
        config::IniReader ini(std::string(AMM_SOURCE_DIR) + f);
        sim::SimConfig c;
        ASSERT_NO_THROW(c.fromIni(ini)) << f;
        ASSERT_EQ(c.controls.profile, sim::ControlProfile::Survey) << f;
        const auto& path = *c.controls.survey_path;
        EXPECT_EQ(c.steps, path.steps(c.dt)) << f << ": steps should be the plan's length";
        const auto starts = path.passStartSteps(c.dt);
        ASSERT_EQ(starts.size(), 2u) << f;
        const auto change = ini.getDoubleList("sonar", "dvl_changes", {});
        ASSERT_FALSE(change.empty()) << f;
        EXPECT_EQ(static_cast<int>(change[0]), starts[1]) << f;
        EXPECT_EQ(path.lines().back().kind, sim::SurveyLine::Kind::Tie) << f;
    }
}
