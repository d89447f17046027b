// The range and range-bearing sensor models: the robust range likelihood
// ([sensors] range_outlier_probability), the outlier gate, unknown IDs, and a
// filter step weighted by them.
#include "amm/sensors/RangeSensors.h"

#include <gtest/gtest.h>

#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/core/Log.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/motion/OdometryModel.h"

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

filter::FilterConfig filterConfig()
{
    filter::FilterConfig fc;
    fc.particles = 2000;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = 5;
    fc.init_y_m = 4;
    fc.init_std_xy_m = 0.3;
    fc.resample_beta = 1e-9;  // never resample: compare the weights of one step
    return fc;
}

sensors::RangeSensorConfig rangeConfig(double eps)
{
    sensors::RangeSensorConfig rc;
    rc.range_std_m = 0.1;
    rc.range_outlier_probability = eps;
    rc.range_outlier_span_m = 20;
    return rc;
}

std::vector<data::RangeMeasurement> ranges(const std::vector<double>& r)
{
    std::vector<data::RangeMeasurement> m;
    for (size_t i = 0; i < r.size(); ++i) m.push_back({static_cast<int>(i), r[i]});
    return m;
}

std::vector<double> trueRanges(double x, double y)
{
    std::vector<double> r;
    for (const auto& b : fourBeacons().beacons) r.push_back(std::hypot(x - b.x, y - b.y));
    return r;
}

/// One motionless odometry step of a fresh filter weighted by `sensor`.
filter::StepStats stillStep(filter::SensorModel& sensor, uint64_t seed)
{
    filter::ParticleFilter<motion::OdometryModel> pf(filterConfig(), motion::OdometryNoise{}, seed);
    pf.initialize();
    return pf.step(motion::OdometryControl{}, {&sensor});
}
}  // namespace

TEST(BeaconRangeSensor, OneNonLineOfSightRangeNoLongerCollapsesTheWeights)
{
    auto bad = trueRanges(5, 4);
    bad[0] -= 3.0;  // 30 σ short, as UWB beacon 1 of MRPT's uwb dataset often is
    sensors::BeaconRangeSensor gauss(fourBeacons(), rangeConfig(0.0)), robust(fourBeacons(), rangeConfig(0.15));
    gauss.setObservation(ranges(bad), 0);
    robust.setObservation(ranges(bad), 0);
    const auto g = stillStep(gauss, 1), r = stillStep(robust, 1);
    // Gaussian: the outlier drags the estimate by about a metre towards beacon 0.
    EXPECT_GT(std::hypot(g.estimate.x - 5, g.estimate.y - 4), 0.5);
    // Robust: the other three ranges decide; the estimate stays near the truth.
    EXPECT_LT(std::hypot(r.estimate.x - 5, r.estimate.y - 4), 0.1);
    EXPECT_GT(r.ess, 5.0 * g.ess);
}

TEST(BeaconRangeSensor, CleanRangesGiveTheGaussianAnswer)
{
    sensors::BeaconRangeSensor gauss(fourBeacons(), rangeConfig(0.0)), robust(fourBeacons(), rangeConfig(0.01));
    const auto good = trueRanges(5.2, 3.9);
    gauss.setObservation(ranges(good), 0);
    robust.setObservation(ranges(good), 0);
    const auto g = stillStep(gauss, 2), r = stillStep(robust, 2);
    EXPECT_NEAR(g.estimate.x, r.estimate.x, 0.01);
    EXPECT_NEAR(g.estimate.y, r.estimate.y, 0.01);
    EXPECT_NEAR(r.estimate.x, 5.2, 0.05);
}

TEST(BeaconRangeSensor, LikelihoodIsTheGaussianOfTheThreeDimensionalRange)
{
    io::BeaconMap m;
    m.beacons.push_back({7, 3.0, 4.0, 12.0});  // 13 m from the origin
    sensors::RangeSensorConfig rc;
    rc.range_std_m = 0.5;
    sensors::BeaconRangeSensor s(m, rc);
    filter::ParticleSet ps;
    ps.resize(2);
    ps.set(0, {0, 0, 0});
    ps.set(1, {3, 4, 1});  // under the beacon: 12 m
    const std::vector<double> logw(2, std::log(0.5));
    const std::vector<uint32_t> anc{0, 1};
    std::vector<double> ll(2, 0.0);
    s.setObservation({{7, 13.2}}, 0);
    ASSERT_TRUE(s.addLogLikelihood({ps, logw, anc, 1}, ll.data()));
    EXPECT_NEAR(ll[0], -0.5 * 0.2 * 0.2 / 0.25, 1e-12);
    EXPECT_NEAR(ll[1], -0.5 * 1.2 * 1.2 / 0.25, 1e-12);
    // The observation is used once: the next call has nothing to weigh.
    EXPECT_FALSE(s.addLogLikelihood({ps, logw, anc, 2}, ll.data()));
    // The sensor's stated std replaces the configured one when asked to.
    rc.range_std_from_observation = true;
    sensors::BeaconRangeSensor stated(m, rc);
    std::vector<double> l2(2, 0.0);
    stated.setObservation({{7, 13.2}}, 0.1);
    stated.addLogLikelihood({ps, logw, anc, 1}, l2.data());
    EXPECT_NEAR(l2[0], -0.5 * 0.2 * 0.2 / 0.01, 1e-9);
}

