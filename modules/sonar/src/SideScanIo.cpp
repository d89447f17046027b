#include "amm/sonar/SideScanIo.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <fstream>
#include <memory>

#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"
#include "amm/sonar/CObservationSideScan.h"
#include "amm/sonar/XtfReader.h"

namespace amm::sonar
{
BlockRanges splitBlocks(size_t n, size_t k, size_t step)
{
    BlockRanges r;
    if (k == 0 || step == 0) return r;
    for (size_t b = 0; b < n; b += step)
    {
        r.emplace_back(b, std::min(n, b + k));
        if (b + k >= n) break;
    }
    return r;
}

SideScanInput loadSideScan(const std::string& path, size_t pings_per_block)
{
    SideScanInput in;
    in.path = path;
    char first = 0;
    {
        std::ifstream f(path, std::ios::binary);
        if (!f) throw InputError(path + ": cannot open input");
        f.read(&first, 1);
    }
    if (static_cast<unsigned char>(first) == 0x7B)
    {
        in.kind = "xtf";
        auto x = readXtf(path);
        in.pings = std::move(x.pings);
        in.packets = x.packets;
        in.skipped_by_type = x.skipped_by_type;
        in.blocks = splitBlocks(in.pings.size(), pings_per_block, pings_per_block);
        if (in.pings.empty()) throw InputError(path + ": XTF file has no side-scan pings");
        return in;
    }
    in.kind = "rawlog";
    size_t index = 0;
    auto take = [&](const mrpt::obs::CObservation::Ptr& o) {
        if (auto s = std::dynamic_pointer_cast<amm::CObservationSideScan>(o))
        {
            const size_t b = in.pings.size();
            in.pings.insert(in.pings.end(), s->pings.begin(), s->pings.end());
            in.blocks.emplace_back(b, in.pings.size());
        }
    };
    for (const auto& obj : io::readRawlog(path))
    {
        if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(obj))
            for (const auto& o : *sf) take(o);
        else if (auto o = std::dynamic_pointer_cast<mrpt::obs::CObservation>(obj))
            take(o);
        ++index;
    }
    if (in.pings.empty())
        throw InputError(path + ": rawlog has " + std::to_string(index) +
                             " records but no CObservationSideScan pings (expected a file from amm-xtf2rawlog)");
    return in;
}

void writeSideScanRawlog(const std::vector<SideScanPing>& pings, size_t k, const std::string& path)
{
    io::RawlogWriter w(path);
    for (const auto& [b, e] : splitBlocks(pings.size(), k, k))
    {
        mrpt::obs::CActionCollection acts;
        mrpt::obs::CSensoryFrame sf;
        auto o = std::make_shared<amm::CObservationSideScan>();
        o->sensorLabel = "SIDESCAN";
        o->pings.assign(pings.begin() + b, pings.begin() + e);
        o->updateTimestamp();
        sf.insert(o);
        w.write(acts);
        w.write(sf);
    }
    w.close();
}

}  // namespace amm::sonar
