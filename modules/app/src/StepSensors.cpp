#include "amm/app/StepSensors.h"

#include <map>
#include <set>

#include <mrpt/obs/CObservation.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservation3DRangeScan.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationBearingRange.h>
#include <mrpt/obs/CObservationPointCloud.h>
#include <mrpt/obs/CObservationRange.h>

#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/sonar/CObservationSideScan.h"

namespace amm::app
{
namespace
{
/// "225 mrpt::obs::CObservation2DRangeScan, 3 amm::CObservationSideScan".
std::string describeCounts(const std::map<std::string, size_t>& counts)
{
    std::string s;
    for (const auto& [name, n] : counts) s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + name;
    return s.empty() ? "none" : s;
}
}  // namespace

void requireUsableObservations(const ProjectConfig& cfg, const RunMaps& maps, const data::Dataset& ds)
{
    const io::BeaconMap& map = maps.beacons;
    size_t ranges = 0, bearings = 0, unknown = 0, blocks = 0, scored = 0;
    std::map<std::string, size_t> others;
    std::set<int> unknownIds;
    for (const auto& s : ds.steps)
    {
        for (const auto& m : s.ranges) (map.indexOf(m.beacon_id) < 0 ? (unknownIds.insert(m.beacon_id), ++unknown) : ++ranges);
        for (const auto& m : s.bearings)
            (m.landmark_id < 0 || map.indexOf(m.landmark_id) < 0 ? (unknownIds.insert(m.landmark_id), ++unknown) : ++bearings);
        if (maps.metric)
            for (const auto& o : s.observations)
                if (maps.metric->canScore(*o.obs)) ++scored;
        for (const auto& o : s.other)
        {
            if (o && dynamic_cast<const amm::CObservationSideScan*>(o.get()))
                ++blocks;
            else if (o)
                ++others[o->GetRuntimeClass()->className];
        }
    }
    const size_t usable =
        (map.beacons.empty() ? 0 : ranges + bearings) + (cfg.sonar_landmarks ? blocks : 0) + scored;
    if (usable == 0)
    {
        std::map<std::string, size_t> held = others;
        if (ranges + bearings + unknown) held["range / range-bearing measurements"] = ranges + bearings + unknown;
        if (blocks) held["side-scan blocks"] = blocks;
        throw InputError(ds.source + ": no observations this configuration can use (the rawlog holds: " +
                         describeCounts(held) + "). Beacon ranges and range-bearing need a map with their IDs (" +
                         std::to_string(map.beacons.size()) + " beacons in the map), side-scan blocks [sonar_landmarks], laser scans MRPT's [MetricMap] sections and a map" +
                         (others.empty() ? std::string() : "; this program has no sensor model for the other types"));
    }
    const size_t measured = ranges + bearings + unknown;
    if (measured > 0 && unknown * 20 > measured)
    {
        std::string ids;
        for (int id : unknownIds)
        {
            if (ids.size() > 60)
            {
                ids += ", …";
                break;
            }
            ids += (ids.empty() ? "" : ", ") + std::to_string(id);
        }
        throw InputError(ds.source + ": " + std::to_string(unknown) + " of " + std::to_string(measured) +
                         " range / range-bearing measurements are to IDs the map does not have (" + ids +
                         "): wrong map for this rawlog? (at most 5 % are tolerated)");
    }
}

StepSensors::StepSensors(const ProjectConfig& cfg, const RunMaps& maps, std::shared_ptr<sonar::FeatureCache> features)
{
    if (!maps.beacons.beacons.empty())
    {
        ranges_.emplace(maps.beacons, cfg.sensors);
        bearings_.emplace(maps.beacons, cfg.sensors);
        all_.push_back(&*ranges_);
        all_.push_back(&*bearings_);
    }
    if (maps.metric)
    {
        metric_.emplace(maps.metric);
        all_.push_back(&*metric_);
    }
    if (cfg.sonar_landmarks)
    {
        if (!features) features = std::make_shared<sonar::FeatureCache>(cfg.sonar_processing);
        if (cfg.sonar_landmarks->revisit_fits)
        {
            revisits_.emplace(*cfg.sonar_landmarks, cfg.sonar_revisit, features);
            all_.push_back(&*revisits_);
        }
        if (cfg.sonar_landmarks->associate_keypoints)
        {
            landmarks_.emplace(*cfg.sonar_landmarks, std::move(features));
            all_.push_back(&*landmarks_);
        }
    }
}

const std::vector<filter::SensorModel*>& StepSensors::bind(const data::Step& s)
{
    if (ranges_) ranges_->setObservation(s.ranges, s.range_std_m);
    if (bearings_) bearings_->setObservation(s.bearings);
    if (metric_) metric_->setObservation(s.observations);
    // The DVL's velocities place each keypoint on the arc of its ping time
    // ([sonar_landmarks] needs [motion] model = velocity: ProjectConfig.cpp).
    const auto* u = std::get_if<motion::VelocityControl>(&s.u);
    if (landmarks_) landmarks_->setObservation(s.t, u ? *u : motion::VelocityControl{}, s.other);
    if (revisits_) revisits_->setObservation(s.t, u ? *u : motion::VelocityControl{}, s.other);
    return all_;
}

namespace
{
/// Observations only MRPT's maps weigh with (laser and other range scanners).
bool isScan(const mrpt::obs::CObservation& o)
{
    return dynamic_cast<const mrpt::obs::CObservation2DRangeScan*>(&o) ||
           dynamic_cast<const mrpt::obs::CObservation3DRangeScan*>(&o) ||
           dynamic_cast<const mrpt::obs::CObservationPointCloud*>(&o) ||
           dynamic_cast<const mrpt::obs::CObservationRange*>(&o);
}

/// What our own models take without MRPT's maps.
bool ourModelsTake(const ProjectConfig& cfg, const RunMaps& maps, const mrpt::obs::CObservation& o)
{
    const bool beacon = dynamic_cast<const mrpt::obs::CObservationBeaconRanges*>(&o) ||
                        dynamic_cast<const mrpt::obs::CObservationBearingRange*>(&o);
    return (beacon && !maps.beacons.beacons.empty()) ||
           (cfg.sonar_landmarks && dynamic_cast<const amm::CObservationSideScan*>(&o));
}

std::string labels(const std::vector<std::string>& v)
{
    std::string s;
    for (const auto& l : v) s += (s.empty() ? "" : " ") + l;
    return s;
}
}  // namespace

namespace
{
/// Without MRPT's maps: scans are refused when nothing else of the rawlog is
/// weighed (a laser rawlog), and left out with one warning when our own models
/// take other observations (e.g. a laser beside UWB beacons).
void checkWithoutMetricMap(const ProjectConfig& cfg, const RunMaps& maps, const data::Dataset& ds)
{
    const data::MrptObservation* firstScan = nullptr;
    size_t scans = 0, taken = 0;
    for (const auto& step : ds.steps)
        for (const auto& o : step.observations)
        {
            if (isScan(*o.obs))
            {
                if (!firstScan) firstScan = &o;
                ++scans;
            }
            else if (ourModelsTake(cfg, maps, *o.obs))
                ++taken;
        }
    if (!firstScan) return;
    const std::string what = ds.source + ": record " + std::to_string(firstScan->record) + ": " +
                             firstScan->obs->GetRuntimeClass()->className + " '" + firstScan->obs->sensorLabel + "': ";
    const std::string how = "MRPT's [" + std::string(maps::MetricMapConfig::kMrptSection) +
                            "] sections (those of your pf-localization INI) to " + cfg.path +
                            " and give the map with --map (.simplemap, .gridmap, image)";
    if (taken == 0) throw InputError(what + "no map is configured for it: add " + how);
    log::warn(ds.source + ": " + std::to_string(scans) + " laser or range scans (the first at record " +
              std::to_string(firstScan->record) + ", '" + firstScan->obs->sensorLabel +
              "') are not weighed: no map is configured for them; to use them add " + how);
}
}  // namespace

void StepSensors::checkCoverage(const ProjectConfig& cfg, const RunMaps& maps, const data::Dataset& ds)
{
    if (!cfg.metric_map) return checkWithoutMetricMap(cfg, maps, ds);
    const auto& mc = *cfg.metric_map;
    for (const auto& step : ds.steps)
        for (const auto& [obs, record] : step.observations)
        {
            if (mc.ignores(obs->sensorLabel)) continue;
            const std::string what = ds.source + ": record " + std::to_string(record) + ": " +
                                     obs->GetRuntimeClass()->className + " '" + obs->sensorLabel + "': ";
            const bool mapScores = maps.metric && maps.metric->canScore(*obs);
            if (mapScores && !mc.scores(obs->sensorLabel))
                throw InputError(what + "sensor label not covered by [" + std::string(maps::MetricMapConfig::kSection) +
                                 "] sensor_labels = " + labels(mc.sensor_labels) +
                                 " (add it there, or to ignore_labels to leave it out)");
            if (!mapScores && !ourModelsTake(cfg, maps, *obs))
                throw InputError(what + "no map of [" + std::string(maps::MetricMapConfig::kMrptSection) + "] (" +
                                 mc.describe() + ") scores it; list its label in [" + maps::MetricMapConfig::kSection +
                                 "] ignore_labels to leave it out");
        }
}

size_t StepSensors::rejected() const
{
    return (ranges_ ? ranges_->counts().rejected : 0) + (bearings_ ? bearings_->counts().rejected : 0);
}

size_t StepSensors::unknownIds() const
{
    return (ranges_ ? ranges_->counts().unknown_ids : 0) + (bearings_ ? bearings_->counts().unknown_ids : 0);
}

}  // namespace amm::app
