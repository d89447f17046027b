// The thesis experiment (chapter 4): simulate, then run the static, adaptive
// and oracle filters on the same data and seed; over K seeds report medians and
// interquartile ranges; plots per seed.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "amm/app/Localize.h"
#include "amm/sim/Simulator.h"

namespace amm::io
{
class OutputDir;
}

namespace amm::app
{
/// The simulator's truth as the filter's parameters at every step: drift
/// becomes the biases b_V = v·(m_V − 1) − a_V, b_W = w·(m_W − 1) − a_W.
std::vector<motion::VelocityNoise> oracleParams(const sim::SimResult& sim);

/// First step of the first scheduled change (the steps count + 1 when none).
size_t changeStep(const sim::SimConfig& cfg);
/// The same, counting [sonar] dvl_changes too.
size_t changeStep(const ProjectConfig& cfg);

/// Dead reckoning as a run: the controls integrated from the true x_0 (no
/// noise, no filter), rows k = 1..T, parameters `params` throughout.
RunTrace deadReckoningTrace(const sim::SimResult& sim, const motion::VelocityNoise& params);

struct ExperimentOptions
{
    uint64_t first_seed = 1;
    size_t seeds = 1;
    bool plots = true;  ///< PNGs via /usr/bin/python3 + matplotlib
    /// Seeds run at once, one thread each (amm-experiment --jobs). Every output
    /// is the same whatever the number: each seed draws from its own streams,
    /// writes only its own folder, and the summary aggregates in seed order.
    size_t jobs = 1;
};

/// Runs the experiment and writes everything into `out` (staged; the caller
/// commits): seed_<S>/{steps_<mode>.csv, steps_dead_reckoning.csv,
/// true_params.csv, summary.json, *.png}
/// and the top-level summary.json, which it also returns. The simulated world
/// is driven by velocity commands: [motion] model must be velocity.
nlohmann::json runExperiment(const ProjectConfig& cfg, const ExperimentOptions& opt, io::OutputDir& out);

/// The closing table of an experiment's summary: per mode the median RMSE after
/// the change with its IQR and the ratio to the static filter, then the learned ÷
/// true effective variances (one string per line, for stderr).
std::vector<std::string> closingTable(const nlohmann::json& summary);

}  // namespace amm::app
