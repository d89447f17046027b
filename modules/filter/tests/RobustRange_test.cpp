// The robust range likelihood ([filter] range_outlier_probability) and the
// filter's odometry-model propagation.
#include <gtest/gtest.h>

#include <cmath>

#include "amm/filter/ParticleFilter.h"
#include "amm/config/InputError.h"

using namespace amm;

namespace
{
io::BeaconMap fourBeacons()
{
    io::BeaconMap m;
    for (auto [x, y] : {std::pair{0.0, 0.0}, {10.0, 0.0}, {0.0, 10.0}, {10.0, 10.0}})
        m.beacons.push_back({static_cast<int>(m.beacons.size()), x, y, 0.0});
    return m;
}

filter::FilterConfig config(double eps)
{
    filter::FilterConfig fc;
    fc.particles = 2000;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = 5;
    fc.init_y_m = 4;
    fc.init_std_xy_m = 0.3;
    fc.range_std_m = 0.1;
    fc.resample_beta = 1e-9;  // never resample: compare the weights of one step
    fc.range_outlier_probability = eps;
    fc.range_outlier_span_m = 20;
    return fc;
}

data::Step still(const std::vector<double>& ranges)
{
    data::Step s;
    s.motion_kind = data::Step::Motion::Odometry;
    s.u = motion::OdometryModel::control(0, 0, 0);
    for (size_t i = 0; i < ranges.size(); ++i) s.ranges.push_back({static_cast<int>(i), ranges[i]});
    return s;
}

std::vector<double> trueRanges(double x, double y)
{
    std::vector<double> r;
    for (const auto& b : fourBeacons().beacons) r.push_back(std::hypot(x - b.x, y - b.y));
    return r;
}
}  // namespace

TEST(RobustRange, OneNonLineOfSightRangeNoLongerCollapsesTheWeights)
{
    auto bad = trueRanges(5, 4);
    bad[0] -= 3.0;  // 30 σ short, as UWB beacon 1 of MRPT's uwb dataset often is
    motion::MotionParams p = motion::MotionParams::odometryDefaults();
    filter::ParticleFilter gauss(config(0.0), fourBeacons(), p, 1), robust(config(0.15), fourBeacons(), p, 1);
    const auto& g = gauss.step(still(bad));
    const auto& r = robust.step(still(bad));
    // Gaussian: the outlier drags the estimate by about a metre towards beacon 0.
    EXPECT_GT(std::hypot(g.estimate.x - 5, g.estimate.y - 4), 0.5);
    // Robust: the other three ranges decide; the estimate stays near the truth.
    EXPECT_LT(std::hypot(r.estimate.x - 5, r.estimate.y - 4), 0.1);
    EXPECT_GT(r.ess, 5.0 * g.ess);
}

TEST(RobustRange, CleanRangesGiveTheGaussianAnswer)
{
    motion::MotionParams p = motion::MotionParams::odometryDefaults();
    filter::ParticleFilter gauss(config(0.0), fourBeacons(), p, 2), robust(config(0.01), fourBeacons(), p, 2);
    const auto good = trueRanges(5.2, 3.9);
    const auto& g = gauss.step(still(good));
    const auto& r = robust.step(still(good));
    EXPECT_NEAR(g.estimate.x, r.estimate.x, 0.01);
    EXPECT_NEAR(g.estimate.y, r.estimate.y, 0.01);
    EXPECT_NEAR(r.estimate.x, 5.2, 0.05);
}

TEST(OdometryFilter, ParticlesFollowTheOdometryInTheirOwnFrame)
{
    filter::FilterConfig fc = config(0.0);
    fc.init_std_xy_m = 1e-6;
    fc.init_yaw_deg = 90;
    fc.init_std_yaw_deg = 1e-6;
    motion::MotionParams p = motion::MotionParams::odometryDefaults();
    filter::ParticleFilter pf(fc, fourBeacons(), p, 3);
    data::Step s;
    s.motion_kind = data::Step::Motion::Odometry;
    s.u = motion::OdometryModel::control(1.0, 0.0, 0.5);  // 1 m forward, heading 90°: +y
    const auto& st = pf.step(s);
    EXPECT_NEAR(st.estimate.x, 5.0, 0.02);
    EXPECT_NEAR(st.estimate.y, 5.0, 0.02);
    EXPECT_NEAR(st.estimate.yaw, M_PI / 2 + 0.5, 0.01);
    // A velocity step into an odometry-model filter is refused, naming the key.
    data::Step v;
    v.u = {1.0, 0.0, 1.0};
    try
    {
        pf.step(v);
        FAIL() << "velocity step accepted by the odometry model";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("model = velocity"), std::string::npos) << e.what();
    }
}