TEST(BeaconRangeSensor, ResidualsAreTheThreeDimensionalRangesAndALearnedStdIsUsed)
{
    // What [em] learn_range_noise learns from: r − |(x, y, 0) − beacon| with the beacon's height.
    io::BeaconMap m;
    m.beacons.push_back({7, 3.0, 4.0, 12.0});  // 13 m from the origin
    m.beacons.push_back({8, 0.0, 0.0, 0.0});
    sensors::RangeSensorConfig rc;
    rc.range_std_m = 0.5;
    sensors::BeaconRangeSensor s(m, rc);
    double ss = 1.0;  // added to, not overwritten
    size_t n = 2;
    s.addSquaredResiduals({{7, 13.2}, {8, 4.0}, {99, 1.0}}, 0.0, 3.0, ss, n);  // beacon 99 unknown: skipped
    const double e7 = 13.2 - std::sqrt(9.0 + 1.0 + 144.0), e8 = 4.0 - 3.0;
    EXPECT_NEAR(ss, 1.0 + e7 * e7 + e8 * e8, 1e-12);
    EXPECT_EQ(n, 4u);
    // A new std changes the likelihood from the next observation on.
    s.setRangeStd(0.25);
    EXPECT_EQ(s.rangeStd(), 0.25);
    filter::ParticleSet ps;
    ps.resize(1);
    ps.set(0, {0, 0, 0});
    const std::vector<double> logw(1, 0.0);
    const std::vector<uint32_t> anc{0};
    std::vector<double> ll(1, 0.0);
    s.setObservation({{7, 13.2}}, 0);
    ASSERT_TRUE(s.addLogLikelihood({ps, logw, anc, 1}, ll.data()));
    EXPECT_NEAR(ll[0], -0.5 * 0.2 * 0.2 / 0.0625, 1e-12);
    EXPECT_THROW(s.setRangeStd(0.0), std::invalid_argument);
    EXPECT_THROW(s.setRangeStd(std::nan("")), std::invalid_argument);
}

TEST(RangeBearingSensor, ResidualsAreRangeAndWrappedBearingAndLearnedStdsAreUsed)
{
    // What [em] learn_range_noise / learn_bearing_noise learn from with
    // range-bearing data: the planar range residual [m²] and the bearing
    // residual in the robot's frame, wrapped, in degrees² (one count each).
    io::BeaconMap m;
    m.beacons.push_back({3, 10.0, 0.0, 5.0});  // planar: z is not counted
    m.beacons.push_back({4, -10.0, 0.1, 0.0});  // just left of straight behind: bearing ≈ ±180°
    sensors::RangeSensorConfig rc;
    rc.range_std_m = 0.5;
    rc.bearing_std_deg = 2.0;
    sensors::RangeBearingSensor s(m, rc);
    const double yaw = 30 * kDegToRad;
    double rs = 1.0, bs = 2.0;  // added to, not overwritten
    size_t n = 3;
    // Facing 30°, landmark 3 is predicted at −30° in the robot's frame; measured −28° → −2°.
    s.addSquaredResiduals({{3, 10.3, -28.0 * kDegToRad}, {99, 1.0, 0.0}}, 0.0, 0.0, yaw, rs, bs, n);
    const double er3 = 10.0 - 10.3, eb3 = -2.0;
    EXPECT_NEAR(rs, 1.0 + er3 * er3, 1e-12);
    EXPECT_NEAR(bs, 2.0 + eb3 * eb3, 1e-9);
    EXPECT_EQ(n, 4u);  // landmark 99 unknown: skipped
    // Facing 0°, landmark 4 is predicted at 179.43°; measured −179° (= 181°): the
    // residual wraps to −1.57°, not 358.4°.
    const double p4 = std::atan2(0.1, -10.0) / kDegToRad;
    s.addSquaredResiduals({{4, 10.0, -179.0 * kDegToRad}}, 0.0, 0.0, 0.0, rs, bs, n);
    const double er4 = std::hypot(10.0, 0.1) - 10.0, eb4 = p4 - 181.0;
    EXPECT_NEAR(rs, 1.0 + er3 * er3 + er4 * er4, 1e-12);
    EXPECT_NEAR(bs, 2.0 + eb3 * eb3 + eb4 * eb4, 1e-9);
    EXPECT_EQ(n, 5u);

    // New stds change the likelihood from the next observation on.
    s.setRangeStd(0.25);
    s.setBearingStd(1.0);
    EXPECT_EQ(s.rangeStd(), 0.25);
    EXPECT_EQ(s.bearingStd(), 1.0);
    filter::ParticleSet ps;
    ps.resize(1);
    ps.set(0, {0, 0, yaw});
    const std::vector<double> logw(1, 0.0);
    const std::vector<uint32_t> anc{0};
    std::vector<double> ll(1, 0.0);
    s.setObservation({{3, 10.3, -28.0 * kDegToRad}});
    ASSERT_TRUE(s.addLogLikelihood({ps, logw, anc, 1}, ll.data()));
    EXPECT_NEAR(ll[0], -0.5 * 0.3 * 0.3 / 0.0625 - 0.5 * 4.0, 1e-9);
    EXPECT_THROW(s.setRangeStd(0.0), std::invalid_argument);
    EXPECT_THROW(s.setBearingStd(-1.0), std::invalid_argument);
    EXPECT_THROW(s.setBearingStd(std::nan("")), std::invalid_argument);
}

