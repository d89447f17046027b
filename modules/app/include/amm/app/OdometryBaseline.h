// Baselines for the odometry model: the same particle filter, with the
// particles moved by MRPT's own odometry sampler (CActionRobotMovement2D::
// drawSingleSample) instead of the learned model — either MRPT's default noise
// (TMotionModelOptions{}: mmGaussian, a1 = 0.01, …) or the noise each action of
// the rawlog was recorded with (what MRPT's pf-localization uses).
#pragma once

#include <cstdint>

#include "amm/filter/ParticleFilter.h"
#include "amm/motion/MrptNoise.h"

namespace amm::app
{
/// Moves particles with MRPT's model `o` applied to each step's odometry
/// increment. Seeds MRPT's global random generator with `seed` (MRPT's
/// sampler draws from it).
filter::ParticleFilter::Propagator mrptPropagator(const motion::MrptMotionOptions& o, uint64_t seed);

/// Moves particles with the noise stored in each step's rawlog action
/// (data::Step::odometry_action); throws InputError at a step without one.
filter::ParticleFilter::Propagator rawlogPropagator(uint64_t seed);

/// The odometry increments of a dataset's steps (for fitting MRPT's models).
std::vector<motion::Control> odometryControls(const data::Dataset& ds);

}  // namespace amm::app
