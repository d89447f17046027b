// Beacon (range-only landmark) maps in MRPT's INI form, as used by
// pf-localization's ro-localization-demo.ini:
//   [MetricMap_landmarksMap_00_creationOpts]
//   nBeacons=3
//   beacon_001_ID=1
//   beacon_001_X=0.21   beacon_001_Y=-0.55   beacon_001_Z=1.94
#pragma once

#include <string>
#include <vector>

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::io
{

struct Beacon
{
    int id = 0;
    double x = 0, y = 0, z = 0;  ///< [m]
};

struct BeaconMap
{
    static constexpr const char* kSection = "MetricMap_landmarksMap_00_creationOpts";

    std::vector<Beacon> beacons;

    /// Index of the beacon with `id`, or -1.
    int indexOf(int id) const;

    /// Reads the section strictly (InputError naming file, key and value).
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
};

}  // namespace amm::io
