// The metric-map sensor model: its log-likelihood is MRPT's own on every
// pose and for each of the grid's likelihood methods, a wrong pose scores
// lower, labels select the scored observations, and a filter weighted by it
// finds a robot in a room.
#include "amm/sensors/MetricMapSensor.h"

#include <gtest/gtest.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose3D.h>

#include <cmath>
#include <filesystem>

#include "amm/config/IniReader.h"
#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/data/Dataset.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/maps/MetricMap.h"
#include "amm/motion/OdometryModel.h"

using namespace amm;
namespace fs = std::filesystem;

namespace
{
const std::string kData = AMM_MRPT_DATASETS;
const std::string kDemoIni = kData + "/../config_files/pf-localization/localization_demo.ini";

maps::MetricMapConfig configOf(const std::string& text)
{
    auto ini = config::IniReader::fromText(text, "t.ini");
    maps::MetricMapConfig c;
    c.fromIni(ini);
    return c;
}

maps::MetricMapConfig roomConfig(const std::string& method = "lmLikelihoodField_Thrun", const std::string& labels = "")
{
    return configOf("[MetricMap]\noccupancyGrid_count=1\n[MetricMap_occupancyGrid_00_creationOpts]\nresolution=0.05\n"
                    "[MetricMap_occupancyGrid_00_likelihoodOpts]\nlikelihoodMethod=" +
                    method + "\nLF_decimation=5\nLF_stdHit=0.1\n[metric_map]\nsensor_labels=" + labels + "\n");
}

/// A 10 m × 8 m room with a 1 m × 2 m box, at 5 cm: walls 10 cm thick,
/// free inside, unknown (0.5) outside and inside the box, as a mapped room is
/// (the likelihood field measures the distance to the nearest occupied cell,
/// so solid walls would make every point pushed into them look perfect).
std::shared_ptr<const maps::MetricMap> room(const maps::MetricMapConfig& cfg)
{
    auto mm = std::make_shared<mrpt::maps::CMultiMetricMap>();
    mm->setListOfMaps(*cfg.maps);
    auto g = mm->mapByClass<mrpt::maps::COccupancyGridMap2D>();
    g->setSize(-1, 11, -1, 9, 0.05f, 0.5f);
    auto inRect = [](double x, double y, double x0, double y0, double x1, double y1) {
        return x > x0 && x < x1 && y > y0 && y < y1;
    };
    for (double x = -0.975; x < 11; x += 0.05)
        for (double y = -0.975; y < 9; y += 0.05)
        {
            const bool inside = inRect(x, y, 0, 0, 10, 8), wall = inRect(x, y, -0.1, -0.1, 10.1, 8.1) && !inside;
            const bool boxIn = inRect(x, y, 6.1, 2.1, 6.9, 3.9), box = inRect(x, y, 6, 2, 7, 4);
            g->setPos(x, y, wall || (box && !boxIn) ? 0.0f : (inside && !box ? 1.0f : 0.5f));
        }
    return std::make_shared<maps::MetricMap>(mm, "room", cfg);
}

/// A simulated 181-ray scan from `pose` in the room (no noise), label LASER,
/// the scanner 0.2 m ahead of the robot's centre.
std::shared_ptr<mrpt::obs::CObservation2DRangeScan> scanAt(const maps::MetricMap& m, const mrpt::poses::CPose2D& pose)
{
    auto scan = mrpt::obs::CObservation2DRangeScan::Create();
    scan->sensorLabel = "LASER";
    scan->aperture = static_cast<float>(M_PI);
    scan->maxRange = 20;
    scan->sensorPose = mrpt::poses::CPose3D(0.2, 0, 0.3, 0, 0, 0);
    m.grid()->laserScanSimulator(*scan, pose, 0.5f, 181);
    return scan;
}

/// The sensor's log-likelihood at the given poses.
std::vector<double> sensorLogLik(sensors::MetricMapSensor& s, const std::vector<data::MrptObservation>& obs,
                                 const std::vector<mrpt::poses::CPose2D>& poses)
{
    filter::ParticleSet ps;
    ps.resize(poses.size());
    for (size_t i = 0; i < poses.size(); ++i) ps.set(i, {poses[i].x(), poses[i].y(), poses[i].phi()});
    const std::vector<double> logw(poses.size(), 0.0);
    const std::vector<uint32_t> anc(poses.size(), 0);
    std::vector<double> ll(poses.size(), 0.0);
    s.setObservation(obs);
    s.addLogLikelihood({ps, logw, anc, 1}, ll.data());
    return ll;
}
}  // namespace

TEST(MetricMapSensor, LogLikelihoodIsMrptsOwnForEveryGridMethod)
{
    for (const char* method : {"lmLikelihoodField_Thrun", "lmLikelihoodField_II", "lmRayTracing",
                               "lmMeanInformation", "lmCellsDifference"})
    {
        const auto map = room(roomConfig(method));
        const auto scan = scanAt(*map, {3.0, 4.0, 0.3});
        sensors::MetricMapSensor s(map);
        // The last pose puts the whole scan outside the grid (a particle of a wide initial box).
        const std::vector<mrpt::poses::CPose2D> poses = {
            {3.0, 4.0, 0.3}, {3.2, 3.9, 0.25}, {5.0, 2.0, -1.0}, {1, 7, 3}, {40, -30, 1}};
        const auto ll = sensorLogLik(s, {{scan, 0}}, poses);
        for (size_t i = 0; i < poses.size(); ++i)
        {
            const double mrpt = map->mrpt().computeObservationLikelihood(*scan, mrpt::poses::CPose3D(poses[i]));
            // MRPT's LF_II is NaN far from the scan's fit (log of a negative
            // sum); the filter turns NaN into -inf, the sensor passes it on.
            if (std::isnan(mrpt))
                EXPECT_TRUE(std::isnan(ll[i])) << method << " pose " << i;
            else
                EXPECT_DOUBLE_EQ(ll[i], mrpt) << method << " pose " << i;
        }
        EXPECT_EQ(s.counts().scored, 1u);
    }
}

