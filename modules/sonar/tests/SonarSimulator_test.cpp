#include "amm/sonar/SonarSimulator.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/CObservationSideScan.h"
#include "amm/sonar/SonarProcessing.h"

using namespace amm;
using namespace amm::sonar;

namespace
{
SonarSimConfig quiet()
{
    SonarSimConfig c;
    c.speckle_looks = 0;
    c.noise_floor = 0;
    c.sediment_contrast = 0;
    c.feature_density = 0;
    c.noise_line_probability = 0;
    return c;
}

// Pings of a straight pass along +x at y = 0 from x = −2 m to 2 m (0.1 m apart).
std::vector<SideScanPing> pass(const SonarSimConfig& c, const Seabed& bed, uint64_t seed, int n = 41)
{
    PingRenderer r(c, bed, seed);
    std::vector<SideScanPing> p;
    for (int i = 0; i < n; ++i) p.push_back(r.render({-2.0 + 0.1 * i, 0.0, 0.0}, 0.1 * i, 1.0));
    return p;
}

sim::SimResult circle(int steps, uint64_t seed)
{
    sim::SimConfig s;
    s.steps = steps;
    s.true_motion = motion::VelocityNoise{};
    s.true_motion.a[0] = {0.0, 0.0, 1e-4};
    s.true_motion.a[1] = {0.0, 0.0, 1e-6};
    s.true_motion.a[2] = {0.0, 0.0, 1e-8};
    return sim::simulate(s, seed);
}
}  // namespace

TEST(SonarSimConfig, StrictIniRoundTrip)
{
    auto ini = config::IniReader::fromText("[sonar]\npings_per_step = 20\ndvl_std_v = 0.2\ndvl_changes = 100 0.5 0.05\n", "t.ini");
    SonarSimConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    EXPECT_EQ(c.pings_per_step, 20);
    EXPECT_DOUBLE_EQ(c.dvlStd(99).first, 0.2);
    EXPECT_DOUBLE_EQ(c.dvlStd(100).first, 0.5);
    EXPECT_DOUBLE_EQ(c.dvlStd(400).second, 0.05);
    config::IniWriter w;
    c.toIni(w);
    auto ini2 = config::IniReader::fromText(w.str(), "w.ini");
    SonarSimConfig d;
    d.fromIni(ini2);
    ini2.checkUnknown();
    EXPECT_EQ(d.dvl_changes, c.dvl_changes);
    EXPECT_EQ(d.pings_per_step, 20);

    auto bad = config::IniReader::fromText("[sonar]\naltitude_m = 30\n", "b.ini");
    EXPECT_THROW(SonarSimConfig().fromIni(bad), InputError);
    auto typo = config::IniReader::fromText("[sonar]\npings_per_stp = 3\n", "b.ini");
    SonarSimConfig e;
    e.fromIni(typo);
    EXPECT_THROW(typo.checkUnknown(), InputError);
    auto badch = config::IniReader::fromText("[sonar]\ndvl_changes = 100 0.5\n", "b.ini");
    EXPECT_THROW(SonarSimConfig().fromIni(badch), InputError);
}

TEST(SonarSimulator, DeterministicWithSeed)
{
    SonarSimConfig c;
    const Seabed a(c, 7, -30, -30, 30, 30), b(c, 7, -30, -30, 30, 30), d(c, 8, -30, -30, 30, 30);
    EXPECT_GT(a.features().size(), 10u);
    const auto pa = pass(c, a, 7), pb = pass(c, b, 7), pd = pass(c, d, 8);
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t i = 0; i < pa.size(); ++i)
    {
        EXPECT_EQ(pa[i].port, pb[i].port);
        EXPECT_EQ(pa[i].stbd, pb[i].stbd);
    }
    EXPECT_NE(pa[10].port, pd[10].port);

    auto s1 = circle(20, 3), s2 = circle(20, 3);
    addSonar(s1, c, 3);
    addSonar(s2, c, 3);
    for (size_t k = 0; k < 20; ++k)
    {
        const auto& o1 = dynamic_cast<const CObservationSideScan&>(*s1.dataset.steps[k].other.at(0));
        const auto& o2 = dynamic_cast<const CObservationSideScan&>(*s2.dataset.steps[k].other.at(0));
        ASSERT_EQ(o1.pings.size(), 30u);
        EXPECT_EQ(o1.pings[5].port, o2.pings[5].port);
        EXPECT_EQ(std::get<motion::VelocityControl>(s1.dataset.steps[k].u).v,
                  std::get<motion::VelocityControl>(s2.dataset.steps[k].u).v);
    }
}

