#include "amm/app/ProjectConfig.h"

#include <filesystem>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/io/MrptText.h"

namespace fs = std::filesystem;

namespace amm::app
{
void LocalizeConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const LocalizeConfig before = *this;
    try
    {
        ini.claimSection(s);
        map_file = ini.getString(s, "map_file", map_file);
        truth_origin_x_m = ini.getDouble(s, "truth_origin_x_m", truth_origin_x_m);
        truth_origin_y_m = ini.getDouble(s, "truth_origin_y_m", truth_origin_y_m);
        truth_origin_yaw_deg = ini.getDouble(s, "truth_origin_yaw_deg", truth_origin_yaw_deg);
        truth_frame_offset = ini.getInt(s, "truth_frame_offset", truth_frame_offset);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void LocalizeConfig::toIni(config::IniWriter& w, const std::string& s) const
{
    w.set(s, "map_file", map_file);
    w.set(s, "truth_origin_x_m", truth_origin_x_m);
    w.set(s, "truth_origin_y_m", truth_origin_y_m);
    w.set(s, "truth_origin_yaw_deg", truth_origin_yaw_deg);
    w.set(s, "truth_frame_offset", truth_frame_offset);
}

void LocalizeConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    check.range("truth_origin_x_m", truth_origin_x_m, config::Bounds::any());
    check.range("truth_origin_y_m", truth_origin_y_m, config::Bounds::any());
    check.range("truth_origin_yaw_deg", truth_origin_yaw_deg, config::Bounds::closed(-360, 360));
}

ProjectConfig loadProjectConfig(const std::string& path, const std::vector<std::string>& overrides)
{
    config::IniReader ini = path.empty() ? config::IniReader::fromText("", "(defaults)") : config::IniReader(path);
    for (const auto& o : overrides) ini.applyOverride(o);
    ProjectConfig c;
    c.path = path;
    c.sim.fromIni(ini);
    c.motion.fromIni(ini);
    c.filter.fromIni(ini);
    c.sensors.fromIni(ini);
    c.smoother.fromIni(ini);
    c.em.fromIni(ini);
    if (c.em.learn_range_noise && c.sensors.range_outlier_probability > 0)
        throw InputError(path + ": [em] learn_range_noise = true needs [sensors] range_outlier_probability = 0 "
                                "(the learned std is the Gaussian range model's)");
    if (c.em.learn_range_noise && c.sensors.range_std_from_observation)
        throw InputError(path + ": [em] learn_range_noise = true needs [sensors] range_std_from_observation = "
                                "false (the filter would weigh with the rawlog's stated std, not the learned one)");
    c.mstep.fromIni(ini);
    c.localize.fromIni(ini);
    if (ini.hasSection(sonar::SonarSimConfig::kSection))
    {
        sonar::SonarSimConfig sc;
        sc.fromIni(ini);
        c.sonar = sc;
    }
    if (ini.hasSection(sonar::LandmarkConfig::kSection))
    {
        sonar::LandmarkConfig lc;
        lc.fromIni(ini);
        if (!c.motion.isVelocity())
            throw InputError(path + ": [sonar_landmarks] needs [motion] model = velocity (the keypoints' ping "
                                 "times are placed on the arcs of the DVL's velocities), not model = " +
                                 std::string(c.motion.modelName()));
        c.sonar_landmarks = lc;
    }
    c.sonar_processing.fromIni(ini);
    c.sonar_motion.fromIni(ini);
    c.sonar_revisit.fromIni(ini);
    if (ini.hasSection(sim::LaserWorldConfig::kSection))
    {
        sim::LaserWorldConfig lc;
        lc.fromIni(ini);
        if (!c.sim.odometryTruth())
            throw InputError(path + ": [laser] needs [true_motion] model = odometry (the laser world's robot is driven "
                                    "by its odometry)");
        if (!ini.hasSection(maps::MetricMapConfig::kMrptSection))
            throw InputError(path + ": [laser] needs [MetricMap] (an occupancy grid to load map_file into and to "
                                    "score the scans on)");
        c.laser = lc;
    }
    if (ini.hasSection(maps::MetricMapConfig::kMrptSection) || ini.hasSection(maps::MetricMapConfig::kSection))
    {
        // MRPT's own maps: every MetricMap* section is MRPT's (read by MRPT).
        maps::MetricMapConfig mc;
        mc.fromIni(ini);
        c.metric_map = mc;
    }
    else
    {
        if (ini.hasSection(io::BeaconMap::kSection))
        {
            io::BeaconMap m;
            m.fromIni(ini);
            c.inline_map = m;
        }
        // MRPT map options that pf-localization configs carry beside the beacons.
        ini.claimSectionPrefix("MetricMap_landmarksMap_00_likelihoodOpts");
        ini.claimSectionPrefix("MetricMap_landmarksMap_00_insertOpts");
    }
    // MRPT's odometry-noise sections amm-calibrate writes beside [motion]
    // (learned_motion.ini), so that file can be pasted whole.
    ini.claimSectionPrefix("DummyOdometryParams");
    ini.claimSectionPrefix("mrpt_mm");
    ini.checkUnknown();
    return c;
}

namespace
{
/// A map file named in the configuration is relative to the configuration's folder.
std::string configRelative(const ProjectConfig& cfg, const std::string& f)
{
    fs::path p = f;
    if (p.is_relative()) p = fs::path(cfg.path).parent_path() / p;
    return p.string();
}
}  // namespace

std::string ProjectConfig::effectiveIni(uint64_t seed) const
{
    config::IniWriter w;
    sim::SimConfig s = sim;
    s.seed = seed;
    s.toIni(w);
    motion.toIni(w);
    filter.toIni(w);
    sensors.toIni(w);
    smoother.toIni(w);
    em.toIni(w);
    mstep.toIni(w);
    localize.toIni(w);
    if (inline_map) inline_map->toIni(w);
    if (metric_map) metric_map->toIni(w);
    if (sonar) sonar->toIni(w);
    if (sonar_landmarks) sonar_landmarks->toIni(w);
    if (laser)
    {
        // The map as an absolute path: config.ini lives in the output folder.
        sim::LaserWorldConfig l = *laser;
        l.map_file = fs::absolute(configRelative(*this, l.map_file)).lexically_normal().string();
        l.toIni(w);
    }
    if (sonar || sonar_landmarks) sonar_processing.toIni(w);
    return "# Effective configuration of this run (defaults included)\n\n" + w.str();
}

namespace
{

std::shared_ptr<const maps::MetricMap> loadMetricMap(const ProjectConfig& cfg, const std::string& explicit_file,
                                                     const std::string& rawlog)
{
    std::string file = explicit_file;
    if (file.empty() && !cfg.localize.map_file.empty()) file = configRelative(cfg, cfg.localize.map_file);
    for (const char* beside : {"map.gridmap.gz", "map.simplemap.gz"})
        if (file.empty() && !rawlog.empty() && fs::exists(fs::path(rawlog).parent_path() / beside))
            file = (fs::path(rawlog).parent_path() / beside).string();
    if (file.empty())
        throw InputError(cfg.path + ": [" + std::string(maps::MetricMapConfig::kMrptSection) +
                         "] is configured but no map file is given: --map FILE or [localize] map_file (a .simplemap, "
                         ".gridmap, ROS .yaml or image), or map.gridmap.gz beside the rawlog");
    auto m = maps::MetricMap::load(*cfg.metric_map, file);
    log::info("map " + file + ": " + m->describe() + "; scored with " + cfg.metric_map->describe());
    return m;
}

io::BeaconMap beaconMapFromFile(const ProjectConfig& cfg, const std::string& f)
{
    if (maps::mapFileKind(f) != maps::MapFileKind::Unknown)
        throw InputError(f + ": a " + std::string(maps::mapFileKindName(maps::mapFileKind(f))) +
                         " map needs MRPT's map sections: add [" + maps::MetricMapConfig::kMrptSection +
                         "] (e.g. the [MetricMap*] sections of a pf-localization INI) to " + cfg.path);
    if (fs::path(f).extension() != ".ini") return io::readLandmarkMap(f);
    config::IniReader ini(f);
    io::BeaconMap m;
    m.fromIni(ini);
    ini.claimSectionPrefix("");  // a map file may carry other MRPT sections
    return m;
}
}  // namespace

std::shared_ptr<const maps::MetricMap> loadLaserWorldMap(const ProjectConfig& cfg)
{
    if (!cfg.laser || !cfg.metric_map) throw InputError(cfg.path + ": no [laser] world with [MetricMap] maps");
    return maps::MetricMap::load(*cfg.metric_map, configRelative(cfg, cfg.laser->map_file));
}

RunMaps loadMap(const ProjectConfig& cfg, const std::string& explicit_file, const std::string& rawlog)
{
    RunMaps r;
    if (cfg.metric_map)
    {
        r.metric = loadMetricMap(cfg, explicit_file, rawlog);
        return r;
    }
    if (!explicit_file.empty())
        r.beacons = beaconMapFromFile(cfg, explicit_file);
    else if (!cfg.localize.map_file.empty())
        r.beacons = beaconMapFromFile(cfg, configRelative(cfg, cfg.localize.map_file));
    else if (cfg.inline_map)
        r.beacons = *cfg.inline_map;
    else if (const fs::path beside = fs::path(rawlog).parent_path() / "map.ini"; !rawlog.empty() && fs::exists(beside))
        r.beacons = beaconMapFromFile(cfg, beside.string());
    else if (!cfg.sonar_landmarks)  // sonar landmarks alone need no map
        throw InputError(cfg.path + ": no landmark map: give --map FILE, [localize] map_file, a [" +
                         std::string(io::BeaconMap::kSection) + "] section, or a map.ini beside the rawlog");
    return r;
}

}  // namespace amm::app
