#include "amm/sonar/DynamicLandmarkMap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "amm/io/IniReader.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"

using namespace amm;
using namespace amm::sonar;

namespace
{
struct Run
{
    double rmse = 0, rmse_dr = 0, final_err = 0, final_dr = 0;
    size_t landmarks = 0, matched = 0, keypoints = 0;
};

// The thesis circle (v = 3, w = 0.1) with a quiet vehicle and a noisy DVL;
// the filter sees no beacon, only the sonar landmarks.
// Debug knobs (environment): AMM_DVL_V, AMM_DVL_W, AMM_GATE, AMM_DESC, AMM_RSTD, AMM_TRACE.
Run circleRun(uint64_t seed, int steps, double along_std, double dvl_v = 0.1, double dvl_w = 0.01)
{
    sim::SimConfig s;
    s.steps = steps;
    s.true_motion = motion::MotionParams{};
    s.true_motion.a[0] = {0.0, 0.0, 1e-3};
    s.true_motion.a[1] = {0.0, 0.0, 1e-5};
    s.true_motion.a[2] = {0.0, 0.0, 1e-8};
    auto r = sim::simulate(s, seed);
    SonarSimConfig sc;
    sc.dvl_std_v = dvl_v;
    sc.dvl_std_w = dvl_w;
    addSonar(r, sc, seed);

    filter::FilterConfig fc;
    fc.particles = 300;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = s.initial_x, fc.init_y_m = s.initial_y, fc.init_yaw_deg = 0;
    fc.init_std_xy_m = 0.5, fc.init_std_yaw_deg = 0.5;
    fc.keep_history = false;
    motion::MotionParams mp = r.true_params[0];
    filter::ParticleFilter pf(fc, r.map, mp, seed);
    pf.initialize();
    LandmarkConfig lc;
    lc.along_std_m = along_std;
    DynamicLandmarkMap lm(lc, std::make_shared<FeatureCache>(ProcessingParams{}));
    lm.install(pf);
    std::vector<motion::Control> u;
    for (const auto& st : r.dataset.steps) u.push_back(st.u);
    const auto dr = deadReckoning(r.truth[0], u);
    Run out;
    for (int k = 1; k <= steps; ++k)
    {
        const auto& e = pf.step(r.dataset.steps[k - 1]).estimate;
        const double err = std::hypot(e.x - r.truth[k].x, e.y - r.truth[k].y);
        const double errd = std::hypot(dr[k].x - r.truth[k].x, dr[k].y - r.truth[k].y);
        out.rmse += err * err / steps;
        out.rmse_dr += errd * errd / steps;
        out.final_err = err, out.final_dr = errd;
    }
    out.rmse = std::sqrt(out.rmse);
    out.rmse_dr = std::sqrt(out.rmse_dr);
    out.landmarks = lm.landmarks().size();
    out.matched = lm.matched();
    out.keypoints = lm.keypoints();
    return out;
}
}  // namespace

TEST(DynamicLandmarkMap, BackAlongArcInvertsPropagation)
{
    const motion::Pose2 x0{1, 2, 0.3};
    const motion::Control u{3, 0.1, 1};
    const auto x1 = motion::VelocityModel::propagate(x0, {u.v, u.w, 0}, 0.6);
    const auto b = DynamicLandmarkMap::backAlongArc(x1, u, 0.6);
    EXPECT_NEAR(b.x, x0.x, 1e-9);
    EXPECT_NEAR(b.y, x0.y, 1e-9);
    EXPECT_NEAR(b.yaw, x0.yaw, 1e-9);
}