TEST(SonarSimulator, FeatureAtItsAcrossTrackGroundRange)
{
    // One rock 8 m to port and one 12 m to starboard abeam of x = 0; a flat
    // seabed otherwise, no speckle: the bright near face lies within the rock's
    // radius of its centre, the shadow behind it, at the right ground range
    // after SonarProcessing's slant→ground conversion.
    SonarSimConfig c = quiet();
    Seabed bed(c, 1, -20, -30, 20, 30);
    SeabedFeature f;
    f.x = 0, f.y = 8, f.a = f.b = 0.6, f.height = 0.4, f.gain = 5;
    bed.addFeature(f);
    f.y = -12;
    bed.addFeature(f);
    const auto pings = pass(c, bed, 1);
    ProcessingParams pp;
    pp.median_kernel_pings = 1;
    const auto b = processBlock(pings, 0, pings.size(), pp);
    ASSERT_TRUE(b.ok) << b.skip_reason;
    const int row = 20;  // x = 0
    const auto& g = b.ground;
    for (const double y : {8.0, -12.0})
    {
        // Brightest column on that side.
        int best = -1;
        float bv = -1;
        for (int col = 0; col < g.cols; ++col)
        {
            const double yc = acrossTrack(col, g.port_cols, g.resolution_m);
            if ((yc > 0) != (y > 0)) continue;
            if (g.at(row, col) > bv) bv = g.at(row, col), best = col;
        }
        const double yb = acrossTrack(best, g.port_cols, g.resolution_m);
        EXPECT_LE(std::abs(yb), std::abs(y) + 0.1) << "bright face at " << yb;
        EXPECT_GE(std::abs(yb), std::abs(y) - 0.6 - 0.1) << "bright face at " << yb;
        // Shadow just behind the rock: dark cells (< 5 % of the flat seabed)
        // right behind its far edge, as long as the ray over the rock predicts:
        // the ray from the sensor tangent to the cap reaches the seabed about
        // |y|·H/(h − H) behind the top (here 0.70 m at 8 m, 1.04 m at 12 m).
        const double H = 0.4;
        double flat = 0;
        int nf = 0, dark = 0, darkOutside = 0;
        for (int col = 0; col < g.cols; ++col)
        {
            const double yc = acrossTrack(col, g.port_cols, g.resolution_m);
            if ((yc > 0) != (y > 0)) continue;
            const double d = std::abs(yc) - std::abs(y);
            if (d > 3 && d < 4) flat += g.at(row, col), ++nf;
        }
        for (int col = 0; col < g.cols; ++col)
        {
            const double yc = acrossTrack(col, g.port_cols, g.resolution_m);
            if ((yc > 0) != (y > 0) || std::abs(yc) < 6) continue;
            if (g.at(row, col) < 0.05 * flat / nf)
            {
                const double d = std::abs(yc) - std::abs(y);
                if (d > 0.2 && d < std::abs(y) * H / (c.altitude_m - H) + 0.2) ++dark;
                else ++darkOutside;
            }
        }
        EXPECT_GE(dark, 3) << "no shadow behind the rock at " << y;
        EXPECT_EQ(darkOutside, 0);
        EXPECT_GT(bv, 2 * flat / nf);
    }
    // Same rows without the rock: the rendered seabed has no bright spot.
    const Seabed flatBed(c, 1, -20, -30, 20, 30);
    const auto p2 = pass(c, flatBed, 1);
    const auto b2 = processBlock(p2, 0, p2.size(), pp);  // skipped (no contrast), ground image kept
    ASSERT_EQ(b2.ground.cols, g.cols);
    const auto [mn, mx] = std::minmax_element(b2.ground.data.begin() + size_t(row) * g.cols,
                                              b2.ground.data.begin() + size_t(row + 1) * g.cols);
    EXPECT_LT(*mx, 2.1 * c.intensity_scale);  // sin² fall-off only, ≤ 2 at nadir
    (void)mn;
}