TEST(BeaconRangeSensor, UnknownBeaconsAreCountedAndFarOutliersAreGatedWithAWarning)
{
    sensors::BeaconRangeSensor s(fourBeacons(), rangeConfig(0.0));
    filter::ParticleSet ps;
    ps.resize(1);
    ps.set(0, {5, 4, 0});
    const std::vector<double> logw{0.0};
    const std::vector<uint32_t> anc{0};
    std::vector<double> ll{0.0};
    std::vector<std::string> warnings;
    log::ScopedSink capture([&](log::Level, const std::string& m) { warnings.push_back(m); });
    s.setObservation({{42, 5.0}, {0, 1e6}}, 0);  // beacon 42 is not in the map; 1e6 m is absurd
    EXPECT_FALSE(s.addLogLikelihood({ps, logw, anc, 3}, ll.data()));
    EXPECT_EQ(ll[0], 0.0);  // the gated measurement was undone
    EXPECT_EQ(s.counts().unknown_ids, 1u);
    EXPECT_EQ(s.counts().rejected, 1u);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("step 3: range measurement to landmark 0"), std::string::npos) << warnings[0];
}

TEST(RangeBearingSensor, BearingIsMeasuredInTheRobotFrame)
{
    io::BeaconMap m;
    m.beacons.push_back({1, 0.0, 5.0, 0.0});
    sensors::RangeSensorConfig rc;
    rc.range_std_m = 0.1;
    rc.bearing_std_deg = 1.0;
    sensors::RangeBearingSensor s(m, rc);
    filter::ParticleSet ps;
    ps.resize(2);
    ps.set(0, {0, 0, kPi / 2});  // facing the landmark: bearing 0
    ps.set(1, {0, 0, 0});        // facing +x: the landmark is at +90°
    const std::vector<double> logw(2, std::log(0.5));
    const std::vector<uint32_t> anc{0, 1};
    std::vector<double> ll(2, 0.0);
    s.setObservation({{1, 5.0, 0.0}});
    ASSERT_TRUE(s.addLogLikelihood({ps, logw, anc, 1}, ll.data()));
    EXPECT_NEAR(ll[0], 0.0, 1e-12);
    const double eb = kPi / 2;
    EXPECT_NEAR(ll[1], -0.5 * eb * eb / std::pow(kDegToRad, 2), 1e-6);
    s.setObservation({{-1, 5.0, 0.0}, {9, 5.0, 0.0}});  // unknown association, unknown ID
    EXPECT_FALSE(s.addLogLikelihood({ps, logw, anc, 2}, ll.data()));
    EXPECT_EQ(s.counts().unknown_ids, 2u);
}

TEST(RangeSensorConfig, IniRoundTripAndStrictErrors)
{
    auto ini = config::IniReader::fromText("[sensors]\nrange_std_m = 0.5\nrange_outlier_probability = 0.1\n", "s.ini");
    sensors::RangeSensorConfig c;
    c.fromIni(ini);
    EXPECT_EQ(c.range_std_m, 0.5);
    EXPECT_EQ(c.range_outlier_probability, 0.1);
    config::IniWriter w;
    c.toIni(w);
    auto again = config::IniReader::fromText(w.str(), "again.ini");
    sensors::RangeSensorConfig d;
    d.fromIni(again);
    EXPECT_EQ(d.range_std_m, c.range_std_m);
    EXPECT_EQ(d.range_outlier_span_m, c.range_outlier_span_m);
    auto bad = config::IniReader::fromText("[sensors]\nrange_outlier_probability = 1\n", "bad.ini");
    try
    {
        sensors::RangeSensorConfig e;
        e.fromIni(bad);
        FAIL() << "accepted range_outlier_probability = 1";
    }
    catch (const InputError& e)
    {
        EXPECT_STREQ(e.what(), "bad.ini: [sensors] range_outlier_probability = 1: must be in [0, 1)");
    }
}
