// Test support for the filter's tests, without the data and io modules: the
// thesis world (§4.1) as plain vectors, and small test-local sensor models
// (filter::SensorModel) of ranges and range–bearing to its beacons. That the
// filter runs them shows that adding a sensor touches no filter code; the
// range sensor models proper live in modules/sensors.
//
// World: 4 beacons (IDs 0..3) at (100|300, 100|300), v = 3 m/s, w = 0.1 rad/s,
// Δt = 1 s, x_0 = (200, 170, 0), true noise VelocityNoise{} (thesis defaults),
// Gaussian range noise. One Rng stream (Stream::Test, seed) in a fixed order:
// the motion of a step, then its 4 ranges.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/filter/SensorModel.h"
#include "amm/motion/VelocityModel.h"

namespace amm::test
{
struct Beacon
{
    int id = 0;
    double x = 0, y = 0;
};

struct RangeMeasurement
{
    int beacon_id = 0;
    double range_m = 0;
};

struct BearingRangeMeasurement
{
    int beacon_id = 0;
    double range_m = 0, bearing_rad = 0;  ///< bearing in the robot frame
};

struct World
{
    std::vector<motion::Pose2> truth;              ///< x_0..x_T
    std::vector<motion::VelocityControl> controls;  ///< u_1..u_T: controls[k] moves truth[k] to truth[k+1]
    std::vector<Beacon> beacons;
    std::vector<std::vector<RangeMeasurement>> ranges;  ///< ranges[k]: observed at truth[k+1]
    size_t steps() const { return controls.size(); }
};

inline std::vector<Beacon> thesisBeacons()
{
    std::vector<Beacon> b;
    for (auto [x, y] : {std::pair{100.0, 100.0}, {300.0, 100.0}, {100.0, 300.0}, {300.0, 300.0}})
        b.push_back({static_cast<int>(b.size()), x, y});
    return b;
}

inline World thesisWorld(size_t steps, double range_std, uint64_t seed)
{
    World w;
    w.beacons = thesisBeacons();
    Rng rng = Rng::stream(seed, Stream::Test);
    const motion::VelocityNoise p;
    motion::Pose2 x{200, 170, 0};
    w.truth.push_back(x);
    for (size_t k = 1; k <= steps; ++k)
    {
        const motion::VelocityControl u{3.0, 0.1, 1.0};
        x = motion::VelocityModel::sample(x, u, p, rng);
        w.controls.push_back(u);
        w.truth.push_back(x);
        std::vector<RangeMeasurement> r;
        for (const auto& b : w.beacons) r.push_back({b.id, std::hypot(x.x - b.x, x.y - b.y) + range_std * rng.gaussian()});
        w.ranges.push_back(std::move(r));
    }
    return w;
}

/// Gaussian ranges to known beacons: log p(r | x) = log N(r − |x − b|; σ²).
/// Ranges to beacons missing from the map are counted and skipped. With the
/// gate on, a range that is not finite or whose residual exceeds 1000 σ at
/// every particle is counted and skipped (as modules/sensors does); with it
/// off, such a range goes to the filter as it is (−∞ or NaN terms).
class RangeSensor : public filter::SensorModel
{
   public:
    RangeSensor(std::vector<Beacon> beacons, double std_m, bool gate = true)
        : beacons_(std::move(beacons)), std_(std_m), gate_(gate)
    {
    }
    void setObservation(std::vector<RangeMeasurement> m) { obs_ = std::move(m); }

    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override
    {
        const size_t N = view.particles.size();
        const double k = 0.5 / (std_ * std_), norm = -0.5 * kLog2Pi - std::log(std_);
        bool any = false;
        term_.resize(N);
        for (const auto& m : obs_)
        {
            const Beacon* b = find(m.beacon_id);
            if (!b)
            {
                ++unknown;
                continue;
            }
            double best = kNegInf;
            for (size_t i = 0; i < N; ++i)
            {
                const double e = std::hypot(view.particles.x[i] - b->x, view.particles.y[i] - b->y) - m.range_m;
                term_[i] = norm - k * e * e;
                if (term_[i] > best) best = term_[i];  // NaN never counts
            }
            if (gate_ && !(std::isfinite(m.range_m) && best >= norm - 0.5 * 1000.0 * 1000.0))
            {
                ++gated;
                continue;
            }
            for (size_t i = 0; i < N; ++i) loglik[i] += term_[i];
            ++used;
            any = true;
        }
        return any;
    }

    size_t used = 0, gated = 0, unknown = 0;

   private:
    const Beacon* find(int id) const
    {
        for (const auto& b : beacons_)
            if (b.id == id) return &b;
        return nullptr;
    }
    std::vector<Beacon> beacons_;
    double std_;
    bool gate_;
    std::vector<RangeMeasurement> obs_;
    std::vector<double> term_;
};

/// Gaussian range and bearing (robot frame) to known landmarks.
class RangeBearingSensor : public filter::SensorModel
{
   public:
    RangeBearingSensor(std::vector<Beacon> beacons, double range_std_m, double bearing_std_rad)
        : beacons_(std::move(beacons)), sr_(range_std_m), sb_(bearing_std_rad)
    {
    }
    void setObservation(std::vector<BearingRangeMeasurement> m) { obs_ = std::move(m); }

    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override
    {
        const auto& ps = view.particles;
        for (const auto& m : obs_)
        {
            const Beacon& b = beacons_.at(static_cast<size_t>(m.beacon_id));
            for (size_t i = 0; i < ps.size(); ++i)
            {
                const double dx = b.x - ps.x[i], dy = b.y - ps.y[i];
                const double er = std::hypot(dx, dy) - m.range_m;
                const double eb = motion::wrapToPi(std::atan2(dy, dx) - ps.yaw[i] - m.bearing_rad);
                loglik[i] += logNormal(er, sr_ * sr_) + logNormal(eb, sb_ * sb_);
            }
        }
        return !obs_.empty();
    }

   private:
    std::vector<Beacon> beacons_;
    double sr_, sb_;
    std::vector<BearingRangeMeasurement> obs_;
};

/// Runs `pf` over the world with `sensor` fed each step's ranges; calls
/// each(k, stats) after step k + 1 (estimate of truth[k + 1]).
template <class Filter, class Each>
void runOnWorld(Filter& pf, const World& w, RangeSensor& sensor, Each&& each)
{
    for (size_t k = 0; k < w.steps(); ++k)
    {
        sensor.setObservation(w.ranges[k]);
        each(k, pf.step(w.controls[k], {&sensor}));
    }
}

}  // namespace amm::test
