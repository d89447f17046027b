#include "amm/maps/MetricMap.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/maps/TMetricMapInitializer.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

namespace fs = std::filesystem;

namespace amm::maps
{
namespace
{
using Grid = mrpt::maps::COccupancyGridMap2D;

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/// The first line of an MRPT exception (its stack trace follows).
std::string firstLine(const std::exception& e)
{
    std::string w = e.what();
    if (const auto nl = w.find('\n'); nl != std::string::npos) w = w.substr(0, nl);
    return w;
}

const char* kExpected =
    "expected a .simplemap, .simplemap.gz, .gridmap, .gridmap.gz, a ROS map_server .yaml or an image "
    "(.png, .jpg, .bmp, .pgm, …)";

/// The first configured grid, or an InputError: a grid file needs one.
Grid& firstGrid(mrpt::maps::CMultiMetricMap& m, const std::string& file, MapFileKind k)
{
    auto g = m.mapByClass<Grid>();
    if (!g)
        throw InputError(file + ": a " + mapFileKindName(k) + " map needs an occupancy grid in [" +
                         MetricMapConfig::kMrptSection + "] (occupancyGrid_count = 1)");
    return *g;
}

void loadSimpleMap(mrpt::maps::CMultiMetricMap& m, const std::string& file)
{
    mrpt::maps::CSimpleMap sm;
    try
    {
        mrpt::io::CFileGZInputStream f(file);
        mrpt::serialization::archiveFrom(f) >> sm;
    }
    catch (const std::exception& e)
    {
        throw InputError(file + ": not a readable CSimpleMap (" + firstLine(e) + "); " + kExpected);
    }
    size_t observations = 0, scans = 0;
    for (const auto& pair : sm)
        if (pair.sf)
            for (const auto& o : *pair.sf)
            {
                ++observations;
                if (std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(o)) ++scans;
            }
    m.loadFromSimpleMap(sm);
    if (m.isEmpty())
        throw InputError(file + ": the simplemap (" + std::to_string(sm.size()) + " frames, " +
                         std::to_string(observations) + " observations, " + std::to_string(scans) +
                         " laser scans) inserted nothing into the maps of [" + MetricMapConfig::kMrptSection +
                         "]: expected scans (or other observations) that they insert");
}

void loadGridMap(mrpt::maps::CMultiMetricMap& m, const std::string& file)
{
    Grid& g = firstGrid(m, file, MapFileKind::GridMap);
    try
    {
        mrpt::io::CFileGZInputStream f(file);
        mrpt::serialization::archiveFrom(f) >> g;
    }
    catch (const std::exception& e)
    {
        throw InputError(file + ": not a readable COccupancyGridMap2D (" + firstLine(e) + "); " + kExpected);
    }
    if (g.getSizeX() == 0 || g.getSizeY() == 0) throw InputError(file + ": the grid map has no cells");
}

void loadImage(mrpt::maps::CMultiMetricMap& m, const std::string& file, const MetricMapConfig& cfg)
{
    Grid& g = firstGrid(m, file, MapFileKind::Image);
    if (!(cfg.image_resolution_m > 0))
        throw InputError(file + ": an image map needs [" + std::string(MetricMapConfig::kSection) +
                         "] image_resolution_m (the size of a pixel [m])");
    bool ok = false;
    try
    {
        ok = cfg.image_origin_px.size() == 2
                 ? g.loadFromBitmapFile(file, static_cast<float>(cfg.image_resolution_m),
                                        {cfg.image_origin_px[0], cfg.image_origin_px[1]})
                 : g.loadFromBitmapFile(file, static_cast<float>(cfg.image_resolution_m));
    }
    catch (const std::exception& e)
    {
        throw InputError(file + ": not a readable image (" + firstLine(e) + ")");
    }
    if (!ok) throw InputError(file + ": not a readable image; " + kExpected);
}

void loadRosYaml(mrpt::maps::CMultiMetricMap& m, const std::string& file)
{
    Grid& g = firstGrid(m, file, MapFileKind::RosYaml);
    bool ok = false;
    try
    {
        ok = g.loadFromROSMapServerYAML(file);
    }
    catch (const std::exception& e)
    {
        throw InputError(file + ": not a readable ROS map_server YAML map (" + firstLine(e) + ")");
    }
    if (!ok) throw InputError(file + ": not a readable ROS map_server YAML map (image, resolution, origin)");
}
}  // namespace

MapFileKind mapFileKind(const std::string& path)
{
    std::string name = lower(fs::path(path).filename().string());
    auto endsWith = [&](const std::string& e) {
        return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
    };
    if (endsWith(".simplemap") || endsWith(".simplemap.gz")) return MapFileKind::SimpleMap;
    if (endsWith(".gridmap") || endsWith(".gridmap.gz")) return MapFileKind::GridMap;
    if (endsWith(".yaml") || endsWith(".yml")) return MapFileKind::RosYaml;
    for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"})
        if (endsWith(e)) return MapFileKind::Image;
    return MapFileKind::Unknown;
}

const char* mapFileKindName(MapFileKind k)
{
    switch (k)
    {
        case MapFileKind::SimpleMap: return "simplemap";
        case MapFileKind::GridMap: return "gridmap";
        case MapFileKind::RosYaml: return "ROS map_server YAML";
        case MapFileKind::Image: return "image";
        case MapFileKind::Unknown: break;
    }
    return "unknown";
}

std::shared_ptr<const MetricMap> MetricMap::load(const MetricMapConfig& cfg, const std::string& file)
{
    if (!cfg.maps) throw InputError(file + ": no maps configured (a [" + std::string(MetricMapConfig::kMrptSection) + "] section)");
    const MapFileKind kind = mapFileKind(file);
    if (kind == MapFileKind::Unknown) throw InputError(file + ": not a grid or simplemap file: " + kExpected);
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw InputError(file + ": map file not found");
    auto m = std::make_shared<mrpt::maps::CMultiMetricMap>();
    m->setListOfMaps(*cfg.maps);
    switch (kind)
    {
        case MapFileKind::SimpleMap: loadSimpleMap(*m, file); break;
        case MapFileKind::GridMap: loadGridMap(*m, file); break;
        case MapFileKind::Image: loadImage(*m, file, cfg); break;
        case MapFileKind::RosYaml: loadRosYaml(*m, file); break;
        case MapFileKind::Unknown: break;
    }
    return std::make_shared<MetricMap>(std::move(m), file, cfg);
}

MetricMap::MetricMap(std::shared_ptr<mrpt::maps::CMultiMetricMap> maps, std::string source, MetricMapConfig cfg)
    : maps_(std::move(maps)), source_(std::move(source)), cfg_(std::move(cfg))
{
}

const mrpt::maps::COccupancyGridMap2D* MetricMap::grid() const { return maps_->mapByClass<Grid>().get(); }

bool MetricMap::canScore(const mrpt::obs::CObservation& o) const { return maps_->canComputeObservationLikelihood(o); }

double MetricMap::logLikelihood(const mrpt::obs::CObservation& o, double x, double y, double yaw) const
{
    return maps_->computeObservationLikelihood(o, mrpt::poses::CPose3D(x, y, 0.0, yaw, 0.0, 0.0));
}

std::string MetricMap::describe() const
{
    std::string s;
    for (size_t i = 0; i < maps_->maps.size(); ++i)
    {
        const auto& mp = maps_->maps[i];
        std::string d = mp->GetRuntimeClass()->className;
        if (const auto* g = dynamic_cast<const Grid*>(mp.get()))
        {
            char buf[200];
            std::snprintf(buf, sizeof(buf), "grid %u x %u cells of %g m, x [%g, %g] y [%g, %g] m", g->getSizeX(),
                          g->getSizeY(), g->getResolution(), g->getXMin(), g->getXMax(), g->getYMin(), g->getYMax());
            d = buf;
        }
        s += (s.empty() ? "" : "; ") + d;
    }
    return s;
}

}  // namespace amm::maps
