// What amm-localize and amm-calibrate share: their command-line options and
// the inputs of a run over a rawlog (configuration, seed, map, truth, data).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "amm/app/Cli.h"
#include "amm/app/ProjectConfig.h"
#include "amm/data/Dataset.h"
#include "amm/io/Tum.h"

namespace amm::app
{
/// --rawlog, --out, --ground-truth, --map, --seed, --set.
std::vector<OptionSpec> rawlogRunOptions();

struct RawlogRun
{
    std::string ini;
    ProjectConfig cfg;
    std::string rawlog;
    uint64_t seed = 0;
    RunMaps map;
    std::optional<std::string> truth_file;
    std::vector<io::TimedPose2> truth_poses;  ///< in the map frame ([localize] truth_origin_*)
    /// truth_poses[i].t is a frame index (see [localize] truth_frame_offset), not a time.
    bool truth_by_frame = false;
    data::Dataset ds;
    /// Truth at each step's time (std::nullopt where there is none).
    std::vector<std::optional<motion::Pose2>> truthAtSteps() const;
};

/// Reads and validates every input named on the command line; throws
/// InputError naming what is wrong.
RawlogRun loadRawlogRun(const Cli& cli);

}  // namespace amm::app
