// One side-scan sonar ping: two intensity rows and the navigation of the vehicle.
//
// Conventions (used by every part of the sonar module):
//   - Both rows are stored NEAR RANGE FIRST: index 0 is the sample closest to
//     nadir, the last index the far range. XTF stores the port channel far
//     range first; the reader reverses it (see XtfReader.h).
//   - Sample i of a row covers slant ranges [i, i+1)·slant_range_m/N, N the row
//     length; its centre is (i + 0.5)·slant_range_m/N.
//   - Units are SI and radians inside; latitude and longitude stay in degrees
//     (their names say so).
#pragma once

#include <mrpt/core/Clock.h>

#include <cstdint>
#include <vector>

namespace amm::sonar
{
struct SideScanPing
{
    mrpt::Clock::time_point timestamp{};  ///< time of the ping (UTC)
    std::vector<uint16_t> port;           ///< port intensities, near range first
    std::vector<uint16_t> stbd;           ///< starboard intensities, near range first
    double slant_range_m = 0;             ///< slant range of the last sample's far edge [m]
    double altitude_m = 0;                ///< height of the sensor above the seabed [m]

    bool has_nav = false;     ///< false: the navigation fields below are meaningless
    double lat_deg = 0;       ///< latitude [deg], + north
    double lon_deg = 0;       ///< longitude [deg], + east
    double heading_rad = 0;   ///< heading [rad], clockwise from north (compass)
    double speed_mps = 0;     ///< speed over ground of the sensor [m/s]
    double depth_m = 0;       ///< depth of the sensor below the surface [m]
    double pitch_rad = 0;     ///< pitch [rad], + nose up (XTF convention)
    double roll_rad = 0;      ///< roll [rad], + starboard down (XTF convention)

    /// Slant-range resolution of the port row [m/sample] (0 if empty).
    double portResolution() const { return port.empty() ? 0.0 : slant_range_m / port.size(); }
    double stbdResolution() const { return stbd.empty() ? 0.0 : slant_range_m / stbd.size(); }
};

}  // namespace amm::sonar