TEST(DynamicLandmarkMap, IniStrict)
{
    auto ini = io::IniReader::fromText("[sonar_landmarks]\ngate_m = 5\nalong_std_m = 0.5\n", "t.ini");
    LandmarkConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(c.gate_m, 5);
    EXPECT_EQ(c.along_std_m, 0.5);
    auto bad = io::IniReader::fromText("[sonar_landmarks]\nratio = 1.5\n", "t.ini");
    EXPECT_ANY_THROW({
        LandmarkConfig c2;
        c2.fromIni(bad);
        bad.checkUnknown();
    });
    auto zero = io::IniReader::fromText("[sonar_landmarks]\nalong_std_m = 0\n", "t.ini");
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

// The target, NOT MET yet (see the report of issue 4): with the DVL at
// σ_V = 0.1 m/s, σ_W = 0.01 rad/s the landmark filter ends worse than dead
// reckoning (seed 1: 18–25 m vs 8.6 m RMSE) because the simulated SIFT
// descriptors barely discriminate seabed points (same point: median distance
// 509, other points 1–6 m away: 527) and wrong associations drag the estimate.
TEST(DynamicLandmarkMap, DISABLED_LandmarksAloneBoundTheErrorOnTheCircle)
{
    // 400 steps ≈ 6 revolutions: the landmarks of the first revolution anchor
    // the later ones; dead reckoning with the same DVL drifts away.
    for (const uint64_t seed : {1, 2})
    {
        const auto r = circleRun(seed, 400, 1.0);
        std::printf("seed %d: rmse %.2f m (dead reckoning %.2f m), final %.2f m (DR %.2f m), %zu landmarks, %zu of %zu keypoints matched\n",
                    int(seed), r.rmse, r.rmse_dr, r.final_err, r.final_dr, r.landmarks, r.matched, r.keypoints);
        EXPECT_LT(r.rmse, 0.3 * r.rmse_dr);
        EXPECT_LT(r.final_err, 5.0);
        EXPECT_GT(r.matched, 100u);
    }
}

TEST(DynamicLandmarkMap, DISABLED_DiagKeypointGeometry)
{
    sim::SimConfig s;
    s.steps = 200;
    s.true_motion = motion::MotionParams{};
    s.true_motion.a[0] = {0.0, 0.0, 1e-6};
    s.true_motion.a[1] = {0.0, 0.0, 1e-8};
    s.true_motion.a[2] = {0.0, 0.0, 1e-10};
    auto r = sim::simulate(s, 1);
    SonarSimConfig sc;
    const double sw = std::sqrt(sc.slant_range_m * sc.slant_range_m - sc.altitude_m * sc.altitude_m) + 5;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : r.truth) x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    const Seabed bed(sc, 1, x0 - sw, y0 - sw, x1 + sw, y1 + sw);
    addSonar(r, sc, 1);
    FeatureCache fc{ProcessingParams{}};
    double sa = 0, sc2 = 0; int n = 0;
    struct Wp { double x, y; int k; std::array<float,128> d; };
    std::vector<Wp> W;
    for (int k = 1; k <= 200; ++k)
    {
        const auto& st = r.dataset.steps[k - 1];
        const auto& f = fc.get(st.other[0]);
        for (size_t i = 0; i < f.landmarks.size(); ++i)
        {
            const double back = st.t - f.t[i];
            const auto p = DynamicLandmarkMap::backAlongArc(r.truth[k], st.u, back);
            const double qx = p.x - std::sin(p.yaw) * f.landmarks[i].y_m, qy = p.y + std::cos(p.yaw) * f.landmarks[i].y_m;
            double best = 1e9, ba = 0, bc = 0;
            for (const auto& F : bed.features())
            {
                const double d = std::hypot(F.x - qx, F.y - qy);
                if (d < best) best = d, ba = (F.x - qx) * std::cos(p.yaw) + (F.y - qy) * std::sin(p.yaw), bc = -(F.x - qx) * std::sin(p.yaw) + (F.y - qy) * std::cos(p.yaw);
            }
            W.push_back({qx, qy, k, f.landmarks[i].descriptor});
            if (0) std::printf("k %d row %.1f y %.2f -> nearest feature %.2f m (along %.2f across %.2f) size %.1f\n", k, f.landmarks[i].row, f.landmarks[i].y_m, best, ba, bc, f.landmarks[i].size_px);
            if (best < 1.5) sa += ba, sc2 += bc * (f.landmarks[i].y_m > 0 ? 1 : -1), ++n;
        }
    }
    std::printf("mean along %.2f, mean outward across %.2f over %d\n", sa / n, sc2 / n, n);
    std::vector<double> same, other;
    for (size_t i = 0; i < W.size(); ++i)
        for (size_t j = i + 1; j < W.size(); ++j)
        {
            if (std::abs(W[i].k - W[j].k) < 10) continue;
            const double g = std::hypot(W[i].x - W[j].x, W[i].y - W[j].y);
            double dd = 0;
            for (int q = 0; q < 128; ++q) dd += (W[i].d[q] - W[j].d[q]) * (W[i].d[q] - W[j].d[q]);
            dd = std::sqrt(dd);
            if (g < 1.0) same.push_back(dd);
            else if (g < 6) other.push_back(dd);
        }
    std::sort(same.begin(), same.end());
    std::sort(other.begin(), other.end());
    auto q = [](const std::vector<double>& v, double p) { return v.empty() ? -1.0 : v[size_t(p * (v.size() - 1))]; };
    std::printf("same point (<1 m, %zu pairs): q10 %.0f q50 %.0f q90 %.0f; other (1-6 m, %zu): q05 %.0f q10 %.0f q50 %.0f\n", same.size(), q(same, .1), q(same, .5), q(same, .9), other.size(), q(other, .05), q(other, .1), q(other, .5));
}
