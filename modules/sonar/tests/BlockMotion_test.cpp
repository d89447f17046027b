#include "amm/sonar/BlockMotion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using amm::sonar::SeabedLandmark;

namespace
{
/// Random landmarks with random unit descriptors; `moved` are the same seabed
/// points seen from a frame B whose origin is at (dx, dy) in A, rotated by dpsi.
std::vector<SeabedLandmark> randomLandmarks(int n, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-10, 10);
    std::uniform_real_distribution<float> d(0, 1);
    std::vector<SeabedLandmark> v(n);
    for (auto& L : v)
    {
        L.x_m = u(rng);
        L.y_m = u(rng);
        for (auto& x : L.descriptor) x = d(rng);
    }
    return v;
}
std::vector<SeabedLandmark> seenFrom(const std::vector<SeabedLandmark>& a, double dx, double dy, double dpsi)
{
    // p_A = R p_B + t  ⇒  p_B = Rᵀ (p_A − t)
    std::vector<SeabedLandmark> b = a;
    const double c = std::cos(dpsi), s = std::sin(dpsi);
    for (auto& L : b)
    {
        const double ux = L.x_m - dx, uy = L.y_m - dy;
        L.x_m = c * ux + s * uy;
        L.y_m = -s * ux + c * uy;
    }
    return b;
}
}  // namespace

TEST(FitRigid2D, RecoversKnownMotion)
{
    std::vector<std::pair<double, double>> pa, pb;
    const double dx = 1.5, dy = -0.7, psi = 0.2;
    for (auto [x, y] : {std::pair{0.0, 0.0}, {3.0, 1.0}, {-2.0, 4.0}})
    {
        pb.emplace_back(x, y);
        pa.emplace_back(std::cos(psi) * x - std::sin(psi) * y + dx, std::sin(psi) * x + std::cos(psi) * y + dy);
    }
    double ex, ey, ep;
    amm::sonar::fitRigid2D(pa, pb, ex, ey, ep);
    EXPECT_NEAR(ex, dx, 1e-12);
    EXPECT_NEAR(ey, dy, 1e-12);
    EXPECT_NEAR(ep, psi, 1e-12);
}

TEST(BlockMotion, RecoversMotionWithOutlier)
{
    const auto a = randomLandmarks(8, 1);
    auto b = seenFrom(a, 2.0, -0.5, 0.1);
    // Landmark 3 of B has the descriptor of 3 but is somewhere else: an outlier.
    b[3].x_m += 5.0;
    // Shuffle B so that indices do not pair up trivially.
    std::swap(b[0], b[5]);
    amm::sonar::MatchParams p;
    const auto m = amm::sonar::estimateBlockMotion(a, b, p);
    ASSERT_TRUE(m.ok) << m.why;
    EXPECT_EQ(m.matches.size(), 8u);
    EXPECT_EQ(m.inliers, 7u);
    EXPECT_NEAR(m.dx_m, 2.0, 1e-5);
    EXPECT_NEAR(m.dy_m, -0.5, 1e-5);
    EXPECT_NEAR(m.dheading_rad, 0.1, 1e-5);
    for (const auto& mm : m.matches)
    {
        const int bi = mm.b;
        const int expectA = bi == 0 ? 5 : (bi == 5 ? 0 : bi);
        EXPECT_EQ(mm.a, expectA);
        EXPECT_EQ(mm.inlier, expectA != 3);
    }
}

TEST(BlockMotion, RatioTestRejectsAmbiguousMatch)
{
    auto a = randomLandmarks(3, 2);
    a[1].descriptor = a[0].descriptor;  // two identical candidates
    auto b = seenFrom(a, 1, 0, 0);
    const auto m = amm::sonar::matchLandmarks(a, b, 0.8);
    for (const auto& mm : m) EXPECT_EQ(mm.a, 2);  // only the unambiguous one survives
    EXPECT_EQ(m.size(), 1u);
}

TEST(BlockMotion, TooFewMatches)
{
    const auto a = randomLandmarks(1, 3);
    const auto m = amm::sonar::estimateBlockMotion(a, a, {});
    EXPECT_FALSE(m.ok);
    EXPECT_NE(m.why.find("1 matches, fewer than min_inliers = 3"), std::string::npos) << m.why;
    EXPECT_FALSE(amm::sonar::estimateBlockMotion({}, a, {}).ok);
}
