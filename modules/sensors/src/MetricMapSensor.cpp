#include "amm/sensors/MetricMapSensor.h"

#include <mrpt/obs/CObservation.h>

namespace amm::sensors
{
MetricMapSensor::MetricMapSensor(std::shared_ptr<const maps::MetricMap> map) : map_(std::move(map)) {}

void MetricMapSensor::setObservation(const std::vector<data::MrptObservation>& observations)
{
    obs_.clear();
    for (const auto& o : observations)
    {
        if (map_->config().scores(o.obs->sensorLabel) && map_->canScore(*o.obs))
            obs_.push_back(o.obs);
        else
            ++counts_.ignored;
    }
}

bool MetricMapSensor::addLogLikelihood(const filter::ParticleView& view, double* loglik)
{
    const size_t N = view.particles.size();
    const double* x = view.particles.x.data();
    const double* y = view.particles.y.data();
    const double* yaw = view.particles.yaw.data();
    for (const auto& o : obs_)
        for (size_t i = 0; i < N; ++i) loglik[i] += map_->logLikelihood(*o, x[i], y[i], yaw[i]);
    counts_.scored += obs_.size();
    const bool any = !obs_.empty();
    obs_.clear();
    return any;
}

}  // namespace amm::sensors
