// Test support: an odometry world with known noise. A robot drives a
// rounded-square loop in a 10 m × 10 m room with 4 range beacons: straight
// legs (d = 0.2 m, Δφ = 0) and turns (d = 0.05 m, Δφ = 0.25 rad), so the
// regressors (d², Δφ²) vary. Each step draws the odometry reading δ, then the
// true increment δ' = δ + ε, ε ~ OdometryModel(δ, truth): the data follow the
// model exactly. Ranges have Gaussian noise of std range_std. Every draw comes
// from the Test stream of `seed` (the filter's streams are others).
#pragma once

#include <cmath>
#include <vector>

#include "amm/core/Random.h"
#include "amm/data/Dataset.h"
#include "amm/io/BeaconMap.h"
#include "amm/motion/OdometryModel.h"

namespace amm::test
{
struct OdometryWorld
{
    data::Dataset ds;
    std::vector<motion::Pose2> truth;  ///< x_0..x_T
    io::BeaconMap map;
};

inline OdometryWorld odometryWorld(size_t steps, const motion::OdometryNoise& truth, double range_std, uint64_t seed)
{
    OdometryWorld w;
    w.ds.source = "odometry world";
    for (auto [x, y] : {std::pair{0.0, 0.0}, {10.0, 0.0}, {0.0, 10.0}, {10.0, 10.0}})
        w.map.beacons.push_back({static_cast<int>(w.map.beacons.size()), x, y, 0.0});
    Rng rng = Rng::stream(seed, Stream::Test);
    motion::Pose2 x{2.0, 2.0, 0.0};
    w.truth.push_back(x);
    for (size_t k = 1; k <= steps; ++k)
    {
        // 30 straight steps (6 m), then ~6 turning steps (≈ 90°), repeated.
        const bool turning = (k % 36) >= 30;
        const motion::OdometryControl u = turning ? motion::OdometryControl{0.05, 0.0, 0.25, 1.0}
                                                  : motion::OdometryControl{0.2, 0.0, 0.0, 1.0};
        x = motion::OdometryModel::sample(x, u, truth, rng);
        w.truth.push_back(x);
        data::Step s;
        s.u = u;
        s.t = static_cast<double>(k);
        for (const auto& b : w.map.beacons)
            s.ranges.push_back({b.id, std::hypot(x.x - b.x, x.y - b.y) + range_std * rng.gaussian()});
        w.ds.steps.push_back(std::move(s));
    }
    return w;
}

}  // namespace amm::test