TEST(MetricMapSensor, LocalizationDemoLikelihoodIsMrptsOwnOnItsSimplemap)
{
    if (!fs::exists(kDemoIni)) GTEST_SKIP() << "mrpt-common not installed";
    config::IniReader ini(kDemoIni);
    maps::MetricMapConfig cfg;
    cfg.fromIni(ini);
    const auto map = maps::MetricMap::load(cfg, kData + "/localization_demo.simplemap.gz");
    const auto ds = data::loadRawlog(kData + "/localization_demo.rawlog");
    // An independent CMultiMetricMap built as pf-localization builds it.
    mrpt::maps::CMultiMetricMap ref;
    ref.setListOfMaps(*cfg.maps);
    {
        mrpt::maps::CSimpleMap sm;
        mrpt::io::CFileGZInputStream f(kData + "/localization_demo.simplemap.gz");
        mrpt::serialization::archiveFrom(f) >> sm;
        ref.loadFromSimpleMap(sm);
    }
    sensors::MetricMapSensor s(map);
    const std::vector<mrpt::poses::CPose2D> poses = {{0, 0, 0}, {-2.5, -8, 1.0}, {3.5, -10.25, -0.54}, {7, -14, 2}};
    size_t compared = 0;
    for (size_t k = 0; k < 5; ++k)
    {
        const auto ll = sensorLogLik(s, ds.steps[k].observations, poses);
        for (size_t i = 0; i < poses.size(); ++i)
        {
            double want = 0;
            for (const auto& o : ds.steps[k].observations) want += ref.computeObservationLikelihood(*o.obs, mrpt::poses::CPose3D(poses[i]));
            EXPECT_DOUBLE_EQ(ll[i], want) << "step " << k << " pose " << i;
            ++compared;
        }
    }
    EXPECT_EQ(compared, 20u);
}

TEST(MetricMapSensor, AWrongPoseScoresLower)
{
    const auto map = room(roomConfig());
    sensors::MetricMapSensor s(map);
    const mrpt::poses::CPose2D truth(3.0, 4.0, 0.3);
    const auto scan = scanAt(*map, truth);
    std::vector<mrpt::poses::CPose2D> poses = {truth};
    for (double d : {0.1, 0.3, 1.0})
        for (double a = 0; a < 2 * M_PI; a += M_PI / 2)
            poses.emplace_back(truth.x() + d * std::cos(a), truth.y() + d * std::sin(a), truth.phi());
    for (double dyaw : {-0.3, -0.1, 0.1, 0.3}) poses.emplace_back(truth.x(), truth.y(), truth.phi() + dyaw);
    const auto ll = sensorLogLik(s, {{scan, 0}}, poses);
    for (size_t i = 1; i < poses.size(); ++i) EXPECT_LT(ll[i], ll[0]) << poses[i];
}

TEST(MetricMapSensor, LabelsSelectWhatIsScored)
{
    const auto map = room(roomConfig("lmLikelihoodField_Thrun", "FRONT"));
    sensors::MetricMapSensor s(map);
    const auto scan = scanAt(*map, {3.0, 4.0, 0.3});  // labelled LASER
    const auto ll = sensorLogLik(s, {{scan, 0}}, {{3.0, 4.0, 0.3}});
    EXPECT_EQ(ll[0], 0.0);
    EXPECT_EQ(s.counts().scored, 0u);
    EXPECT_EQ(s.counts().ignored, 1u);
    filter::ParticleSet ps;
    ps.resize(1);
    std::vector<double> logw(1, 0.0), l(1, 0.0);
    std::vector<uint32_t> anc(1, 0);
    s.setObservation({{scan, 0}});
    EXPECT_FALSE(s.addLogLikelihood({ps, logw, anc, 1}, l.data()));
}

TEST(MetricMapSensor, AFilterWeightedByItFindsTheRobotInTheRoom)
{
    const auto map = room(roomConfig());
    sensors::MetricMapSensor s(map);
    filter::FilterConfig fc;
    fc.particles = 4000;
    fc.init_x_min_m = 1;
    fc.init_x_max_m = 3;
    fc.init_y_min_m = 3;
    fc.init_y_max_m = 5;
    motion::OdometryNoise noise;  // 3 cm and 3° per step, so that the particles spread
    noise.a[0][2] = noise.a[1][2] = 0.03 * 0.03;
    noise.a[2][2] = std::pow(3 * kDegToRad, 2);
    filter::ParticleFilter<motion::OdometryModel> pf(fc, noise, 7);
    pf.initialize();
    motion::Pose2 truth{2.0, 4.0, 0.1};
    const motion::OdometryControl u{0.1, 0.0, 0.02, 1.0};
    filter::StepStats st;
    for (int k = 0; k < 20; ++k)
    {
        truth = motion::OdometryModel::compose(truth, {u.dx, u.dy, u.dyaw});
        s.setObservation({{scanAt(*map, {truth.x, truth.y, truth.yaw}), 0}});
        std::vector<filter::SensorModel*> sensors{&s};
        st = pf.step(u, sensors);
    }
    EXPECT_LT(std::hypot(st.estimate.x - truth.x, st.estimate.y - truth.y), 0.1);
    EXPECT_LT(std::abs(motion::wrapToPi(st.estimate.yaw - truth.yaw)), 0.05);
}
