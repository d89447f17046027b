#include "amm/filter/ParticleFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace amm;

namespace
{
struct World
{
    data::Dataset ds;
    std::vector<motion::Pose2> truth;
    io::BeaconMap map;
};

/// The thesis world (§4.1): 4 landmarks, v = 3, w = 0.1, Δt = 1, range noise.
World thesisWorld(size_t steps, double range_std, uint32_t seed)
{
    World w;
    for (auto [x, y] : {std::pair{100.0, 100.0}, {300.0, 100.0}, {100.0, 300.0}, {300.0, 300.0}})
        w.map.beacons.push_back({static_cast<int>(w.map.beacons.size()), x, y, 0.0});
    mrpt::random::CRandomGenerator rng(seed);
    motion::MotionParams p;  // thesis defaults: 0.05 everywhere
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
}  // namespace

TEST(ParticleFilter, ConvergesFromUniformStartOnThesisWorld)
{
    std::vector<double> late_err;
    for (uint32_t seed = 1; seed <= 5; ++seed)
    {
        World w = thesisWorld(200, 2.0, seed);
        filter::FilterConfig cfg;  // 500 particles, uniform over 400 × 400
        filter::ParticleFilter pf(cfg, w.map, motion::MotionParams{}, 100 + seed);
        pf.initialize();
        double sum = 0;
        int n = 0;
        for (size_t k = 0; k < w.ds.steps.size(); ++k)
        {
            const auto& st = pf.step(w.ds.steps[k]);  // estimate of x_{k+1}
            if (k >= 100)
            {
                sum += std::hypot(st.estimate.x - w.truth[k + 1].x, st.estimate.y - w.truth[k + 1].y);
                ++n;
            }
        }
        late_err.push_back(sum / n);
    }
    std::sort(late_err.begin(), late_err.end());
    for (double e : late_err) std::printf("mean error steps 100-200: %.2f\n", e);
    EXPECT_LT(late_err[2], 2.0);  // median over seeds: below the range noise std
    EXPECT_LT(late_err[4], 5.0);  // every seed converged
}
