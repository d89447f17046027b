#include "amm/sonar/RevisitMotion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"
#include "CircleMission.h"

using namespace amm;
using namespace amm::sonar;

namespace
{
struct Mission
{
    data::Dataset ds;
    std::vector<io::TimedPose2> truth;
};

// The thesis circle (v = 3, w = 0.1: a revolution every ~63 steps) with a
// quiet vehicle and a DVL of σ_V = 0.1 m/s, σ_W = 0.01 rad/s (CircleMission.h).
// Built once per seed and shared.
const Mission& circle(uint64_t seed)
{
    static std::map<uint64_t, Mission> cache;
    auto it = cache.find(seed);
    if (it != cache.end()) return it->second;
    const auto r = test::circleMission(seed, 200, 0.1, 0.01);
    Mission m;
    m.ds = r.dataset;
    for (size_t k = 0; k < r.truth.size(); ++k)
    {
        const double t = k == 0 ? m.ds.steps[0].t - std::get<motion::VelocityControl>(m.ds.steps[0].u).dt
                                : m.ds.steps[k - 1].t;
        m.truth.push_back({t, r.truth[k].x, r.truth[k].y, r.truth[k].yaw});
    }
    return cache.emplace(seed, std::move(m)).first->second;
}

const RevisitResult& circleResult()
{
    static const RevisitResult r = estimateRevisits(circle(1).ds, circle(1).truth, RevisitConfig{}, ProcessingParams{});
    return r;
}
}  // namespace

TEST(RevisitMotion, IniStrict)
{
    auto ini = config::IniReader::fromText(
        "[sonar_revisit]\nwindow_blocks = 7\nmax_distance_m = 12\nopposite_headings = false\nmin_inliers = 8\n", "t.ini");
    RevisitConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(c.window_blocks, 7);
    EXPECT_EQ(c.max_distance_m, 12);
    EXPECT_FALSE(c.opposite_headings);
    EXPECT_EQ(c.match.min_inliers, 8);
    EXPECT_EQ(c.match.ratio, 0.8);
    auto typo = config::IniReader::fromText("[sonar_revisit]\nwindow_block = 5\n", "t.ini");
    EXPECT_THROW(
        {
            RevisitConfig c2;
            c2.fromIni(typo);
            typo.checkUnknown();
        },
        std::exception);
    auto zero = config::IniReader::fromText("[sonar_revisit]\nwindow_blocks = 0\n", "t.ini");
    EXPECT_THROW(RevisitConfig().fromIni(zero), std::exception);
    auto junk = config::IniReader::fromText("[sonar_revisit]\nmax_distance_m = 3x\n", "t.ini");
    EXPECT_THROW(RevisitConfig().fromIni(junk), std::exception);
}

TEST(RevisitMotion, KeypointsArePlacedOnTheDvlArc)
{
    // Constant turn: the keypoint at ping time t_p lies at x̂(t_p) ⊕ (0, y) in
    // the world, whatever the reference; port (y > 0) is to the left.
    std::vector<data::Step> steps(10);
    std::vector<motion::VelocityControl> u;
    for (size_t k = 0; k < steps.size(); ++k)
    {
        steps[k].t = double(k + 1);
        u.push_back({3.0, 0.1, 1.0});
        steps[k].u = u.back();
    }
    const auto dr = motion::VelocityModel::deadReckoning({0, 0, 0}, u);
    const motion::Pose2 ref = dr[4];  // x̂_4, at t = 4 s
    for (const double tp : {1.5, 4.0, 6.25, 9.0})
        for (const double y : {-12.0, 7.0})
        {
            double qx, qy, wx, wy, ex, ey;
            placeKeypoint(steps, dr, ref, tp, y, qx, qy);
            composePoint(ref, qx, qy, wx, wy);
            const auto p = motion::VelocityModel::propagate({0, 0, 0}, motion::Velocities{3.0, 0.1, 0}, tp);
            composePoint(p, 0, y, ex, ey);
            EXPECT_NEAR(wx, ex, 1e-9) << tp << " " << y;
            EXPECT_NEAR(wy, ey, 1e-9) << tp << " " << y;
        }
    double qx, qy;
    placeKeypoint(steps, dr, ref, 4.0, 4.0, qx, qy);  // at the reference ping itself
    EXPECT_NEAR(qx, 0, 1e-12);
    EXPECT_NEAR(qy, 4.0, 1e-12);
    // 2.5 s after the reference the arc has moved ~7.5 m ahead and turned
    // left: a straight-track placement would be off by ~|y|·0.25 rad.
    placeKeypoint(steps, dr, ref, 6.5, -10.0, qx, qy);
    EXPECT_GT(qx, 7.5 + 2.0);
}

