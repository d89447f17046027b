// Test support: the particle filter stepped through a dataset with the beacon
// range sensor model (what app::StepSensors does for the apps, without the app
// layer): each step's ranges are handed to the sensor model, then the filter
// steps with the step's control for its motion model.
#pragma once

#include <functional>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/io/BeaconMap.h"
#include "amm/sensors/RangeSensors.h"

namespace amm::test
{
/// Steps `pf` through steps [first, last) of `ds` (last = 0: to the end);
/// `after(k, stats)` runs after step k. Returns the per-step statistics.
template <class Motion>
std::vector<filter::StepStats> stepThrough(
    const data::Dataset& ds, sensors::BeaconRangeSensor& ranges, filter::ParticleFilter<Motion>& pf,
    size_t first = 0, size_t last = 0,
    const std::function<void(size_t, const filter::StepStats&)>& after = {})
{
    if (last == 0 || last > ds.steps.size()) last = ds.steps.size();
    std::vector<filter::StepStats> stats;
    std::vector<filter::SensorModel*> sensors{&ranges};
    for (size_t k = first; k < last; ++k)
    {
        const data::Step& s = ds.steps[k];
        ranges.setObservation(s.ranges, s.range_std_m);
        stats.push_back(pf.step(data::controlOf<typename Motion::Control>(s, k, ds.source), sensors));
        if (after) after(k, stats.back());
    }
    return stats;
}

/// The same with a sensor model of its own (range std `range_std_m`).
template <class Motion>
std::vector<filter::StepStats> stepThrough(const data::Dataset& ds, const io::BeaconMap& map, double range_std_m,
                                           filter::ParticleFilter<Motion>& pf)
{
    sensors::RangeSensorConfig rc;
    rc.range_std_m = range_std_m;
    sensors::BeaconRangeSensor ranges(map, rc);
    return stepThrough(ds, ranges, pf);
}

}  // namespace amm::test
