// Any observation MRPT's metric maps score, as a sensor model
// (docs/laser.md): laser scans on an occupancy grid with each of its
// likelihood methods (likelihood field LF_Trun / LF_II, ray tracing (beam
// model), mean information, consensus, …, with LF_decimation and the other
// options of [MetricMap_occupancyGrid_NN_likelihoodOpts]), point maps,
// beacon and landmark maps, through mrpt::maps::CMultiMetricMap.
//
//   log g(y_t | x_t^i) = Σ_obs  CMetricMap::computeObservationLikelihood(obs, x_t^i)
//
// summed over the maps that can score each observation, with the sensor pose
// on the robot taken from the observation (CObservation::sensorPose) — the
// same call pf-localization's CMonteCarloLocalization2D makes per particle,
// so the two filters weigh a particle identically. The cost is MRPT's: the
// loop over particles adds one call and one addition per particle.
// Threads: it weighs every particle on the calling thread whatever [filter]
// threads says. MRPT 2.5's likelihoods are not safe to call at once on one map
// and observation: they fill mutable caches (the observation's points map built
// on first use, COccupancyGridMap2D's precomputed likelihood and its
// likelihoodOutputs, the beam model's simulated scan), with no lock.
#pragma once

#include <memory>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/filter/SensorModel.h"
#include "amm/maps/MetricMap.h"

namespace amm::sensors
{
/// What the sensor did over a run, for summaries.
struct MetricMapCounts
{
    size_t scored = 0;   ///< observations weighed with
    size_t ignored = 0;  ///< observations left out by [metric_map] labels or that no map scores
};

class MetricMapSensor : public filter::SensorModel
{
   public:
    explicit MetricMapSensor(std::shared_ptr<const maps::MetricMap> map);
    /// The observations of the coming step; those of scored labels that some
    /// map can score are kept.
    void setObservation(const std::vector<data::MrptObservation>& observations);
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override;
    const MetricMapCounts& counts() const { return counts_; }
    const maps::MetricMap& map() const { return *map_; }

   private:
    std::shared_ptr<const maps::MetricMap> map_;
    std::vector<std::shared_ptr<const mrpt::obs::CObservation>> obs_;
    MetricMapCounts counts_;
};

}  // namespace amm::sensors
