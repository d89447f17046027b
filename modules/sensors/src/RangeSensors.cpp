#include "amm/sensors/RangeSensors.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "amm/config/IniReader.h"
#include "amm/core/Log.h"
#include "amm/core/Math.h"

namespace amm::sensors
{
namespace
{
constexpr double kOutlierGate = 1000.0;  ///< [σ]
constexpr double kMinTerm = -0.5 * kOutlierGate * kOutlierGate;

/// Counts a measurement the gate rejected and warns for the first ten.
void reject(SensorCounts& counts, size_t step, const char* kind, int id, double value)
{
    if (counts.rejected++ < 10)
        log::warn("step " + std::to_string(step) + ": " + kind + " measurement to landmark " + std::to_string(id) +
                  " (" + config::formatDouble(value) + " m) is more than " + config::formatDouble(kOutlierGate) +
                  " standard deviations from every particle; skipped");
}
}  // namespace

void RangeSensorConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const RangeSensorConfig before = *this;
    try
    {
        ini.claimSection(s);
        range_std_m = ini.getDouble(s, "range_std_m", range_std_m);
        range_std_from_observation = ini.getBool(s, "range_std_from_observation", range_std_from_observation);
        range_outlier_probability = ini.getDouble(s, "range_outlier_probability", range_outlier_probability);
        range_outlier_span_m = ini.getDouble(s, "range_outlier_span_m", range_outlier_span_m);
        bearing_std_deg = ini.getDouble(s, "bearing_std_deg", bearing_std_deg);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void RangeSensorConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "range_std_m", range_std_m);
    o.set(s, "range_std_from_observation", range_std_from_observation);
    o.set(s, "range_outlier_probability", range_outlier_probability);
    o.set(s, "range_outlier_span_m", range_outlier_span_m);
    o.set(s, "bearing_std_deg", bearing_std_deg);
}

void RangeSensorConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    using config::Bounds;
    const config::FieldCheck check(where, s, ini);
    check.range("range_std_m", range_std_m, Bounds::gt(0));
    check.range("range_outlier_probability", range_outlier_probability, Bounds{0.0, 1.0, false, true});
    check.range("range_outlier_span_m", range_outlier_span_m, Bounds::gt(0));
    check.range("bearing_std_deg", bearing_std_deg, Bounds::gt(0));
}

BeaconRangeSensor::BeaconRangeSensor(io::BeaconMap map, RangeSensorConfig cfg) : map_(std::move(map)), cfg_(cfg)
{
    cfg_.validate();
}

void BeaconRangeSensor::setObservation(const std::vector<data::RangeMeasurement>& ranges, double stated_std_m)
{
    ranges_ = ranges;
    stated_std_ = stated_std_m;
}

bool BeaconRangeSensor::addRange(const io::Beacon& b, double r, double kr, const filter::ParticleView& view,
                                 double* ll)
{
    const size_t N = view.particles.size();
    const double* px = view.particles.x.data();
    const double* py = view.particles.y.data();
    const double bz2 = b.z * b.z;
    // Added in place (one pass); undone in the rare case the gate rejects it.
    saved_.resize(N);
    double* t = saved_.data();
    chunk_best_.assign(filter::ChunkPool::chunks(N), kNegInf);
    view.forChunks([&](size_t c, size_t begin, size_t end) {
        double best = kNegInf;
        for (size_t i = begin; i < end; ++i)
        {
            const double dx = px[i] - b.x, dy = py[i] - b.y;
            const double e = std::sqrt(dx * dx + dy * dy + bz2) - r;
            const double ti = -kr * e * e;
            t[i] = ll[i];
            ll[i] += ti;
            best = ti > best ? ti : best;  // NaN never counts
        }
        chunk_best_[c] = best;
    });
    double best = kNegInf;
    for (const double cb : chunk_best_) best = cb > best ? cb : best;
    if (best < kMinTerm)
    {
        std::copy(t, t + N, ll);
        reject(counts_, view.step, "range", b.id, r);
        return false;
    }
    const double eps = cfg_.range_outlier_probability;
    if (eps > 0)
    {
        // Robust form: (1 − ε)·N(e; 0, σ²) + ε/span. Relative to the
        // Gaussian's kernel exp(−k e²): log(1 + c·exp(k e²)) with
        // c = ε/span · σ√(2π)/(1 − ε), i.e. log(exp(−k e²) + c) + k e².
        const double std = std::sqrt(0.5 / kr);
        const double log_c = std::log(eps / cfg_.range_outlier_span_m * std * std::sqrt(2 * kPi) / (1 - eps));
        view.forChunks([&](size_t, size_t begin, size_t end) {
            for (size_t i = begin; i < end; ++i) ll[i] = t[i] + logAddExp(ll[i] - t[i], log_c);
        });
    }
    return true;
}

