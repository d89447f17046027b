// A block of side-scan sonar pings as an MRPT observation (docs/sonar.md).
//
// Keeps MRPT's `C` prefix so it sits beside the stock observations in rawlogs;
// stock tools read it after `rawlog-edit -p libamm_sonar.so`.
//
// `timestamp` (inherited) is the time of the first ping, which is also the
// block's reference ping for along-track offsets. `sensorPose` is the pose of
// the sonar on the vehicle (identity: the transducers at the vehicle origin).
// Row conventions: see SideScanPing.h (both rows near range first).
//
// Serialization versions:
//   1 — sensorLabel, timestamp, sensorPose, ping count, then per ping:
//       timestamp, slant_range_m, altitude_m, has_nav, lat_deg, lon_deg,
//       heading_rad, speed_mps, depth_m, pitch_rad, roll_rad, port, stbd
//       (first released format)
#pragma once

#include <mrpt/obs/CObservation.h>
#include <mrpt/poses/CPose3D.h>

#include <vector>

#include "amm/sonar/SideScanPing.h"

namespace amm
{
class CObservationSideScan : public mrpt::obs::CObservation
{
    DEFINE_SERIALIZABLE(CObservationSideScan, amm)

   public:
    CObservationSideScan() = default;

    std::vector<sonar::SideScanPing> pings;  ///< in time order
    mrpt::poses::CPose3D sensorPose;         ///< sonar on the vehicle

    void getSensorPose(mrpt::poses::CPose3D& out_sensorPose) const override { out_sensorPose = sensorPose; }
    void setSensorPose(const mrpt::poses::CPose3D& p) override { sensorPose = p; }
    void getDescriptionAsText(std::ostream& o) const override;

    /// Sets `timestamp` from the first ping (no-op for an empty block).
    void updateTimestamp();
};

}  // namespace amm
