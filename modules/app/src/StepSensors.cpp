#include "amm/app/StepSensors.h"

namespace amm::app
{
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
