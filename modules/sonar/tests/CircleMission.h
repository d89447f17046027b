// The thesis circle (v = 3, w = 0.1: a revolution every ~63 steps, from the
// simulator's default start 200, 170) with a quiet vehicle and a DVL of
// σ_V = dvl_v, σ_W = dvl_w as the velocity input; no beacon ranges, one
// side-scan block per step. Shared by the sonar tests.
#pragma once

#include <cstdint>

#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"

namespace amm::sonar::test
{
inline sim::SimResult circleMission(uint64_t seed, int steps, double dvl_v, double dvl_w)
{
    sim::SimConfig s;
    s.steps = steps;
    s.true_motion = motion::VelocityNoise{};
    s.true_motion.a[0] = {0.0, 0.0, 1e-3};
    s.true_motion.a[1] = {0.0, 0.0, 1e-5};
    s.true_motion.a[2] = {0.0, 0.0, 1e-8};
    auto r = sim::simulate(s, seed);
    SonarSimConfig sc;
    sc.dvl_std_v = dvl_v;
    sc.dvl_std_w = dvl_w;
    addSonar(r, sc, seed);
    return r;
}
}  // namespace amm::sonar::test
