// Synthetic transition samples for the em tests (private to the tests).
#pragma once

#include <mrpt/random/RandomGenerators.h>

#include <cmath>
#include <functional>

#include "amm/em/MStepData.h"
#include "amm/motion/VelocityModel.h"

namespace amm::em::test
{
using motion::Control;
using motion::MotionParams;

/// A draw of controls (v, w) for step i.
using ControlDesign = std::function<Control(mrpt::random::CRandomGenerator&)>;

/// Three regions, a third of the samples each, so each coefficient of r = (v², w², 1)
/// dominates somewhere: (slow, straight), (fast, straight), (slow, turning).
inline Control regionsDesign(mrpt::random::CRandomGenerator& rng)
{
    const double k = rng.drawUniform(0.0, 3.0);
    Control u;
    u.dt = 1.0;
    if (k < 1.0)
        u.v = rng.drawUniform(0.0, 0.2), u.w = rng.drawUniform(-0.1, 0.1);
    else if (k < 2.0)
        u.v = rng.drawUniform(2.0, 4.0), u.w = rng.drawUniform(-0.1, 0.1);
    else
        u.v = rng.drawUniform(0.0, 0.2),
        u.w = (rng.drawUniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0) * rng.drawUniform(1.0, 2.0);
    return u;
}

/// Errors drawn directly: e ~ N(b, rᵀa) per channel, stored as a forward branch with p = 1.
inline MStepData directData(size_t n, const MotionParams& truth, const ControlDesign& design,
                            unsigned seed)
{
    mrpt::random::CRandomGenerator rng(seed);
    MStepData d;
    d.reserve(n);
    for (size_t i = 0; i < n; ++i)
    {
        const Control u = design(rng);
        motion::InverseResult inv;
        inv.forward.vel = motion::VelocityModel::sampleVelocities(u, truth, rng);
        inv.backward.vel = inv.forward.vel;
        d.add(u, inv, 1.0);
    }
    return d;
}

/// Full chain: a trajectory sampled with VelocityModel::sample, then the inverse and
/// the branch posteriors under `weights_from`.
inline MStepData chainData(size_t n, const MotionParams& truth, const MotionParams& weights_from,
                           const ControlDesign& design, unsigned seed)
{
    mrpt::random::CRandomGenerator rng(seed);
    std::vector<motion::Pose2> poses{{0.0, 0.0, 0.3}};
    std::vector<Control> controls;
    poses.reserve(n + 1);
    controls.reserve(n);
    for (size_t i = 0; i < n; ++i)
    {
        controls.push_back(design(rng));
        poses.push_back(motion::VelocityModel::sample(poses.back(), controls.back(), truth, rng));
    }
    MStepData d;
    d.addTrajectory(poses, controls, weights_from);
    return d;
}

}  // namespace amm::em::test
