// Sensor models for known maps of beacons or landmarks (docs/filter-and-smoothers.md#sensor-models):
// ranges to beacons (mrpt::obs::CObservationBeaconRanges) and range–bearing
// to landmarks (CObservationBearingRange). Each holds the observation of the
// coming step (set by the caller) and weighs the particles with it.
//
// Glossary
//   r, r̂(x)        measured range and the range from particle x to the beacon
//                  (3-D: the beacon's height z counts; range–bearing is planar)
//   σ_r, σ_b        range and bearing noise std
//   ε, span         robust range model: p(r | x) = (1 − ε)·N(r; r̂(x), σ_r²) + ε/span
//                   (p_rand of Thrun et al. 2005, §6.3); ε = 0 is the Gaussian
// Outlier gate: a measurement whose residual exceeds 1000 σ at every particle
// (or is not finite) is skipped and counted; otherwise one such value would
// put all the weight on the particle least far from it (a collapse, not a
// rejection). The gate is far beyond any plausible error.
// Threads: BeaconRangeSensor weighs the particles in the filter's chunks
// (filter::ParticleView::forChunks, [filter] threads); RangeBearingSensor on
// the calling thread.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/filter/SensorModel.h"
#include "amm/io/BeaconMap.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::sensors
{
/// [sensors]: noise of the range and range–bearing sensor models.
struct RangeSensorConfig
{
    static constexpr const char* kSection = "sensors";
    /// Range likelihood std [m]; used unless range_std_from_observation.
    double range_std_m = 2.0;
    /// Use the std stated in each CObservationBeaconRanges instead (when > 0).
    bool range_std_from_observation = false;
    /// ε ∈ [0, 1): probability that a range is an outlier, uniform over
    /// range_outlier_span_m. 0 = pure Gaussian (the thesis). Non-line-of-sight
    /// UWB ranges need it.
    double range_outlier_probability = 0.0;
    double range_outlier_span_m = 20.0;
    /// Bearing std of CObservationBearingRange [deg].
    double bearing_std_deg = 2.0;

    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where = "RangeSensorConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// What a sensor model did over a run, for summaries.
struct SensorCounts
{
    size_t measurements = 0;  ///< measurements weighed with
    size_t rejected = 0;      ///< skipped by the outlier gate
    size_t unknown_ids = 0;   ///< to a beacon or landmark missing from the map
};

/// Ranges to the beacons of a known map.
class BeaconRangeSensor : public filter::SensorModel
{
   public:
    BeaconRangeSensor(io::BeaconMap map, RangeSensorConfig cfg);
    /// The ranges of the coming step and the sensor's stated std (0: unknown).
    void setObservation(const std::vector<data::RangeMeasurement>& ranges, double stated_std_m);
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override;
    const SensorCounts& counts() const { return counts_; }
    /// The range std to weigh with from now on ([em] learn_range_noise); > 0.
    void setRangeStd(double std_m);
    double rangeStd() const { return cfg_.range_std_m; }
    /// Adds to (sum_sq, count) the squared residuals r − |(x, y, 0) − beacon| of
    /// `ranges` seen from (x, y); measurements to unknown beacons are skipped.
    void addSquaredResiduals(const std::vector<data::RangeMeasurement>& ranges, double x, double y, double& sum_sq,
                             size_t& count) const;

   private:
    /// Adds one range's log-likelihood; false (restored) if the gate rejects it.
    bool addRange(const io::Beacon& b, double r, double kr, const filter::ParticleView& view, double* loglik);

    io::BeaconMap map_;
    RangeSensorConfig cfg_;
    std::vector<data::RangeMeasurement> ranges_;
    double stated_std_ = 0;
    std::vector<double> saved_;
    std::vector<double> chunk_best_;  ///< the best term of each chunk of particles
    SensorCounts counts_;
};

/// Range and bearing to the landmarks of a known map.
class RangeBearingSensor : public filter::SensorModel
{
   public:
    RangeBearingSensor(io::BeaconMap map, RangeSensorConfig cfg);
    void setObservation(const std::vector<data::BearingRangeMeasurement>& m) { meas_ = m; }
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override;
    const SensorCounts& counts() const { return counts_; }
    /// The range std [m] and bearing std [deg] to weigh with from now on
    /// ([em] learn_range_noise, learn_bearing_noise); > 0.
    void setRangeStd(double std_m);
    void setBearingStd(double std_deg);
    double rangeStd() const { return cfg_.range_std_m; }
    double bearingStd() const { return cfg_.bearing_std_deg; }
    /// Adds the squared residuals of the measurements `m` seen from pose
    /// (x, y, yaw): r − |landmark − (x, y)| [m²] to range_sq and the wrapped
    /// bearing residual [deg²] to bearing_sq, one count per measurement (each
    /// has both); measurements to unknown landmarks are skipped. The outlier
    /// gate of addLogLikelihood (1000 σ) is not applied: a gated measurement
    /// would count here, which at that distance never happens in practice.
    void addSquaredResiduals(const std::vector<data::BearingRangeMeasurement>& m, double x, double y, double yaw,
                             double& range_sq, double& bearing_sq, size_t& count) const;

   private:
    io::BeaconMap map_;
    RangeSensorConfig cfg_;
    std::vector<data::BearingRangeMeasurement> meas_;
    std::vector<double> term_;
    SensorCounts counts_;
};

}  // namespace amm::sensors
