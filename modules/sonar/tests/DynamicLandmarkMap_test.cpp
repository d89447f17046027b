#include "amm/sonar/DynamicLandmarkMap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "amm/config/IniReader.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"
#include "CircleMission.h"

using namespace amm;
using namespace amm::sonar;

namespace
{
struct Run
{
    double rmse = 0, rmse_dr = 0;
    size_t matched = 0, keypoints = 0;
};

// The thesis circle with a noisy DVL; the filter sees no beacon, only the
// sonar landmarks.
Run circleRun(uint64_t seed, int steps, double along_std, double dvl_v = 0.1, double dvl_w = 0.01)
{
    const auto r = test::circleMission(seed, steps, dvl_v, dvl_w);
    const auto fc = test::startAtTheTruth(r, 300);  // the true start, heading 0
    filter::ParticleFilter<motion::VelocityModel> pf(fc, r.true_params[0], seed);
    pf.initialize();
    LandmarkConfig lc;
    lc.along_std_m = along_std;
    DynamicLandmarkMap lm(lc, std::make_shared<FeatureCache>(ProcessingParams{}));
    const auto u = data::velocityControls(r.dataset);
    const auto dr = motion::VelocityModel::deadReckoning(r.truth[0], u);
    Run out;
    for (int k = 1; k <= steps; ++k)
    {
        const auto& s = r.dataset.steps[k - 1];
        lm.setObservation(s.t, u[k - 1], s.other);
        const auto& e = pf.step(u[k - 1], {&lm}).estimate;
        const double err = std::hypot(e.x - r.truth[k].x, e.y - r.truth[k].y);
        const double errd = std::hypot(dr[k].x - r.truth[k].x, dr[k].y - r.truth[k].y);
        out.rmse += err * err / steps;
        out.rmse_dr += errd * errd / steps;
    }
    out.rmse = std::sqrt(out.rmse);
    out.rmse_dr = std::sqrt(out.rmse_dr);
    out.matched = lm.matched();
    out.keypoints = lm.keypoints();
    return out;
}
}  // namespace

TEST(DynamicLandmarkMap, BackAlongArcInvertsPropagation)
{
    const motion::Pose2 x0{1, 2, 0.3};
    const motion::VelocityControl u{3, 0.1, 1};
    const auto x1 = motion::VelocityModel::propagate(x0, {u.v, u.w, 0}, 0.6);
    const auto b = DynamicLandmarkMap::backAlongArc(x1, u, 0.6);
    EXPECT_NEAR(b.x, x0.x, 1e-9);
    EXPECT_NEAR(b.y, x0.y, 1e-9);
    EXPECT_NEAR(b.yaw, x0.yaw, 1e-9);
}

TEST(DynamicLandmarkMap, IniStrict)
{
    auto ini = config::IniReader::fromText("[sonar_landmarks]\ngate_m = 5\nalong_std_m = 0.5\n", "t.ini");
    LandmarkConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(c.gate_m, 5);
    EXPECT_EQ(c.along_std_m, 0.5);
    auto bad = config::IniReader::fromText("[sonar_landmarks]\nratio = 1.5\n", "t.ini");
    EXPECT_ANY_THROW({
        LandmarkConfig c2;
        c2.fromIni(bad);
        bad.checkUnknown();
    });
    auto zero = config::IniReader::fromText("[sonar_landmarks]\nalong_std_m = 0\n", "t.ini");
    EXPECT_ANY_THROW(LandmarkConfig().fromIni(zero));
}

TEST(DynamicLandmarkMap, GeometryConsistentWithAnAccurateDvl)
{
    // With an almost perfect DVL the landmark measurements must not pull the
    // estimate away: keypoint geometry (row time, back-propagated arc, signed
    // ground range) is consistent with the renderer's.
    for (const uint64_t seed : {1, 2})
    {
        const auto r = circleRun(seed, 200, 1.0, 0.001, 1e-5);
        std::printf("seed %d: rmse %.2f m (dead reckoning %.2f m), %zu of %zu keypoints matched\n", int(seed), r.rmse,
                    r.rmse_dr, r.matched, r.keypoints);
        EXPECT_LT(r.rmse, 2.5);
        EXPECT_GT(r.matched, 10u);
    }
}

// The targets on the full 400-step mission (RMSE <= 0.3 x dead
// reckoning, adaptive better than static after the DVL change) are checked end
// to end on ini/sonar_circle.ini: tests/sonar_e2e_test.cpp,
// SonarApps.ExperimentOnTheCircleMeetsTheTargets.

namespace
{
/// A short survey from the line plan ([controls] profile = survey), the
/// filter with the true DVL noise on the sonar landmarks alone.
SidePairs surveyPairs(int lines, int passes, double max_look_angle_deg, size_t* matched)
{
    sim::SurveyPlan plan;
    plan.lines = lines, plan.passes = passes, plan.line_length_m = 60, plan.spacing_m = 30.6;
    sim::SimConfig s;
    const auto r = test::surveyMission(plan, 3, 0.1, 0.01, &s);
    const auto fc = test::startAtTheTruth(r, 100);
    filter::ParticleFilter<motion::VelocityModel> pf(fc, r.true_params[0], 3);
    pf.initialize();
    LandmarkConfig lc;
    lc.max_look_angle_deg = max_look_angle_deg;
    DynamicLandmarkMap lm(lc, std::make_shared<FeatureCache>(ProcessingParams{}));
    const auto u = data::velocityControls(r.dataset);
    for (int k = 1; k <= s.steps; ++k)
    {
        lm.setObservation(r.dataset.steps[k - 1].t, u[k - 1], r.dataset.steps[k - 1].other);
        pf.step(u[k - 1], {&lm});
    }
    *matched = lm.matched();
    return lm.pairs();
}
}  // namespace

TEST(DynamicLandmarkMap, NeighbouringLinesAreOppositeSidesAndARepeatPassIsTheSameSide)
{
    // Two neighbouring lines flown in opposite directions share their overlap
    // only from opposite sides: no same-side pair, nothing associated.
    size_t matched = 0;
    const SidePairs lawn = surveyPairs(2, 1, 60, &matched);
    EXPECT_GT(lawn.opposite_side, 20u);
    EXPECT_LT(lawn.same_side * 10, lawn.opposite_side) << lawn.same_side << " same-side pairs";
    const size_t matched_lawn = matched;
    // Without the side gate the same pairs are compared (and some associated).
    const SidePairs any = surveyPairs(2, 1, 180, &matched);
    EXPECT_GT(any.opposite_side, 20u);
    EXPECT_GE(matched, matched_lawn);
    // One line flown twice in the same direction: the second pass sees the
    // first one's landmarks from the same side (the turn back between the
    // passes sees some of them from the other side).
    const SidePairs rep = surveyPairs(1, 2, 60, &matched);
    EXPECT_GT(rep.same_side, 20u) << rep.opposite_side << " opposite-side pairs";
    std::printf("pairs (same, opposite): lawnmower %zu %zu, any side %zu %zu, repeat %zu %zu (matched %zu, %zu)\n",
                lawn.same_side, lawn.opposite_side, any.same_side, any.opposite_side, rep.same_side,
                rep.opposite_side, matched_lawn, matched);
}
