#include "amm/io/BeaconMap.h"

#include <cstdio>

#include "amm/config/IniReader.h"

namespace amm::io
{
int BeaconMap::indexOf(int id) const
{
    for (size_t i = 0; i < beacons.size(); ++i)
        if (beacons[i].id == id) return static_cast<int>(i);
    return -1;
}

void BeaconMap::fromIni(IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    if (!ini.has(section, "nBeacons"))
        throw InputError(ini.name() + ": [" + section + "] nBeacons: missing (the number of beacons is required)");
    const long long n = ini.getInt(section, "nBeacons", 0, 1, 100000);
    beacons.clear();
    for (long long i = 1; i <= n; ++i)
    {
        char prefix[32];
        std::snprintf(prefix, sizeof(prefix), "beacon_%03lld_", i);
        const std::string p = prefix;
        Beacon b;
        if (!ini.has(section, p + "ID"))
            throw InputError(ini.name() + ": [" + section + "] " + p + "ID: missing (nBeacons = " + std::to_string(n) +
                             ")");
        b.id = static_cast<int>(ini.getInt(section, p + "ID", 0));
        b.x = ini.requireDouble(section, p + "X");
        b.y = ini.requireDouble(section, p + "Y");
        b.z = ini.getDouble(section, p + "Z", 0.0);
        if (indexOf(b.id) >= 0)
            ini.fail(section, p + "ID", std::to_string(b.id), "duplicate beacon ID");
        beacons.push_back(b);
    }
}

void BeaconMap::toIni(IniWriter& out, const std::string& section) const
{
    out.set(section, "nBeacons", beacons.size());
    for (size_t i = 0; i < beacons.size(); ++i)
    {
        char prefix[32];
        std::snprintf(prefix, sizeof(prefix), "beacon_%03zu_", i + 1);
        const std::string p = prefix;
        out.set(section, p + "ID", beacons[i].id);
        out.set(section, p + "X", beacons[i].x);
        out.set(section, p + "Y", beacons[i].y);
        out.set(section, p + "Z", beacons[i].z);
    }
}

}  // namespace amm::io
