// Reader for Triton's eXtended Triton Format (XTF) side-scan sonar files.
//
// Written by hand: no Debian package reads XTF (GDAL, MB-System's XTF support
// and Triton's SDK are not in Debian), and the subset needed here is small.
// Layout from Triton's XTF specification (XTFFILEHEADER, XTFPINGHEADER,
// XTFPINGCHANHEADER), all little-endian, verified field by field on
// datasets/sidescan/scotsman-iver2.xtf:
//
//   XTFFILEHEADER   1024 bytes: FileFormat 0x7B @0, SonarName @18,
//                   NavUnits @164 (3 = lat/lon), channel counts @166..174,
//                   CHANINFO[6] × 128 bytes @256 (TypeOfChannel @0: 1 port,
//                   2 starboard; BytesPerSample @6; ChannelName @12;
//                   Frequency [kHz] @32). More than 6 channels extend the
//                   header in 1024-byte steps.
//   packet          MagicNumber 0xFACE @0, HeaderType @2 (0 = sonar),
//                   NumChansToFollow @4, NumBytesThisRecord @10 (whole packet).
//   XTFPINGHEADER   256 bytes: Year @14, Month..HSeconds @16..21,
//                   PingNumber @28, SensorSpeed [knots] @152,
//                   SensorYcoordinate (lat) @160, SensorXcoordinate (lon) @168
//                   (doubles), SensorDepth @192, SensorPrimaryAltitude @196,
//                   SensorPitch @204, SensorRoll @208, SensorHeading @212
//                   ([m] and [deg], floats).
//   XTFPINGCHANHEADER 64 bytes: ChannelNumber @0, SlantRange [m] @4,
//                   NumSamples @42; followed by NumSamples × BytesPerSample.
//
// Conventions of the result (SideScanPing.h): XTF stores the port channel far
// range first, so port rows are reversed to near range first; starboard rows are
// kept. 8-bit samples are widened to uint16 without scaling. A ping whose
// SensorXcoordinate and SensorYcoordinate are both 0 has no navigation.
// Times are UTC from the ping's date fields (hundredths of a second).
//
// Packets other than sonar pings are skipped and counted by HeaderType. A
// corrupt or truncated file raises InputError naming the file and the byte
// offset of the bad field.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "amm/sonar/SideScanPing.h"

namespace amm::sonar
{
struct XtfChannelInfo
{
    int type = 0;              ///< TypeOfChannel: 0 subbottom, 1 port, 2 starboard, 3 bathymetry
    int bytes_per_sample = 0;  ///< 1 or 2 for side-scan channels
    std::string name;          ///< ChannelName
    double frequency_khz = 0;  ///< Frequency
};

struct XtfFile
{
    std::string path;
    std::string sonar_name, recording_program;
    int nav_units = 0;  ///< 3 = latitude/longitude in degrees, 0 = metres
    std::vector<XtfChannelInfo> channels;
    std::vector<SideScanPing> pings;        ///< side-scan pings in file order
    size_t packets = 0;                     ///< all packets read
    std::map<int, size_t> skipped_by_type;  ///< HeaderType → packets skipped
    size_t pings_without_nav = 0;

    size_t skipped() const;
};

/// Reads a whole XTF file; throws InputError for unreadable, corrupt or
/// truncated files (message: "PATH: byte OFFSET: what was found, what was expected").
XtfFile readXtf(const std::string& path);
/// Parses XTF bytes in memory; `name` is used in messages.
XtfFile parseXtf(const std::vector<uint8_t>& bytes, const std::string& name);

}  // namespace amm::sonar
