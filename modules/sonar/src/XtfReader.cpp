#include "amm/sonar/XtfReader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <sstream>

#include "amm/config/InputError.h"
#include "amm/core/Math.h"

namespace amm::sonar
{
namespace
{
constexpr size_t kFileHeaderBytes = 1024;
constexpr size_t kChanInfoOffset = 256, kChanInfoBytes = 128;
constexpr size_t kPingHeaderBytes = 256, kChanHeaderBytes = 64;
constexpr uint16_t kPacketMagic = 0xFACE;
constexpr uint8_t kFileFormat = 0x7B;
constexpr int kHeaderSonar = 0;
constexpr int kChannelPort = 1, kChannelStbd = 2;
constexpr double kKnotToMps = 1852.0 / 3600.0;

/// Bounds-checked little-endian reads from the file image.
class Bytes
{
   public:
    Bytes(const std::vector<uint8_t>& b, std::string name) : b_(b), name_(std::move(name)) {}
    size_t size() const { return b_.size(); }

    template <class T>
    T get(size_t off, const char* field) const
    {
        need(off, sizeof(T), field);
        T v;
        std::memcpy(&v, b_.data() + off, sizeof(T));  // XTF is little-endian, like every target here
        return v;
    }
    std::string str(size_t off, size_t n, const char* field) const
    {
        need(off, n, field);
        const char* p = reinterpret_cast<const char*>(b_.data() + off);
        return std::string(p, strnlen(p, n));
    }
    const uint8_t* ptr(size_t off) const { return b_.data() + off; }
    void need(size_t off, size_t n, const char* field) const
    {
        if (off + n > b_.size())
            fail(off, std::string(field) + ": needs " + std::to_string(n) + " bytes but the file ends at byte " +
                          std::to_string(b_.size()) + " (truncated file)");
    }
    [[noreturn]] void fail(size_t off, const std::string& what) const
    {
        throw InputError(name_ + ": byte " + std::to_string(off) + ": " + what);
    }

