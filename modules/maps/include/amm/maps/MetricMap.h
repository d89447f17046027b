// A set of MRPT metric maps (a CMultiMetricMap built from [MetricMap]) filled
// from a map file as pf-localization fills it, and the one call the sensor
// model makes per observation and particle: MRPT's own
// CMetricMap::computeObservationLikelihood.
//
// Map files (the kind is taken from the name; a trailing .gz is allowed where
// MRPT allows it):
//   .simplemap[.gz]   a CSimpleMap: its observations are inserted into every
//                     configured map (CMultiMetricMap::loadFromSimpleMap)
//   .gridmap[.gz]     a serialized COccupancyGridMap2D, loaded into the first
//                     configured grid
//   .yaml             ROS map_server YAML + image, into the first grid
//   .png .jpg .jpeg .bmp .pgm .ppm .tif .tiff
//                     an image, into the first grid, with [metric_map]
//                     image_resolution_m and image_origin_px
// Anything else, a file MRPT cannot read as its kind, a simplemap that inserts
// nothing (no scans) or a grid file without a configured grid is an InputError
// naming the file.
#pragma once

#include <memory>
#include <string>

#include "amm/maps/MetricMapConfig.h"

namespace mrpt::maps
{
class CMultiMetricMap;
class COccupancyGridMap2D;
}  // namespace mrpt::maps
namespace mrpt::obs
{
class CObservation;
}

namespace amm::maps
{
enum class MapFileKind
{
    SimpleMap,
    GridMap,
    RosYaml,
    Image,
    Unknown
};
/// The kind of a map file, from its name.
MapFileKind mapFileKind(const std::string& path);
const char* mapFileKindName(MapFileKind k);

class MetricMap
{
   public:
    /// Builds the maps of `cfg` and fills them from `file`. Throws InputError.
    static std::shared_ptr<const MetricMap> load(const MetricMapConfig& cfg, const std::string& file);
    /// Wraps maps built in code (tests, the simulator); `source` names them in messages.
    MetricMap(std::shared_ptr<mrpt::maps::CMultiMetricMap> maps, std::string source, MetricMapConfig cfg = {});

    const std::string& source() const { return source_; }
    const MetricMapConfig& config() const { return cfg_; }
    const mrpt::maps::CMultiMetricMap& mrpt() const { return *maps_; }
    /// The first occupancy grid, or null.
    const mrpt::maps::COccupancyGridMap2D* grid() const;

    /// Whether some map can score `o` (CMetricMap::canComputeObservationLikelihood).
    bool canScore(const mrpt::obs::CObservation& o) const;
    /// log p(o | robot at (x, y, yaw)) as MRPT computes it: the sum over the
    /// maps of computeObservationLikelihood, the sensor pose on the robot
    /// taken from the observation.
    double logLikelihood(const mrpt::obs::CObservation& o, double x, double y, double yaw) const;

    /// "grid 1250 x 517 cells of 0.06 m, x [-37.98, 37.02] y [-21, 10.02] m", for logs and summaries.
    std::string describe() const;

   private:
    // computeObservationLikelihood is const in MRPT but fills caches (the
    // likelihood field's table, each scan's points): the maps are not shared
    // between threads.
    std::shared_ptr<mrpt::maps::CMultiMetricMap> maps_;
    std::string source_;
    MetricMapConfig cfg_;
};

}  // namespace amm::maps
