#include "amm/io/Tum.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

namespace amm::io
{
std::string formatTum(const std::vector<TimedPose2>& poses)
{
    std::string out = "# timestamp tx ty tz qx qy qz qw\n";
    char buf[256];
    for (const auto& p : poses)
    {
        std::snprintf(buf, sizeof(buf), "%.6f %.9g %.9g 0 0 0 %.9g %.9g\n", p.t, p.x, p.y, std::sin(p.yaw / 2),
                      std::cos(p.yaw / 2));
        out += buf;
    }
    return out;
}

std::vector<TimedPose2> readTum(const std::string& path)
{
    std::ifstream f(path);
    if (!f) throw InputError(path + ": cannot open trajectory file");
    std::vector<TimedPose2> out;
    std::string line;
    for (int lineNo = 1; std::getline(f, line); ++lineNo)
    {
        if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
        std::istringstream is(line);
        std::string tok;
        double v[8];
        int n = 0;
        while (is >> tok)
        {
            if (n == 8 || !parseDouble(tok, v[n]))
                throw InputError(path + ": line " + std::to_string(lineNo) + ": field " + std::to_string(n + 1) + " = " +
                                 tok + ": expected 8 finite numbers (t x y z qx qy qz qw)");
            ++n;
        }
        if (n != 8)
            throw InputError(path + ": line " + std::to_string(lineNo) + ": " + std::to_string(n) +
                             " fields, expected 8 (t x y z qx qy qz qw)");
        // yaw of the rotation (qx, qy, qz, qw) about z
        const double yaw = std::atan2(2 * (v[7] * v[6] + v[4] * v[5]), 1 - 2 * (v[5] * v[5] + v[6] * v[6]));
        out.push_back({v[0], v[1], v[2], yaw});
    }
    if (out.empty()) throw InputError(path + ": no poses in trajectory file");
    return out;
}

}  // namespace amm::io
