// Strict readers for MRPT's plain-text ground truth: robot paths and
// landmark / beacon maps, as written by MRPT's simulators and shipped with
// its datasets (/usr/share/mrpt/datasets).
//
// Common text rules: fields separated by blanks or tabs; blank lines and
// lines whose first non-blank characters are '%', '#' or "//" are comments
// (MRPT writes '%' headers); CRLF line ends are accepted. Every data line must
// have the column count of the first data line, and every field must be a
// finite number. Errors are InputError naming the file, the line, the
// field and the layout the file was being read as.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "amm/io/BeaconMap.h"
#include "amm/io/Tum.h"

namespace amm::io
{
/// Text layouts of a robot path, told apart by their column count.
enum class PathForm
{
    Tum,                  ///< t x y z qx qy qz qw (8 columns)
    TimeXYPhi,            ///< t x y phi (4): pf-localization's 2D ground truth, ro-localization's groundTruthFile
    TimeXYZYawPitchRoll,  ///< t x y z yaw pitch roll (7): pf-localization's 3D ground truth
    XYPhi,                ///< x y phi (3), one row per rawlog step
    XYZYawPitchRoll,  ///< x y z yaw pitch roll (6), one row per step: simul-landmarks' *_ground_truth_robot_path.txt
};

/// e.g. "MRPT 'time x y phi' (4 columns)".
const char* describe(PathForm form);

/// Reads a path in one of MRPT's column layouts (3, 4, 6 or 7 columns; angles
/// in radians). For the 4- and 7-column layouts TimedPose2::t is the first
/// column, which MRPT's apps take as a time when it is not an integer and as
/// a rawlog step index otherwise (ro-localization's uwb_ro-localization_demo_GT.txt
/// is "step x y phi", relative to the start pose); it must increase strictly.
/// For the 3- and 6-column layouts t is the 0-based row index. z, pitch and
/// roll are ignored. An 8-column (TUM) file is rejected: use readGroundTruthPath.
std::vector<TimedPose2> readMrptPath(const std::string& path, PathForm* form = nullptr);

/// Reads TUM (8 columns, see readTum) or any layout of readMrptPath, chosen by
/// the column count of the first data line; `form` receives the layout read.
std::vector<TimedPose2> readGroundTruthPath(const std::string& path, PathForm* form = nullptr);

/// Text layouts of a landmark / beacon map, told apart by their column count.
enum class LandmarkForm
{
    IdXYZ,             ///< ID x y z (4 columns)
    XYZ,               ///< x y z (3); IDs are assigned in row order from a first ID the caller gives
    BeaconMapText,     ///< ID x y z + 8 covariance columns (12): CBeaconMap::saveToTextFile,
                       ///< e.g. RO-SLAM_demo_ground_truth.txt, simul-beacons' outSimMap.txt
    LandmarksMapText,  ///< x y z type timesSeen timeLastSeen ID (7): CLandmarksMap::saveToTextFile,
                       ///< e.g. kf-slam_demo_ground_truth.txt (type must be 5, featBeacon)
};

/// e.g. "MRPT CBeaconMap text 'ID x y z' + 8 covariance columns (12 columns)".
const char* describe(LandmarkForm form);

/// Reads a landmark or beacon file into a BeaconMap (beacons in file order).
/// IDs must be integers >= 0 (MRPT's INVALID_BEACON_ID is -1) and unique.
/// A 3-column "x y z" file carries no IDs: it is read only when
/// `xyzFirstId` is given (MRPT's simul-landmarks numbers landmarks from 1,
/// simul-beacons beacons from 0), and is an error otherwise.
BeaconMap readLandmarkMap(const std::string& path, LandmarkForm* form = nullptr,
                          std::optional<int> xyzFirstId = std::nullopt);

}  // namespace amm::io