TEST(SonarSimulator, MedianFilterRemovesNoiseLines)
{
    SonarSimConfig c;
    c.noise_line_probability = 0;
    const Seabed bed(c, 5, -20, -30, 20, 30);
    auto pings = pass(c, bed, 5);
    // Inject two isolated noise lines the way the renderer draws them.
    SonarSimConfig nl = c;
    nl.noise_line_probability = 1;
    PingRenderer bright(nl, bed, 9);
    for (const int i : {10, 27})
    {
        pings[i] = bright.render({-2.0 + 0.1 * i, 0.0, 0.0}, 0.1 * i, 1.0);
    }
    EXPECT_EQ(bright.noiseLines(), 2u);
    auto rowMeans = [](const GroundImage& g) {
        std::vector<double> m(g.rows, 0);
        for (int r = 0; r < g.rows; ++r)
            for (int col = 0; col < g.cols; ++col) m[r] += g.at(r, col) / g.cols;
        return m;
    };
    ProcessingParams off, on;
    off.median_kernel_pings = 1;
    on.median_kernel_pings = 3;
    const auto m1 = rowMeans(processBlock(pings, 0, pings.size(), off).ground);
    const auto m3 = rowMeans(processBlock(pings, 0, pings.size(), on).ground);
    std::vector<double> s1 = m1;
    std::nth_element(s1.begin(), s1.begin() + s1.size() / 2, s1.end());
    const double med = s1[s1.size() / 2];
    EXPECT_GT(m1[10], 3 * med);
    EXPECT_GT(m1[27], 3 * med);
    // After the filter no row is brighter than the brightest row of the clean
    // seabed (a bright feature can put that above the median row: seed 5 of
    // the simulator's stream has one at 1.31 x the median).
    double clean_max = 0;
    for (size_t r = 0; r < m1.size(); ++r)
        if (r != 10 && r != 27) clean_max = std::max(clean_max, m1[r]);
    std::printf("median row %.1f, brightest clean row %.1f, brightest filtered row %.1f\n", med, clean_max,
                *std::max_element(m3.begin(), m3.end()));
    EXPECT_LT(*std::max_element(m3.begin(), m3.end()), 1.05 * clean_max);
    EXPECT_LT(m3[10], 1.3 * med);
    EXPECT_LT(m3[27], 1.3 * med);

    // The renderer's own rate.
    SonarSimConfig r = c;
    r.noise_line_probability = 0.05;
    r.samples_per_side = 32;
    PingRenderer pr(r, bed, 11);
    for (int i = 0; i < 4000; ++i) pr.render({0, 0, 0}, i, 1);
    EXPECT_NEAR(pr.noiseLines() / 4000.0, 0.05, 0.012);
}

TEST(SonarSimulator, DvlNoiseAsConfiguredAndBlocksOnThePath)
{
    SonarSimConfig c;
    c.pings_per_step = 8;
    c.samples_per_side = 64;
    c.dvl_std_v = 0.1;
    c.dvl_std_w = 0.01;
    c.dvl_changes = {201, 0.4, 0.03};
    auto s = circle(400, 2);
    const auto V = s.true_velocities;
    const auto st = addSonar(s, c, 2);
    EXPECT_EQ(st.blocks, 400u);
    double e[2][2] = {{0, 0}, {0, 0}};
    for (size_t k = 0; k < 400; ++k)
    {
        const auto& step = s.dataset.steps[k];
        EXPECT_TRUE(step.ranges.empty());
        const int h = k >= 200;
        const auto& u = std::get<motion::VelocityControl>(step.u);
        e[h][0] += std::pow(u.v - V[k].V, 2) / 200;
        e[h][1] += std::pow(u.w - V[k].W, 2) / 200;
        // Oracle parameters = the DVL noise.
        EXPECT_DOUBLE_EQ(s.true_params[k].a[0][2], h ? 0.16 : 0.01);
        const auto& o = dynamic_cast<const CObservationSideScan&>(*step.other.at(0));
        ASSERT_EQ(o.pings.size(), 8u);
        EXPECT_NEAR(mrpt::Clock::toDouble(o.pings.back().timestamp), step.t, 1e-6);
        EXPECT_NEAR(o.pings.back().heading_rad, motion::wrapToPi(M_PI / 2 - s.truth[k + 1].yaw), 1e-3);
    }
    EXPECT_NEAR(std::sqrt(e[0][0]), 0.1, 0.015);
    EXPECT_NEAR(std::sqrt(e[0][1]), 0.01, 0.0015);
    EXPECT_NEAR(std::sqrt(e[1][0]), 0.4, 0.06);
    EXPECT_NEAR(std::sqrt(e[1][1]), 0.03, 0.0045);

    // Dead reckoning with the true velocities reproduces the truth.
    std::vector<motion::VelocityControl> u;
    for (const auto& v : V) u.push_back({v.V, v.W, 1.0});
    const auto dr = motion::VelocityModel::deadReckoning(s.truth[0], u);
    EXPECT_NEAR(dr[400].x, s.truth[400].x, 0.5);  // Γ (a_G1 = 1e-8) ignored
}

TEST(SonarSimulator, SimulatedBlocksGiveCappedSiftLandmarks)
{
    SonarSimConfig c;
    auto s = circle(30, 4);
    addSonar(s, c, 4);
    ProcessingParams pp;
    size_t withKp = 0;
    for (const auto& step : s.dataset.steps)
    {
        const auto& o = dynamic_cast<const CObservationSideScan&>(*step.other.at(0));
        const auto b = processBlock(o.pings, 0, o.pings.size(), pp);
        ASSERT_TRUE(b.ok) << b.skip_reason;
        EXPECT_LE(b.landmarks.size(), 4u);
        withKp += !b.landmarks.empty();
    }
    EXPECT_GE(withKp, 20u);
}