   private:
    const std::vector<uint8_t>& b_;
    std::string name_;
};

std::string hex(unsigned v)
{
    std::ostringstream s;
    s << "0x" << std::uppercase << std::hex << v;
    return s.str();
}

mrpt::Clock::time_point pingTime(const Bytes& b, size_t off)
{
    const int year = b.get<uint16_t>(off + 14, "Year");
    const int month = b.get<uint8_t>(off + 16, "Month"), day = b.get<uint8_t>(off + 17, "Day");
    const int hour = b.get<uint8_t>(off + 18, "Hour"), minute = b.get<uint8_t>(off + 19, "Minute");
    const int second = b.get<uint8_t>(off + 20, "Second"), hsec = b.get<uint8_t>(off + 21, "HSeconds");
    if (year < 1970 || month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 ||
        second > 60 || hsec > 99)
    {
        std::ostringstream s;
        s << "ping time " << year << "-" << month << "-" << day << " " << hour << ":" << minute << ":" << second
          << "." << hsec << " is not a valid date and time";
        b.fail(off + 14, s.str());
    }
    std::tm tm{};
    tm.tm_year = year - 1900;
    tm.tm_mon = month - 1;
    tm.tm_mday = day;
    tm.tm_hour = hour;
    tm.tm_min = minute;
    tm.tm_sec = second;
    const time_t t = timegm(&tm);
    return mrpt::Clock::fromDouble(static_cast<double>(t) + hsec / 100.0);
}

/// XTFFILEHEADER with its CHANINFO array (into `x`); returns the header's size
/// in bytes, where the first packet starts.
size_t readFileHeader(const Bytes& b, XtfFile& x)
{
    const auto format = b.get<uint8_t>(0, "FileFormat");
    if (format != kFileFormat)
        b.fail(0, "FileFormat " + hex(format) + " is not XTF (expected " + hex(kFileFormat) + ")");
    b.need(0, kFileHeaderBytes, "XTFFILEHEADER");
    x.recording_program = b.str(2, 8, "RecordingProgramName");
    x.sonar_name = b.str(18, 16, "SonarName");
    x.nav_units = b.get<uint16_t>(164, "NavUnits");
    const size_t nChannels = size_t(b.get<uint16_t>(166, "NumberOfSonarChannels")) +
                             b.get<uint16_t>(168, "NumberOfBathymetryChannels") +
                             b.get<uint8_t>(170, "NumberOfSnippetChannels") +
                             b.get<uint8_t>(171, "NumberOfForwardLookArrays") +
                             b.get<uint16_t>(172, "NumberOfEchoStrengthChannels") +
                             b.get<uint8_t>(174, "NumberOfInterferometryChannels");
    // More than 6 channels continue the CHANINFO array past byte 1024; the
    // header then fills whole 1024-byte blocks.
    const size_t chanEnd = kChanInfoOffset + std::max<size_t>(nChannels, 6) * kChanInfoBytes;
    const size_t headerBytes = (chanEnd + kFileHeaderBytes - 1) / kFileHeaderBytes * kFileHeaderBytes;
    b.need(0, headerBytes, "XTFFILEHEADER with its CHANINFO");
    for (size_t c = 0; c < nChannels; ++c)
    {
        const size_t o = kChanInfoOffset + c * kChanInfoBytes;
        XtfChannelInfo ci;
        ci.type = b.get<uint8_t>(o, "TypeOfChannel");
        ci.bytes_per_sample = b.get<uint16_t>(o + 6, "BytesPerSample");
        ci.name = b.str(o + 12, 16, "ChannelName");
        ci.frequency_khz = b.get<float>(o + 32, "Frequency");
        x.channels.push_back(ci);
    }
    return headerBytes;
}

/// The fields every packet starts with.
struct PacketHeader
{
    int type = 0;         ///< HeaderType
    uint32_t nbytes = 0;  ///< NumBytesThisRecord: the whole packet
};

/// Packet header at `off`, checked: magic number, a size that fits in the file.
PacketHeader readPacketHeader(const Bytes& b, size_t off)
{
    const auto magic = b.get<uint16_t>(off, "MagicNumber");
    if (magic != kPacketMagic)
        b.fail(off, "packet MagicNumber " + hex(magic) + " (expected " + hex(kPacketMagic) + ")");
    PacketHeader h;
    h.type = b.get<uint8_t>(off + 2, "HeaderType");
    h.nbytes = b.get<uint32_t>(off + 10, "NumBytesThisRecord");
    if (h.nbytes < 14)
        b.fail(off + 10, "NumBytesThisRecord = " + std::to_string(h.nbytes) + " (expected at least 14)");
    if (off + h.nbytes > b.size())
        b.fail(off, "packet of type " + std::to_string(h.type) + " claims " + std::to_string(h.nbytes) +
                        " bytes but only " + std::to_string(b.size() - off) + " remain (truncated file)");
    return h;
}

/// Time, navigation and altitude of the XTFPINGHEADER at `off` (navigation only
/// when its coordinates are not both 0; lat/lon only when nav_units is 3).
void readPingHeader(const Bytes& b, size_t off, int nav_units, SideScanPing& p)
{
    p.timestamp = pingTime(b, off);
    const double lat = b.get<double>(off + 160, "SensorYcoordinate");
    const double lon = b.get<double>(off + 168, "SensorXcoordinate");
    p.has_nav = !(lat == 0.0 && lon == 0.0);
    if (p.has_nav)
    {
        if (nav_units == 3)
        {
            p.lat_deg = lat;
            p.lon_deg = lon;
            if (!(std::abs(lat) <= 90.0) || !(std::abs(lon) <= 360.0))
                b.fail(off + 160, "SensorYcoordinate/SensorXcoordinate = " + std::to_string(lat) + ", " +
                                      std::to_string(lon) + " are not latitude/longitude in degrees");
        }
        else
        {
            p.lat_deg = p.lon_deg = std::nan("");  // projected coordinates: not kept
        }
        p.speed_mps = b.get<float>(off + 152, "SensorSpeed") * kKnotToMps;
        p.heading_rad = b.get<float>(off + 212, "SensorHeading") * kDegToRad;
        p.depth_m = b.get<float>(off + 192, "SensorDepth");
        p.pitch_rad = b.get<float>(off + 204, "SensorPitch") * kDegToRad;
        p.roll_rad = b.get<float>(off + 208, "SensorRoll") * kDegToRad;
    }
    p.altitude_m = b.get<float>(off + 196, "SensorPrimaryAltitude");
}

/// `ns` samples of `bps` bytes (1 or 2) at `off`, widened to uint16 without scaling.
std::vector<uint16_t> readSamples(const Bytes& b, size_t off, size_t ns, int bps)
{
    std::vector<uint16_t> row(ns);
    const uint8_t* s = b.ptr(off);
    for (size_t i = 0; i < ns; ++i)
    {
        if (bps == 1)
            row[i] = s[i];
        else
            std::memcpy(&row[i], s + 2 * i, 2);
    }
    return row;
}

/// Slant ranges of the side-scan channels of one ping (−1: channel absent).
struct PingRanges
{
    double port = -1, stbd = -1;
    size_t stbd_off = 0;  ///< byte of the starboard SlantRange, for messages
};

/// One XTFPINGCHANHEADER at `co` and its samples (side-scan rows into `p`,
/// port reversed to near range first); returns where the next channel starts.
size_t readChannel(const Bytes& b, size_t co, size_t end, int c, int nchan, const XtfFile& x, SideScanPing& p,
                   PingRanges& ranges)
{
    if (co + kChanHeaderBytes > end)
        b.fail(co, "XTFPINGCHANHEADER " + std::to_string(c) + " of " + std::to_string(nchan) +
                       " runs past the end of its packet at byte " + std::to_string(end));
    const int chNum = b.get<uint16_t>(co, "ChannelNumber");
    if (chNum >= static_cast<int>(x.channels.size()))
        b.fail(co, "ChannelNumber " + std::to_string(chNum) + " but the file header declares " +
                       std::to_string(x.channels.size()) + " channels");
    const auto& ci = x.channels[chNum];
    const double slant = b.get<float>(co + 4, "SlantRange");
    const auto ns = b.get<uint32_t>(co + 42, "NumSamples");
    const int bps = ci.bytes_per_sample;
    const size_t so = co + kChanHeaderBytes;
    const bool sideScan = ci.type == kChannelPort || ci.type == kChannelStbd;
    if (sideScan && bps != 1 && bps != 2)
        b.fail(kChanInfoOffset + chNum * kChanInfoBytes + 6,
               "BytesPerSample = " + std::to_string(bps) + " for side-scan channel " + std::to_string(chNum) +
                   " (expected 1 or 2)");
    const size_t dataBytes = size_t(ns) * size_t(std::max(bps, 0));
    if (so + dataBytes > end)
        b.fail(co + 42, "NumSamples = " + std::to_string(ns) + " × " + std::to_string(bps) +
                            " bytes runs past the end of its packet at byte " + std::to_string(end));
    if (sideScan)
    {
        if (!(slant > 0) || !std::isfinite(slant))
            b.fail(co + 4, "SlantRange = " + std::to_string(slant) + " (expected > 0)");
        std::vector<uint16_t> row = readSamples(b, so, ns, bps);
        if (ci.type == kChannelPort)
        {
            std::reverse(row.begin(), row.end());  // far range first in XTF
            p.port = std::move(row);
            ranges.port = slant;
        }
        else
        {
            p.stbd = std::move(row);
            ranges.stbd = slant;
            ranges.stbd_off = co + 4;
        }
    }
    return so + dataBytes;
}

/// The sonar packet [off, end) as a side-scan ping; false for a sonar packet
/// without side-scan channels.
bool readSonarPacket(const Bytes& b, size_t off, size_t end, const XtfFile& x, SideScanPing& p)
{
    if (end - off < kPingHeaderBytes)
        b.fail(off + 10, "NumBytesThisRecord = " + std::to_string(end - off) +
                             " is smaller than the 256-byte XTFPINGHEADER");
    readPingHeader(b, off, x.nav_units, p);
    const int nchan = b.get<uint16_t>(off + 4, "NumChansToFollow");
    size_t co = off + kPingHeaderBytes;
    PingRanges ranges;
    for (int c = 0; c < nchan; ++c) co = readChannel(b, co, end, c, nchan, x, p, ranges);
    if (ranges.port < 0 && ranges.stbd < 0) return false;
    if (ranges.port > 0 && ranges.stbd > 0 && std::abs(ranges.port - ranges.stbd) > 1e-3 * ranges.port)
        b.fail(ranges.stbd_off, "starboard SlantRange " + std::to_string(ranges.stbd) + " m differs from port " +
                                    std::to_string(ranges.port) + " m (one range per ping is supported)");
    p.slant_range_m = ranges.port > 0 ? ranges.port : ranges.stbd;
    return true;
}

}  // namespace

size_t XtfFile::skipped() const
{
    size_t n = 0;
    for (const auto& [type, count] : skipped_by_type) n += count;
    return n;
}

XtfFile readXtf(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError(path + ": cannot open XTF file");
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (f.bad()) throw InputError(path + ": read error");
    return parseXtf(bytes, path);
}

XtfFile parseXtf(const std::vector<uint8_t>& data, const std::string& name)
{
    const Bytes b(data, name);
    XtfFile x;
    x.path = name;
    size_t off = readFileHeader(b, x);
    while (off < b.size())
    {
        const PacketHeader h = readPacketHeader(b, off);
        ++x.packets;
        const size_t end = off + h.nbytes;
        SideScanPing p;
        if (h.type != kHeaderSonar || !readSonarPacket(b, off, end, x, p))
        {
            ++x.skipped_by_type[h.type];  // not a sonar packet, or one without side-scan channels
            off = end;
            continue;
        }
        x.pings_without_nav += p.has_nav ? 0 : 1;
        x.pings.push_back(std::move(p));
        off = end;
    }
    return x;
}

}  // namespace amm::sonar
