// Synthetic transition samples for the em tests (private to the tests). Every
// draw comes from amm::Rng's Test stream of the given seed.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

#include "amm/core/Random.h"
#include "amm/em/MStepData.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

namespace amm::em::test
{
using motion::VelocityControl;
using motion::VelocityModel;
using motion::VelocityNoise;
using VelocityData = MStepData<VelocityModel>;
using OdometryData = MStepData<motion::OdometryModel>;

/// A draw of controls (v, w) for step i.
using ControlDesign = std::function<VelocityControl(Rng&)>;

/// Three regions, a third of the samples each, so each coefficient of r = (v², w², 1)
/// dominates somewhere: (slow, straight), (fast, straight), (slow, turning).
inline VelocityControl regionsDesign(Rng& rng)
{
    const double k = rng.uniform(0.0, 3.0);
    VelocityControl u;
    u.dt = 1.0;
    if (k < 1.0)
        u.v = rng.uniform(0.0, 0.2), u.w = rng.uniform(-0.1, 0.1);
    else if (k < 2.0)
        u.v = rng.uniform(2.0, 4.0), u.w = rng.uniform(-0.1, 0.1);
    else
        u.v = rng.uniform(0.0, 0.2), u.w = (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(1.0, 2.0);
    return u;
}

/// A transition whose two branches are the same velocities: its moments are
/// (d, d²) under every θ (the old "forward branch with p = 1").
inline motion::InverseResult oneBranch(const motion::Velocities& vel)
{
    motion::InverseResult inv;
    inv.forward.vel = vel;
    inv.backward.vel = vel;
    return inv;
}

/// Errors drawn directly: e ~ N(b, rᵀa) per channel, stored as a single branch.
inline VelocityData directData(size_t n, const VelocityNoise& truth, const ControlDesign& design, uint64_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test);
    VelocityData d;
    d.reserve(n);
    for (size_t i = 0; i < n; ++i)
    {
        const VelocityControl u = design(rng);
        d.add({u, oneBranch(VelocityModel::sampleVelocities(u, truth, rng))});
    }
    return d;
}

/// Full chain: a trajectory sampled with VelocityModel::sample, kept as the
/// inverse's two branches (their posteriors come with MStepData::input(θ)).
inline VelocityData chainData(size_t n, const VelocityNoise& truth, const ControlDesign& design, uint64_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test);
    std::vector<motion::Pose2> poses{{0.0, 0.0, 0.3}};
    std::vector<VelocityControl> controls;
    poses.reserve(n + 1);
    controls.reserve(n);
    for (size_t i = 0; i < n; ++i)
    {
        controls.push_back(design(rng));
        poses.push_back(VelocityModel::sample(poses.back(), controls.back(), truth, rng));
    }
    VelocityData d;
    d.addTrajectory(poses, controls);
    return d;
}

/// The same data with both branches replaced by one (`forward`: the forward
/// preimage for both), so only that branch counts under every θ.
inline VelocityData forwardOnly(const VelocityData& d)
{
    VelocityData f;
    f.reserve(d.size());
    for (const auto& s : d.samples()) f.add({s.u, oneBranch(s.transition.forward.vel)});
    return f;
}

/// Mean posterior probability of the forward branch under θ.
inline double meanForwardProbability(const VelocityData& d, const VelocityNoise& theta)
{
    double p = 0;
    for (const auto& s : d.samples()) p += VelocityModel::forwardBranchProbability(s.transition, s.u, theta);
    return d.empty() ? 0.0 : p / static_cast<double>(d.size());
}

/// Odometry errors drawn directly: true increment δ' ~ OdometryModel(δ, truth),
/// δ from three regions so each coefficient of (d², Δφ², 1) dominates somewhere.
inline OdometryData odometryDirectData(size_t n, const motion::OdometryNoise& truth, uint64_t seed)
{
    Rng rng = Rng::stream(seed, Stream::Test);
    OdometryData d;
    d.reserve(n);
    for (size_t i = 0; i < n; ++i)
    {
        const double k = rng.uniform(0.0, 3.0);
        motion::OdometryControl u;
        if (k < 1.0)  // nearly still
            u.dx = rng.uniform(0.0, 0.02), u.dyaw = rng.uniform(-0.01, 0.01);
        else if (k < 2.0)  // straight
            u.dx = rng.uniform(0.5, 1.0), u.dyaw = rng.uniform(-0.01, 0.01);
        else  // turning on the spot
            u.dx = rng.uniform(0.0, 0.02), u.dyaw = (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(0.5, 1.0);
        u.dy = rng.uniform(-0.005, 0.005);
        const motion::Increment t = motion::OdometryModel::sampleIncrement(u, truth, rng);
        d.add({u, t});
    }
    return d;
}

}  // namespace amm::em::test
