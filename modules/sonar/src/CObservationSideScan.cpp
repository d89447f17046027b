#include "amm/sonar/CObservationSideScan.h"

#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include <algorithm>
#include <cmath>
#include <ostream>

using namespace amm;

IMPLEMENTS_SERIALIZABLE(CObservationSideScan, mrpt::obs::CObservation, amm)

uint8_t CObservationSideScan::serializeGetVersion() const { return 1; }

void CObservationSideScan::serializeTo(mrpt::serialization::CArchive& out) const
{
    out << sensorLabel << timestamp << sensorPose;
    out.WriteAs<uint32_t>(pings.size());
    for (const auto& p : pings)
    {
        out << p.timestamp << p.slant_range_m << p.altitude_m << p.has_nav << p.lat_deg << p.lon_deg
            << p.heading_rad << p.speed_mps << p.depth_m << p.pitch_rad << p.roll_rad << p.port << p.stbd;
    }
}

namespace
{
/// Reads what `out << std::vector<uint16_t>` wrote (uint32 count, samples), in
/// bounded chunks.
void readSamples(mrpt::serialization::CArchive& in, std::vector<uint16_t>& v)
{
    const auto n = in.ReadAs<uint32_t>();
    v.clear();
    constexpr size_t kChunk = size_t{1} << 16;
    for (size_t done = 0; done < n;)
    {
        const size_t k = std::min<size_t>(kChunk, n - done);
        v.resize(done + k);
        in.ReadBufferFixEndianness(v.data() + done, k);
        done += k;
    }
}
}  // namespace

void CObservationSideScan::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
    switch (version)
    {
        case 1:
        {
            in >> sensorLabel >> timestamp >> sensorPose;
            // Counts come from the file: grow as data actually arrives, so a
            // corrupt count ends in EOF (a truncated record), not in a
            // multi-gigabyte allocation (found by fuzz/fuzz_rawlog.cpp).
            const auto n = in.ReadAs<uint32_t>();
            pings.clear();
            for (uint32_t i = 0; i < n; ++i)
            {
                auto& p = pings.emplace_back();
                in >> p.timestamp >> p.slant_range_m >> p.altitude_m >> p.has_nav >> p.lat_deg >> p.lon_deg >>
                    p.heading_rad >> p.speed_mps >> p.depth_m >> p.pitch_rad >> p.roll_rad;
                readSamples(in, p.port);
                readSamples(in, p.stbd);
            }
            break;
        }
        default:
            MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
    }
}

void CObservationSideScan::updateTimestamp()
{
    if (!pings.empty()) timestamp = pings.front().timestamp;
}

void CObservationSideScan::getDescriptionAsText(std::ostream& o) const
{
    CObservation::getDescriptionAsText(o);
    o << "Side-scan sonar block: " << pings.size() << " pings\n";
    if (pings.empty()) return;
    const auto& a = pings.front();
    const auto& b = pings.back();
    size_t nav = 0;
    double altMin = a.altitude_m, altMax = a.altitude_m;
    for (const auto& p : pings)
    {
        nav += p.has_nav ? 1 : 0;
        altMin = std::min(altMin, p.altitude_m);
        altMax = std::max(altMax, p.altitude_m);
    }
    o << "Pings from " << mrpt::system::dateTimeToString(a.timestamp) << " to "
      << mrpt::system::dateTimeToString(b.timestamp) << " ("
      << mrpt::system::timeDifference(a.timestamp, b.timestamp) << " s)\n";
    o << "Samples per ping: port " << a.port.size() << ", starboard " << a.stbd.size()
      << " (first ping), slant range " << a.slant_range_m << " m\n";
    o << "Altitude: " << altMin << " .. " << altMax << " m; pings with navigation: " << nav << "\n";
    o << "Row order: near range first on both sides\n";
}
