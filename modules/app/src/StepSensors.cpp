#include "amm/app/StepSensors.h"

#include <map>
#include <set>

#include "amm/config/InputError.h"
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

void requireUsableObservations(const ProjectConfig& cfg, const io::BeaconMap& map, const data::Dataset& ds)
{
    size_t ranges = 0, bearings = 0, unknown = 0, blocks = 0;
    std::map<std::string, size_t> others;
    std::set<int> unknownIds;
    for (const auto& s : ds.steps)
    {
        for (const auto& m : s.ranges) (map.indexOf(m.beacon_id) < 0 ? (unknownIds.insert(m.beacon_id), ++unknown) : ++ranges);
        for (const auto& m : s.bearings)
            (m.landmark_id < 0 || map.indexOf(m.landmark_id) < 0 ? (unknownIds.insert(m.landmark_id), ++unknown) : ++bearings);
        for (const auto& o : s.other)
        {
            if (o && dynamic_cast<const amm::CObservationSideScan*>(o.get()))
                ++blocks;
            else if (o)
                ++others[o->GetRuntimeClass()->className];
        }
    }
    const size_t usable = (map.beacons.empty() ? 0 : ranges + bearings) + (cfg.sonar_landmarks ? blocks : 0);
    if (usable == 0)
    {
        std::map<std::string, size_t> held = others;
        if (ranges + bearings + unknown) held["range / range-bearing measurements"] = ranges + bearings + unknown;
        if (blocks) held["side-scan blocks"] = blocks;
        throw InputError(ds.source + ": no observations this configuration can use (the rawlog holds: " +
                         describeCounts(held) + "). Beacon ranges and range-bearing need a map with their IDs (" +
                         std::to_string(map.beacons.size()) + " beacons in the map), side-scan blocks [sonar_landmarks]" +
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

StepSensors::StepSensors(const ProjectConfig& cfg, const io::BeaconMap& map,
                         std::shared_ptr<sonar::FeatureCache> features)
{
    if (!map.beacons.empty())
    {
        ranges_.emplace(map, cfg.sensors);
        bearings_.emplace(map, cfg.sensors);
        all_.push_back(&*ranges_);
        all_.push_back(&*bearings_);
    }
    if (cfg.sonar_landmarks)
    {
        if (!features) features = std::make_shared<sonar::FeatureCache>(cfg.sonar_processing);
        landmarks_.emplace(*cfg.sonar_landmarks, std::move(features));
        all_.push_back(&*landmarks_);
    }
}

const std::vector<filter::SensorModel*>& StepSensors::bind(const data::Step& s)
{
    if (ranges_) ranges_->setObservation(s.ranges, s.range_std_m);
    if (bearings_) bearings_->setObservation(s.bearings);
    if (landmarks_)
    {
        // The DVL's velocities place each keypoint on the arc of its ping time
        // ([sonar_landmarks] needs [motion] model = velocity: ProjectConfig.cpp).
        const auto* u = std::get_if<motion::VelocityControl>(&s.u);
        landmarks_->setObservation(s.t, u ? *u : motion::VelocityControl{}, s.other);
    }
    return all_;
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
