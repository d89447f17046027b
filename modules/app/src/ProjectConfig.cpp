#include "amm/app/ProjectConfig.h"

#include <filesystem>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/io/MrptText.h"

namespace fs = std::filesystem;

namespace amm::app
{
ProjectConfig loadProjectConfig(const std::string& path, const std::vector<std::string>& overrides)
{
    config::IniReader ini(path);
    for (const auto& o : overrides) ini.applyOverride(o);
    ProjectConfig c;
    c.path = path;
    c.sim.fromIni(ini);
    c.motion.fromIni(ini, "motion");
    c.filter.fromIni(ini);
    c.smoother.fromIni(ini);
    c.em.fromIni(ini);
    c.mstep.fromIni(ini);
    ini.claimSection(LocalizeConfig::kSection);
    c.localize.map_file = ini.getString(LocalizeConfig::kSection, "map_file", "");
    c.localize.truth_origin_x_m = ini.getDouble(LocalizeConfig::kSection, "truth_origin_x_m", 0.0);
    c.localize.truth_origin_y_m = ini.getDouble(LocalizeConfig::kSection, "truth_origin_y_m", 0.0);
    c.localize.truth_origin_yaw_deg = ini.getDouble(LocalizeConfig::kSection, "truth_origin_yaw_deg", 0.0);
    c.localize.truth_frame_offset = ini.getInt(LocalizeConfig::kSection, "truth_frame_offset", 0);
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
        if (c.motion.model != motion::MotionModel::Velocity)
            throw InputError(path + ": [sonar_landmarks] needs [motion] model = velocity (the keypoints' ping "
                                 "times are placed on the arcs of the DVL's velocities), not model = " +
                                 std::string(motion::motionModelName(c.motion.model)));
        c.sonar_landmarks = lc;
    }
    c.sonar_processing.fromIni(ini);
    if (ini.hasSection(io::BeaconMap::kSection))
    {
        io::BeaconMap m;
        m.fromIni(ini);
        c.inline_map = m;
    }
    // MRPT map options that pf-localization configs carry beside the beacons.
    ini.claimSectionPrefix("MetricMap_landmarksMap_00_likelihoodOpts");
    ini.claimSectionPrefix("MetricMap_landmarksMap_00_insertOpts");
    // MRPT's odometry-noise sections amm-calibrate writes beside [motion]
    // (learned_motion.ini), so that file can be pasted whole.
    ini.claimSectionPrefix("DummyOdometryParams");
    ini.claimSectionPrefix("mrpt_mm");
    ini.checkUnknown();
    return c;
}

std::string ProjectConfig::effectiveIni(uint64_t seed) const
{
    config::IniWriter w;
    sim::SimConfig s = sim;
    s.seed = seed;
    s.toIni(w);
    motion.toIni(w, "motion");
    filter.toIni(w);
    smoother.toIni(w);
    em.toIni(w);
    mstep.toIni(w);
    w.set(LocalizeConfig::kSection, "map_file", localize.map_file);
    w.set(LocalizeConfig::kSection, "truth_origin_x_m", localize.truth_origin_x_m);
    w.set(LocalizeConfig::kSection, "truth_origin_y_m", localize.truth_origin_y_m);
    w.set(LocalizeConfig::kSection, "truth_origin_yaw_deg", localize.truth_origin_yaw_deg);
    w.set(LocalizeConfig::kSection, "truth_frame_offset", localize.truth_frame_offset);
    if (inline_map) inline_map->toIni(w);
    if (sonar) sonar->toIni(w);
    if (sonar_landmarks) sonar_landmarks->toIni(w);
    if (sonar || sonar_landmarks) sonar_processing.toIni(w);
    return "# Effective configuration of this run (defaults included)\n\n" + w.str();
}

io::BeaconMap loadMap(const ProjectConfig& cfg, const std::string& explicit_file, const std::string& rawlog)
{
    auto fromFile = [](const std::string& f) {
        if (fs::path(f).extension() != ".ini") return io::readLandmarkMap(f);
        config::IniReader ini(f);
        io::BeaconMap m;
        m.fromIni(ini);
        ini.claimSectionPrefix("");  // a map file may carry other MRPT sections
        return m;
    };
    if (!explicit_file.empty()) return fromFile(explicit_file);
    if (!cfg.localize.map_file.empty())
    {
        fs::path p = cfg.localize.map_file;
        if (p.is_relative()) p = fs::path(cfg.path).parent_path() / p;
        return fromFile(p.string());
    }
    if (cfg.inline_map) return *cfg.inline_map;
    const fs::path beside = fs::path(rawlog).parent_path() / "map.ini";
    if (!rawlog.empty() && fs::exists(beside)) return fromFile(beside.string());
    if (cfg.sonar_landmarks) return io::BeaconMap{};  // sonar landmarks alone
    throw InputError(cfg.path + ": no landmark map: give --map FILE, [localize] map_file, a [" +
                         std::string(io::BeaconMap::kSection) + "] section, or a map.ini beside the rawlog");
}

}  // namespace amm::app
