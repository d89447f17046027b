// Map files loaded as pf-localization loads them, and each bad map file as an
// InputError naming the file.
#include <gtest/gtest.h>
#include <mrpt/img/CImage.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/serialization/CArchive.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/maps/MetricMap.h"

using amm::InputError;
using amm::maps::MapFileKind;
using amm::maps::MetricMap;
using amm::maps::MetricMapConfig;
namespace fs = std::filesystem;

namespace
{
const std::string kData = AMM_MRPT_DATASETS;
const std::string kDemoIni = kData + "/../config_files/pf-localization/localization_demo.ini";

MetricMapConfig gridConfig(const std::string& extra = "")
{
    auto ini = amm::config::IniReader::fromText(
        "[MetricMap]\noccupancyGrid_count=1\n[MetricMap_occupancyGrid_00_creationOpts]\nresolution=0.06\n" + extra,
        "t.ini");
    MetricMapConfig c;
    c.fromIni(ini);
    return c;
}

fs::path scratch(const std::string& name)
{
    const fs::path d = fs::path(AMM_BINARY_DIR) / "test_out" / ("maps_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d / name;
}

template <class F>
std::string errorOf(F&& f)
{
    try
    {
        f();
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(MetricMap, KindFromTheFileName)
{
    EXPECT_EQ(amm::maps::mapFileKind("a/b.simplemap.gz"), MapFileKind::SimpleMap);
    EXPECT_EQ(amm::maps::mapFileKind("B.SIMPLEMAP"), MapFileKind::SimpleMap);
    EXPECT_EQ(amm::maps::mapFileKind("x.gridmap.gz"), MapFileKind::GridMap);
    EXPECT_EQ(amm::maps::mapFileKind("x.gridmap"), MapFileKind::GridMap);
    EXPECT_EQ(amm::maps::mapFileKind("m.yaml"), MapFileKind::RosYaml);
    EXPECT_EQ(amm::maps::mapFileKind("m.png"), MapFileKind::Image);
    EXPECT_EQ(amm::maps::mapFileKind("m.pgm"), MapFileKind::Image);
    EXPECT_EQ(amm::maps::mapFileKind("map.ini"), MapFileKind::Unknown);
    EXPECT_EQ(amm::maps::mapFileKind("map.txt"), MapFileKind::Unknown);
}

TEST(MetricMap, SimplemapIsInsertedIntoTheConfiguredGrid)
{
    if (!fs::exists(kDemoIni)) GTEST_SKIP() << "mrpt-common not installed";
    amm::config::IniReader ini(kDemoIni);
    MetricMapConfig c;
    c.fromIni(ini);
    const auto m = MetricMap::load(c, kData + "/localization_demo.simplemap.gz");
    ASSERT_NE(m->grid(), nullptr);
    EXPECT_FLOAT_EQ(m->grid()->getResolution(), 0.06f);
    EXPECT_FALSE(m->grid()->isEmpty());
    // What pf-localization builds from the same file and sections (measured: 1250 x 517 cells).
    EXPECT_EQ(m->grid()->getSizeX(), 1250u);
    EXPECT_EQ(m->grid()->getSizeY(), 517u);
    EXPECT_NE(m->describe().find("grid 1250 x 517 cells of 0.06 m"), std::string::npos) << m->describe();
}

TEST(MetricMap, GridmapGzIsLoadedIntoTheFirstGrid)
{
    const std::string f = kData + "/2006-MalagaCampus.gridmap.gz";
    if (!fs::exists(f)) GTEST_SKIP() << "mrpt-common not installed";
    const auto m = MetricMap::load(gridConfig(), f);
    ASSERT_NE(m->grid(), nullptr);
    EXPECT_GT(m->grid()->getSizeX(), 100u);
    EXPECT_GT(m->grid()->getSizeY(), 100u);
}

TEST(MetricMap, ImageWithResolutionAndOrigin)
{
    // 40 x 20 pixels, free except a black column at x = 30.
    mrpt::img::CImage img(40, 20, mrpt::img::CH_GRAY);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 40; ++x) *img(x, y) = x == 30 ? 0 : 255;
    const fs::path png = scratch("room.png");
    ASSERT_TRUE(img.saveToFile(png.string()));
    const auto m = MetricMap::load(gridConfig("[metric_map]\nimage_resolution_m = 0.1\nimage_origin_px = 10 5\n"),
                                   png.string());
    const auto* g = m->grid();
    ASSERT_NE(g, nullptr);
    EXPECT_NEAR(g->getResolution(), 0.1, 1e-6);
    EXPECT_NEAR(g->getXMin(), -1.0, 0.11);
    EXPECT_NEAR(g->getXMax(), 3.0, 0.11);
    EXPECT_NEAR(g->getYMin(), -0.5, 0.11);
    EXPECT_LT(g->getPos(2.05, 0.5), 0.2);  // the black column, 2 m right of the origin pixel
    EXPECT_GT(g->getPos(0.5, 0.5), 0.8);

    const std::string e = errorOf([&] { MetricMap::load(gridConfig(), png.string()); });
    EXPECT_NE(e.find("room.png: an image map needs [metric_map] image_resolution_m"), std::string::npos) << e;
}

TEST(MetricMap, EachBadMapFileIsAnInputErrorNamingIt)
{
    const fs::path junkGrid = scratch("junk.gridmap");
    std::ofstream(junkGrid) << "this is not a grid";
    const fs::path text = scratch("landmarks.txt");
    std::ofstream(text) << "1 2 3\n";
    const fs::path emptySm = scratch("empty.simplemap");
    {
        // One frame whose only observation is odometry: nothing a grid inserts.
        mrpt::maps::CSimpleMap sm;
        auto sf = mrpt::obs::CSensoryFrame::Create();
        sf->insert(mrpt::obs::CObservationOdometry::Create());
        sm.insert(mrpt::poses::CPose3DPDFGaussian::Create(), sf);
        mrpt::io::CFileGZOutputStream f(emptySm.string());
        mrpt::serialization::archiveFrom(f) << sm;
    }
    auto pointsOnly = [] {
        auto ini = amm::config::IniReader::fromText("[MetricMap]\npointsMap_count=1\n", "p.ini");
        MetricMapConfig c;
        c.fromIni(ini);
        return c;
    };
    const std::vector<std::pair<std::function<void()>, std::string>> cases = {
        {[&] { MetricMap::load(gridConfig(), text.string()); }, "landmarks.txt: not a grid or simplemap file"},
        {[&] { MetricMap::load(gridConfig(), junkGrid.string()); }, "junk.gridmap: not a readable COccupancyGridMap2D"},
        {[&] { MetricMap::load(gridConfig(), emptySm.string()); }, "empty.simplemap: the simplemap (1 frames, 1 observations, 0 laser scans) inserted nothing"},
        {[&] { MetricMap::load(gridConfig(), scratch("absent.gridmap.gz").string()); }, "absent.gridmap.gz: map file not found"},
        {[&] { MetricMap::load(pointsOnly(), junkGrid.string()); }, "junk.gridmap: a gridmap map needs an occupancy grid in [MetricMap]"},
    };
    for (const auto& [f, want] : cases)
    {
        const std::string e = errorOf(f);
        EXPECT_NE(e.find(want), std::string::npos) << "want '" << want << "', got '" << e << "'";
    }
}
