// The sensor models of a run and, at each step, the handing over of that
// step's observations to them (the one place that knows which observation
// type goes to which sensor model): ranges to the beacon-range model,
// range-bearing to the landmark model, side-scan blocks to the sonar
// landmark map, and every observation MRPT's metric maps score (laser scans,
// …) to the metric-map model. The filter only sees filter::SensorModel.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "amm/app/ProjectConfig.h"
#include "amm/data/Dataset.h"
#include "amm/filter/SensorModel.h"
#include "amm/sensors/MetricMapSensor.h"
#include "amm/sensors/RangeSensors.h"
#include "amm/sonar/DynamicLandmarkMap.h"
#include "amm/sonar/RevisitSensor.h"

namespace amm::app
{
/// Refuses a dataset that gives the configured sensor models nothing to use
/// (InputError naming the file, with the counts of what it holds per type and
/// what each would need; observations MRPT's maps score count as usable), and one where more than 5 % of the range or
/// range-bearing measurements are to IDs the map does not have.
void requireUsableObservations(const ProjectConfig& cfg, const RunMaps& maps, const data::Dataset& ds);

class StepSensors
{
   public:
    /// The beacon models when the map has beacons; the metric-map model with
    /// MRPT's maps; the sonar landmark map with [sonar_landmarks] (`features`
    /// shared between runs over one dataset, so SIFT runs once per block; made
    /// if null).
    StepSensors(const ProjectConfig& cfg, const RunMaps& maps, std::shared_ptr<sonar::FeatureCache> features = {});

    /// Refuses a dataset with observations no sensor model of the run would
    /// weigh with: without [MetricMap], laser scans (and the other
    /// observations only MRPT's maps score) when nothing else of the dataset
    /// is weighed (a laser rawlog), with one warning when our models take
    /// other observations (a laser beside UWB beacons); with it, every observation whose
    /// label [metric_map] does not ignore must be one the maps score, under a
    /// label sensor_labels covers (beacon ranges and bearings may go to the
    /// beacon models, side-scan blocks to [sonar_landmarks]). Throws InputError
    /// "RAWLOG: record K: CLASS 'LABEL': …" naming the key to change.
    static void checkCoverage(const ProjectConfig& cfg, const RunMaps& maps, const data::Dataset& ds);

    /// Hands step s's observations to the sensor models; returns the models to
    /// weigh the particles with (every model, also those without an observation
    /// at this step: the sonar map follows the particles at every step).
    const std::vector<filter::SensorModel*>& bind(const data::Step& s);

    /// Measurements skipped by the outlier gate, and to IDs missing from the map.
    size_t rejected() const;
    size_t unknownIds() const;
    const sonar::DynamicLandmarkMap* landmarks() const { return landmarks_ ? &*landmarks_ : nullptr; }
    sonar::DynamicLandmarkMap* landmarks() { return landmarks_ ? &*landmarks_ : nullptr; }
    /// The revisit fits ([sonar_landmarks] revisit_fits; null without).
    const sonar::RevisitSensor* revisits() const { return revisits_ ? &*revisits_ : nullptr; }
    /// The beacon-range model (null when the map has no beacons).
    sensors::BeaconRangeSensor* ranges() { return ranges_ ? &*ranges_ : nullptr; }
    /// The range-bearing model (null when the map has no beacons).
    sensors::RangeBearingSensor* bearings() { return bearings_ ? &*bearings_ : nullptr; }
    /// Observations the metric maps weighed with (0 without [MetricMap]).
    size_t mapObservations() const { return metric_ ? metric_->counts().scored : 0; }

   private:
    std::optional<sensors::BeaconRangeSensor> ranges_;
    std::optional<sensors::RangeBearingSensor> bearings_;
    std::optional<sonar::DynamicLandmarkMap> landmarks_;
    std::optional<sonar::RevisitSensor> revisits_;
    std::optional<sensors::MetricMapSensor> metric_;
    std::vector<filter::SensorModel*> all_;
};

}  // namespace amm::app