bool BeaconRangeSensor::addLogLikelihood(const filter::ParticleView& view, double* loglik)
{
    const double rstd = cfg_.range_std_from_observation && stated_std_ > 0 ? stated_std_ : cfg_.range_std_m;
    const double kr = 0.5 / (rstd * rstd);
    bool any = false;
    for (const auto& m : ranges_)
    {
        const int bi = map_.indexOf(m.beacon_id);
        if (bi < 0)
        {
            ++counts_.unknown_ids;
            continue;
        }
        if (!addRange(map_.beacons[bi], m.range_m, kr, view, loglik)) continue;
        ++counts_.measurements;
        any = true;
    }
    ranges_.clear();
    return any;
}

void BeaconRangeSensor::setRangeStd(double std_m)
{
    if (!(std_m > 0) || !std::isfinite(std_m))
        throw std::invalid_argument("BeaconRangeSensor::setRangeStd: " + std::to_string(std_m) + " is not > 0");
    cfg_.range_std_m = std_m;
}

void BeaconRangeSensor::addSquaredResiduals(const std::vector<data::RangeMeasurement>& ranges, double x, double y,
                                            double& sum_sq, size_t& count) const
{
    for (const auto& m : ranges)
    {
        const int bi = map_.indexOf(m.beacon_id);
        if (bi < 0) continue;
        const io::Beacon& b = map_.beacons[bi];
        const double dx = x - b.x, dy = y - b.y;
        const double e = m.range_m - std::sqrt(dx * dx + dy * dy + b.z * b.z);
        sum_sq += e * e;
        ++count;
    }
}

RangeBearingSensor::RangeBearingSensor(io::BeaconMap map, RangeSensorConfig cfg) : map_(std::move(map)), cfg_(cfg)
{
    cfg_.validate();
}

void RangeBearingSensor::setRangeStd(double std_m)
{
    if (!(std_m > 0) || !std::isfinite(std_m))
        throw std::invalid_argument("RangeBearingSensor::setRangeStd: " + std::to_string(std_m) + " is not > 0");
    cfg_.range_std_m = std_m;
}

void RangeBearingSensor::setBearingStd(double std_deg)
{
    if (!(std_deg > 0) || !std::isfinite(std_deg))
        throw std::invalid_argument("RangeBearingSensor::setBearingStd: " + std::to_string(std_deg) + " is not > 0");
    cfg_.bearing_std_deg = std_deg;
}

void RangeBearingSensor::addSquaredResiduals(const std::vector<data::BearingRangeMeasurement>& ms, double x, double y,
                                             double yaw, double& range_sq, double& bearing_sq, size_t& count) const
{
    for (const auto& m : ms)
    {
        const int li = m.landmark_id >= 0 ? map_.indexOf(m.landmark_id) : -1;
        if (li < 0) continue;
        const auto& b = map_.beacons[li];
        const double dx = b.x - x, dy = b.y - y;
        const double er = std::hypot(dx, dy) - m.range_m;
        const double eb = motion::wrapToPi(std::atan2(dy, dx) - yaw - m.yaw_rad) / kDegToRad;
        range_sq += er * er;
        bearing_sq += eb * eb;
        ++count;
    }
}

bool RangeBearingSensor::addLogLikelihood(const filter::ParticleView& view, double* ll)
{
    const size_t N = view.particles.size();
    const auto& ps = view.particles;
    const double kr = 0.5 / (cfg_.range_std_m * cfg_.range_std_m);
    const double kb = 0.5 / std::pow(cfg_.bearing_std_deg * kDegToRad, 2);
    bool any = false;
    term_.resize(N);
    for (const auto& m : meas_)
    {
        const int li = m.landmark_id >= 0 ? map_.indexOf(m.landmark_id) : -1;
        if (li < 0)
        {
            ++counts_.unknown_ids;
            continue;
        }
        const auto& b = map_.beacons[li];
        double best = kNegInf;
        for (size_t i = 0; i < N; ++i)
        {
            const double dx = b.x - ps.x[i], dy = b.y - ps.y[i];
            const double er = std::hypot(dx, dy) - m.range_m;
            const double eb = motion::wrapToPi(std::atan2(dy, dx) - ps.yaw[i] - m.yaw_rad);
            term_[i] = -(kr * er * er + kb * eb * eb);
            best = term_[i] > best ? term_[i] : best;
        }
        if (best < kMinTerm)
        {
            reject(counts_, view.step, "range-bearing", m.landmark_id, m.range_m);
            continue;
        }
        for (size_t i = 0; i < N; ++i) ll[i] += term_[i];
        ++counts_.measurements;
        any = true;
    }
    meas_.clear();
    return any;
}

}  // namespace amm::sensors
