// Trajectories in TUM format: "t x y z qx qy qz qw" per line, '#' comments.
#pragma once

#include <string>
#include <vector>

namespace amm::io
{
struct TimedPose2
{
    double t = 0;  ///< time [s]
    double x = 0, y = 0, yaw = 0;
};

/// TUM text for planar poses (z = 0, rotation about z).
std::string formatTum(const std::vector<TimedPose2>& poses);
/// Reads a TUM file; throws InputError naming file, line and field on malformed
/// or non-finite input.
std::vector<TimedPose2> readTum(const std::string& path);

}  // namespace amm::io
