// Test support: the thesis world (§4.1) as a data::Dataset, for the filter's
// and EM's tests: 4 beacons (IDs 0..3), v = 3, w = 0.1, Δt = 1, x_0 = (200,
// 170, 0), true noise MotionParams{} (thesis defaults), Gaussian range noise.
// One RNG stream in a fixed order (motion, then the 4 ranges per step).
#pragma once

#include <mrpt/random/RandomGenerators.h>

#include <cmath>
#include <utility>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/io/BeaconMap.h"
#include "amm/motion/VelocityModel.h"

namespace amm::test
{
struct World
{
    data::Dataset ds;
    std::vector<motion::Pose2> truth;  ///< x_0..x_T
    io::BeaconMap map;
};

inline World thesisWorld(size_t steps, double range_std, uint32_t seed)
{
    World w;
    for (auto [x, y] : {std::pair{100.0, 100.0}, {300.0, 100.0}, {100.0, 300.0}, {300.0, 300.0}})
        w.map.beacons.push_back({static_cast<int>(w.map.beacons.size()), x, y, 0.0});
    mrpt::random::CRandomGenerator rng(seed);
    const motion::MotionParams p;
    motion::Pose2 x{200, 170, 0};
    w.truth.push_back(x);
    for (size_t k = 1; k <= steps; ++k)
    {
        data::Step s;
        s.u = {3.0, 0.1, 1.0};
        s.t = static_cast<double>(k);
        x = motion::VelocityModel::sample(x, s.u, p, rng);
        w.truth.push_back(x);
        for (const auto& b : w.map.beacons)
            s.ranges.push_back({b.id, std::hypot(x.x - b.x, x.y - b.y) + range_std * rng.drawGaussian1D_normalized()});
        w.ds.steps.push_back(s);
    }
    return w;
}

}  // namespace amm::test
