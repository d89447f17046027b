// summary.json of a simulation run.
#pragma once

#include <nlohmann/json.hpp>

#include "amm/sim/SimConfig.h"
#include "amm/sim/Simulator.h"

namespace amm::sim
{
/// {seed, steps, dt, landmarks, initial_pose, changes, outputs, wall_seconds,
///  versions {mrpt, amm}}; with [controls] profile = survey also
///  survey {steps, duration_s, pass_start_steps, lines [{kind, pass, index, t_start, t_end, from, to}]}
nlohmann::json summaryJson(const SimConfig& cfg, const SimResult& result, double wall_seconds);

/// The project's version ("0.1.0").
const char* projectVersion();

}  // namespace amm::sim