TEST(RevisitMotion, SonarBeatsTheDvlOnTheCircle)
{
    const auto& r = circleResult();
    const auto st = summarize(r);
    std::printf("circle 200 steps, seed 1: %zu windows, %zu pairs, %zu fitted; displacement error median/p90: "
                "sonar %.3f/%.3f m, DVL %.3f/%.3f m (ratio %.3f); heading |error| median sonar %.2f deg, DVL %.2f "
                "deg\n",
                r.windows.size(), st.pairs, st.fitted, st.sonar_median_m, st.sonar_p90_m, st.dvl_median_m,
                st.dvl_p90_m, st.ratio_median, st.sonar_heading_median_deg, st.dvl_heading_median_deg);
    EXPECT_GE(st.fitted, 10u);
    EXPECT_LT(st.sonar_median_m, 0.3 * st.dvl_median_m);
}

TEST(RevisitMotion, FlippedSideBreaksTheFit)
{
    // y with the wrong sign mirrors every window about its track: the same
    // seabed no longer fits one rigid motion (or fits a wrong one).
    const auto& m = circle(1);
    const auto good = summarize(circleResult());
    const auto bad = summarize(estimateRevisits(m.ds, m.truth, RevisitConfig{}, ProcessingParams{}, -1.0));
    std::printf("y flipped: %zu of %zu pairs fitted (correct sign: %zu), sonar median error %.3f m (correct %.3f m)\n",
                bad.fitted, bad.pairs, good.fitted, bad.sonar_median_m, good.sonar_median_m);
    EXPECT_TRUE(bad.fitted < good.fitted / 2 || !(bad.sonar_median_m < 3 * good.sonar_median_m));
}

TEST(RevisitMotion, BadInput)
{
    const auto& m = circle(1);
    // Odometry instead of the DVL's velocity.
    data::Dataset odo = m.ds;
    odo.steps[3].u = motion::OdometryControl{0.1, 0.0, 0.0, 1.0};
    try
    {
        estimateRevisits(odo, m.truth, RevisitConfig{}, ProcessingParams{});
        ADD_FAILURE() << "no error";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("step 4 has no velocity action"), std::string::npos) << e.what();
    }
    // A truth that does not fit the steps.
    auto shortTruth = m.truth;
    shortTruth.pop_back();
    EXPECT_THROW(estimateRevisits(m.ds, shortTruth, RevisitConfig{}, ProcessingParams{}), InputError);
    // No block at all.
    data::Dataset blind = m.ds;
    for (auto& s : blind.steps) s.other.clear();
    EXPECT_THROW(estimateRevisits(blind, m.truth, RevisitConfig{}, ProcessingParams{}), InputError);
    // Too short to come back: no pair, counted, no crash.
    data::Dataset shortRun = m.ds;
    shortRun.steps.resize(40);
    std::vector<io::TimedPose2> t40(m.truth.begin(), m.truth.begin() + 41);
    const auto r = estimateRevisits(shortRun, t40, RevisitConfig{}, ProcessingParams{});
    EXPECT_TRUE(r.pairs.empty());
    EXPECT_EQ(r.warnings.at("no_candidate_pairs"), 1u);
    EXPECT_TRUE(std::isnan(summarize(r).sonar_median_m));
    // A step without its block: the windows containing it are skipped, counted.
    data::Dataset holes = shortRun;
    holes.steps[7].other.clear();
    RevisitConfig any;  // every pair of windows is a candidate
    any.min_time_gap_s = 0, any.max_distance_m = 1e6, any.max_heading_difference_deg = 90;
    const auto h = estimateRevisits(holes, t40, any, ProcessingParams{});
    EXPECT_EQ(h.warnings.at("step_without_block"), 1u);
    EXPECT_FALSE(h.windows[1].ok);  // steps 6..10
    EXPECT_TRUE(h.windows[0].ok);
    EXPECT_EQ(h.pairs.size(), 28u);
}
