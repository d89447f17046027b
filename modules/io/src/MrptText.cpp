#include "amm/io/MrptText.h"

#include <cstdint>
#include <fstream>
#include <limits>
#include <map>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

namespace amm::io
{
namespace
{
struct Row
{
    int line = 0;
    std::vector<std::string> fields;
};

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Data lines of a text file (comments and blank lines dropped), each split
/// into fields. Throws if the file cannot be opened or has no data line.
std::vector<Row> readRows(const std::string& path, const std::string& what)
{
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError(path + ": cannot open " + what + " file");
    std::vector<Row> rows;
    std::string line;
    for (int lineNo = 1; std::getline(f, line); ++lineNo)
    {
        for (char c : line)
            if ((static_cast<unsigned char>(c) < 0x20 && !isBlank(c)) || c == 0x7f)
                throw InputError(path + ": line " + std::to_string(lineNo) +
                                 ": binary data (control character), not a text " + what + " file");
        size_t i = 0;
        while (i < line.size() && isBlank(line[i])) ++i;
        if (i == line.size()) continue;
        if (line[i] == '%' || line[i] == '#' || line.compare(i, 2, "//") == 0) continue;
        Row r;
        r.line = lineNo;
        while (i < line.size())
        {
            size_t j = i;
            while (j < line.size() && !isBlank(line[j])) ++j;
            r.fields.push_back(line.substr(i, j - i));
            while (j < line.size() && isBlank(line[j])) ++j;
            i = j;
        }
        rows.push_back(std::move(r));
    }
    if (f.bad()) throw InputError(path + ": read error in " + what + " file");
    if (rows.empty())
        throw InputError(path + ": no data lines (empty, or only comments and blank lines): expected a " + what);
    return rows;
}

std::string at(const std::string& path, const Row& r) { return path + ": line " + std::to_string(r.line) + ": "; }

/// Every row must have the column count of the first one.
void checkColumns(const std::string& path, const std::vector<Row>& rows, const std::string& reading)
{
    const size_t n = rows.front().fields.size();
    for (const Row& r : rows)
        if (r.fields.size() != n)
            throw InputError(at(path, r) + std::to_string(r.fields.size()) + " fields, expected " + std::to_string(n) +
                             " as on line " + std::to_string(rows.front().line) + " (reading " + reading + ")");
}

double number(const std::string& path, const Row& r, size_t k, const std::string& reading)
{
    double v = 0;
    if (!parseDouble(r.fields[k], v))
        throw InputError(at(path, r) + "field " + std::to_string(k + 1) + " = " + r.fields[k] +
                         ": expected a finite number (reading " + reading + ")");
    return v;
}

long long integer(const std::string& path, const Row& r, size_t k, const std::string& what, long long lo, long long hi,
                  const std::string& reading)
{
    long long v = 0;
    if (!parseInt(r.fields[k], v) || v < lo || v > hi)
        throw InputError(at(path, r) + "field " + std::to_string(k + 1) + " = " + r.fields[k] + ": expected " + what +
                         " (reading " + reading + ")");
    return v;
}

bool pathFormOf(size_t columns, PathForm& form)
{
    switch (columns)
    {
        case 3:
            form = PathForm::XYPhi;
            return true;
        case 4:
            form = PathForm::TimeXYPhi;
            return true;
        case 6:
            form = PathForm::XYZYawPitchRoll;
            return true;
        case 7:
            form = PathForm::TimeXYZYawPitchRoll;
            return true;
        case 8:
            form = PathForm::Tum;
            return true;
        default:
            return false;
    }
}

const char* const kPathLayouts =
    "accepted: TUM 't x y z qx qy qz qw' (8), MRPT 'time x y phi' (4), 'time x y z yaw pitch roll' (7), "
    "'x y phi' (3), 'x y z yaw pitch roll' (6)";

std::vector<TimedPose2> parseMrptPath(const std::string& path, const std::vector<Row>& rows, PathForm form)
{
    const std::string reading = describe(form);
    checkColumns(path, rows, reading);
    bool timed = false;
    size_t cx = 0, cy = 1, cyaw = 2;
    switch (form)
    {
        case PathForm::TimeXYPhi:
            timed = true, cx = 1, cy = 2, cyaw = 3;
            break;
        case PathForm::TimeXYZYawPitchRoll:
            timed = true, cx = 1, cy = 2, cyaw = 4;
            break;
        case PathForm::XYPhi:
            cx = 0, cy = 1, cyaw = 2;
            break;
        case PathForm::XYZYawPitchRoll:
            cx = 0, cy = 1, cyaw = 3;
            break;
        case PathForm::Tum:
            throw InputError(path + ": TUM layout (8 columns) is not an MRPT path: use readGroundTruthPath");
    }
    std::vector<TimedPose2> out;
    out.reserve(rows.size());
    for (size_t i = 0; i < rows.size(); ++i)
    {
        const Row& r = rows[i];
        // Every field must be a number, also the ignored ones (z, pitch, roll).
        for (size_t k = 0; k < r.fields.size(); ++k) number(path, r, k, reading);
        TimedPose2 p;
        p.t = timed ? number(path, r, 0, reading) : static_cast<double>(i);
        p.x = number(path, r, cx, reading);
        p.y = number(path, r, cy, reading);
        p.yaw = number(path, r, cyaw, reading);
        if (timed && !out.empty() && !(p.t > out.back().t))
            throw InputError(at(path, r) + "field 1 = " + r.fields[0] + ": not after " + rows[i - 1].fields[0] +
                             " on line " + std::to_string(rows[i - 1].line) +
                             "; the first column (time or step) must increase strictly (reading " + reading + ")");
        out.push_back(p);
    }
    return out;
}

}  // namespace

const char* describe(PathForm form)
{
    switch (form)
    {
        case PathForm::Tum:
            return "TUM 't x y z qx qy qz qw' (8 columns)";
        case PathForm::TimeXYPhi:
            return "MRPT 'time x y phi' (4 columns)";
        case PathForm::TimeXYZYawPitchRoll:
            return "MRPT 'time x y z yaw pitch roll' (7 columns)";
        case PathForm::XYPhi:
            return "MRPT 'x y phi' (3 columns, one row per step)";
        case PathForm::XYZYawPitchRoll:
            return "MRPT 'x y z yaw pitch roll' (6 columns, one row per step)";
    }
    return "?";
}

const char* describe(LandmarkForm form)
{
    switch (form)
    {
        case LandmarkForm::IdXYZ:
            return "landmarks 'ID x y z' (4 columns)";
        case LandmarkForm::XYZ:
            return "landmarks 'x y z' (3 columns, IDs by row)";
        case LandmarkForm::BeaconMapText:
            return "MRPT CBeaconMap text 'ID x y z' + 8 covariance columns (12 columns)";
        case LandmarkForm::LandmarksMapText:
            return "MRPT CLandmarksMap text 'x y z type timesSeen timeLastSeen ID' (7 columns)";
    }
    return "?";
}

std::vector<TimedPose2> readMrptPath(const std::string& path, PathForm* form)
{
    const auto rows = readRows(path, "ground-truth path");
    const Row& first = rows.front();
    PathForm f = PathForm::XYPhi;
    if (!pathFormOf(first.fields.size(), f) || f == PathForm::Tum)
        throw InputError(at(path, first) + std::to_string(first.fields.size()) +
                         " columns: not an MRPT path layout (accepted: 'time x y phi' (4), "
                         "'time x y z yaw pitch roll' (7), 'x y phi' (3), 'x y z yaw pitch roll' (6)" +
                         std::string(first.fields.size() == 8 ? "; 8 columns is TUM: use readGroundTruthPath" : "") +
                         ")");
    auto out = parseMrptPath(path, rows, f);
    if (form) *form = f;
    return out;
}

std::vector<TimedPose2> readGroundTruthPath(const std::string& path, PathForm* form)
{
    const auto rows = readRows(path, "ground-truth path");
    const Row& first = rows.front();
    PathForm f = PathForm::Tum;
    if (!pathFormOf(first.fields.size(), f))
        throw InputError(at(path, first) + std::to_string(first.fields.size()) +
                         " columns: not a ground-truth path layout (" + kPathLayouts + ")");
    std::vector<TimedPose2> out;
    if (f == PathForm::Tum)
    {
        try
        {
            out = readTum(path);
        }
        catch (const InputError& e)
        {
            throw InputError(std::string(e.what()) + " (reading " + describe(f) + ", chosen from line " +
                             std::to_string(first.line) + ")");
        }
    }
    else
        out = parseMrptPath(path, rows, f);
    if (form) *form = f;
    return out;
}

BeaconMap readLandmarkMap(const std::string& path, LandmarkForm* form, std::optional<int> xyzFirstId)
{
    const auto rows = readRows(path, "landmark map");
    const Row& first = rows.front();
    LandmarkForm f = LandmarkForm::IdXYZ;
    switch (first.fields.size())
    {
        case 3:
            f = LandmarkForm::XYZ;
            break;
        case 4:
            f = LandmarkForm::IdXYZ;
            break;
        case 7:
            f = LandmarkForm::LandmarksMapText;
            break;
        case 12:
            f = LandmarkForm::BeaconMapText;
            break;
        default:
            throw InputError(at(path, first) + std::to_string(first.fields.size()) +
                             " columns: not a landmark map layout (accepted: 'ID x y z' (4), 'x y z' (3), MRPT "
                             "CBeaconMap text (12), MRPT CLandmarksMap text (7))");
    }
    const std::string reading = describe(f);
    if (f == LandmarkForm::XYZ && !xyzFirstId)
        throw InputError(at(path, first) +
                         "3 columns (x y z) carry no landmark IDs; give the first ID "
                         "(MRPT's simul-landmarks numbers from 1, simul-beacons from 0)");
    if (f == LandmarkForm::XYZ && *xyzFirstId < 0)
        throw InputError(path + ": first landmark ID " + std::to_string(*xyzFirstId) +
                         " for 'x y z' rows: must be >= 0");
    checkColumns(path, rows, reading);

    const long long maxId = std::numeric_limits<std::int32_t>::max();
    const std::string idWhat = "an integer landmark ID >= 0 (-1 is MRPT's INVALID_BEACON_ID)";
    BeaconMap map;
    std::map<long long, int> lineOfId;
    for (size_t i = 0; i < rows.size(); ++i)
    {
        const Row& r = rows[i];
        Beacon b;
        long long id = 0;
        size_t c0 = 0;  // column of x
        switch (f)
        {
            case LandmarkForm::XYZ:
                id = static_cast<long long>(*xyzFirstId) + static_cast<long long>(i);
                if (id > maxId) throw InputError(at(path, r) + "landmark ID " + std::to_string(id) + " out of range");
                break;
            case LandmarkForm::IdXYZ:
            case LandmarkForm::BeaconMapText:
                id = integer(path, r, 0, idWhat, 0, maxId, reading);
                c0 = 1;
                break;
            case LandmarkForm::LandmarksMapText:
                integer(path, r, 3, "5 (featBeacon, the landmark type MRPT's simulators write)", 5, 5, reading);
                integer(path, r, 4, "an integer count >= 0 (times seen)", 0, std::numeric_limits<long long>::max(),
                        reading);
                number(path, r, 5, reading);
                id = integer(path, r, 6, idWhat, 0, maxId, reading);
                break;
        }
        // The covariance columns are not used, but must be numbers too.
        for (size_t k = 4; f == LandmarkForm::BeaconMapText && k < r.fields.size(); ++k) number(path, r, k, reading);
        b.x = number(path, r, c0, reading);
        b.y = number(path, r, c0 + 1, reading);
        b.z = number(path, r, c0 + 2, reading);
        b.id = static_cast<int>(id);
        if (auto it = lineOfId.find(id); it != lineOfId.end())
            throw InputError(at(path, r) + "landmark ID " + std::to_string(id) + " already on line " +
                             std::to_string(it->second) + ": duplicate ID (reading " + reading + ")");
        lineOfId[id] = r.line;
        map.beacons.push_back(b);
    }
    if (form) *form = f;
    return map;
}

}  // namespace amm::io
