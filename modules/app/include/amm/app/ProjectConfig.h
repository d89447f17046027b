// The whole configuration of a run: every section of the project read from one
// INI file (plus --set overrides), strictly, with unknown sections and keys
// rejected. Each app uses the parts it needs; every run writes the effective
// configuration (defaults included) as config.ini beside its outputs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "amm/em/Em.h"
#include "amm/em/MStep.h"
#include "amm/filter/BackwardSmoother.h"
#include "amm/filter/FilterConfig.h"
#include "amm/io/BeaconMap.h"
#include "amm/maps/MetricMap.h"
#include "amm/maps/MetricMapConfig.h"
#include "amm/motion/MotionConfig.h"
#include "amm/sensors/RangeSensors.h"
#include "amm/sim/LaserWorld.h"
#include "amm/sim/SimConfig.h"
#include "amm/sonar/BlockMotion.h"
#include "amm/sonar/DynamicLandmarkMap.h"
#include "amm/sonar/RevisitMotion.h"
#include "amm/sonar/SonarProcessing.h"
#include "amm/sonar/SonarSimulator.h"

namespace amm::app
{
/// [localize]: where the landmark map comes from.
struct LocalizeConfig
{
    static constexpr const char* kSection = "localize";
    /// Beacon map file in MRPT's INI form; relative paths are relative to the
    /// configuration file's folder. Empty: the map section of the configuration
    /// itself, or map.ini beside the rawlog (what amm-simulate writes).
    std::string map_file;
    /// Pose of the ground-truth file's frame in the map frame: truth poses are
    /// composed origin ⊕ pose (e.g. ro-localization's [OdometryEstimation]
    /// start for uwb_ro-localization_demo_GT.txt) [m, m, deg].
    double truth_origin_x_m = 0, truth_origin_y_m = 0, truth_origin_yaw_deg = 0;
    /// Ground truth indexed by rawlog frame (3/6-column MRPT paths, or a first
    /// column of integers): row index (or first column) + this = dataset step.
    /// Step k of a dataset holds sensory frame k (frame 0 before the first
    /// action is step 0). uwb_ro-localization_demo_GT.txt: 1.
    long long truth_frame_offset = 0;

    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where = "LocalizeConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

struct ProjectConfig
{
    std::string path;  ///< the INI file
    sim::SimConfig sim;
    motion::MotionConfig motion;  ///< [motion]: the filter's motion model and its (initial) noise
    filter::FilterConfig filter;
    sensors::RangeSensorConfig sensors;  ///< [sensors]: range and range-bearing noise
    filter::BackwardSmootherConfig smoother;
    em::EmConfig em;
    em::MStepOptions mstep;
    LocalizeConfig localize;
    /// Map given inside the configuration ([MetricMap_landmarksMap_00_creationOpts]),
    /// read as our beacon map when the configuration has no [MetricMap].
    std::optional<io::BeaconMap> inline_map;
    /// [MetricMap] (MRPT's, e.g. pf-localization's) and [metric_map]: the
    /// observations MRPT's maps score weigh the particles
    /// (sensors::MetricMapSensor); present only when the configuration has
    /// either section. The map file then comes from --map or [localize] map_file.
    std::optional<maps::MetricMapConfig> metric_map;
    /// [sonar]: simulated side-scan sonar and DVL (amm-simulate, amm-experiment);
    /// present only when the configuration has the section.
    std::optional<sonar::SonarSimConfig> sonar;
    /// [sonar_landmarks]: dynamic SIFT landmarks in the filter (docs/sonar.md);
    /// present only when the configuration has the section. Then no beacon map
    /// is needed.
    std::optional<sonar::LandmarkConfig> sonar_landmarks;
    /// [laser]: the simulated laser world (amm-simulate, amm-experiment);
    /// present only when the configuration has the section. Needs
    /// [true_motion] model = odometry and [MetricMap] (the grid's sections).
    std::optional<sim::LaserWorldConfig> laser;
    /// [sonar_processing]: pre-processing and SIFT of the side-scan blocks.
    sonar::ProcessingParams sonar_processing;
    /// [sonar_motion], [sonar_revisit]: amm-sonar-motion's block matching and revisit windows.
    sonar::OverlapMotionConfig sonar_motion;
    sonar::RevisitConfig sonar_revisit;

    /// Effective configuration as INI text, with `seed` as [simulation] seed.
    std::string effectiveIni(uint64_t seed) const;
};

/// The laser world's grid: [laser] map_file (relative to the configuration's
/// folder) loaded with [MetricMap] and [metric_map]. Throws InputError.
std::shared_ptr<const maps::MetricMap> loadLaserWorldMap(const ProjectConfig& cfg);

/// Loads `path`, applies `overrides` ("SECTION.KEY=VALUE"), reads every section.
/// Throws InputError naming file, section, key, value and expectation.
/// An empty `path` gives the defaults ("(defaults)" in messages) with the overrides.
/// Every app reads the whole configuration, so one INI file drives them all.
ProjectConfig loadProjectConfig(const std::string& path, const std::vector<std::string>& overrides);

/// The maps of a run: beacons for our range and range-bearing models, and
/// MRPT's metric maps ([MetricMap] filled from a map file) for everything MRPT
/// scores.
struct RunMaps
{
    io::BeaconMap beacons;
    std::shared_ptr<const maps::MetricMap> metric;  ///< null without [MetricMap]
};

/// Loads the maps of a run. With [MetricMap]: MRPT's maps filled from
/// `explicit_file`, else [localize] map_file, else map.gridmap.gz or
/// map.simplemap.gz beside `rawlog` (what amm-simulate writes for a laser
/// world). Otherwise the beacon map: `explicit_file` if given, else
/// [localize] map_file, else the configuration's own map section, else map.ini
/// beside `rawlog`. A file ending in .ini is read for MRPT's map section; any
/// other as a landmark text file (io::readLandmarkMap: MRPT's CBeaconMap /
/// CLandmarksMap text, or ID x y z); a grid or simplemap file without
/// [MetricMap] is refused. Throws InputError if none is found or it is
/// invalid, unless the configuration has [sonar_landmarks]: then the map is
/// empty when none is given.
RunMaps loadMap(const ProjectConfig& cfg, const std::string& explicit_file, const std::string& rawlog);

}  // namespace amm::app
