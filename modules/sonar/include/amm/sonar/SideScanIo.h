// Loading side-scan pings from an XTF file or a rawlog of CObservationSideScan,
// and writing such rawlogs.
//
// Rawlog layout written here: MRPT's actions–observations format (docs/data-formats.md),
// one (empty CActionCollection, CSensoryFrame) pair per block, the frame holding
// one CObservationSideScan with sensorLabel "SIDESCAN". Both stock
// `rawlog-edit --info` and mrpt::obs::CRawlog read it; the reader below also
// accepts observations-only rawlogs.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "amm/sonar/SideScanPing.h"

namespace amm::sonar
{
/// [first, end) ping index ranges.
using BlockRanges = std::vector<std::pair<size_t, size_t>>;

/// Blocks of `k` pings starting every `step` pings; the last block may be
/// shorter (all pings are covered when step == k).
BlockRanges splitBlocks(size_t n, size_t k, size_t step);

struct SideScanInput
{
    std::string path;
    std::string kind;  ///< "xtf" or "rawlog"
    std::vector<SideScanPing> pings;
    BlockRanges blocks;  ///< XTF: blocks of pings_per_block; rawlog: as stored
    size_t packets = 0;  ///< XTF packets read (0 for rawlogs)
    std::map<int, size_t> skipped_by_type;
};

/// Reads `path` (XTF if it starts with the XTF format byte 0x7B, else a rawlog).
/// Throws InputError for unreadable input or a rawlog without side-scan blocks.
SideScanInput loadSideScan(const std::string& path, size_t pings_per_block);

/// Writes the pings as blocks of `k` (the last one shorter) to `path`. Not
/// atomic by itself: write to a temporary name and rename.
void writeSideScanRawlog(const std::vector<SideScanPing>& pings, size_t k, const std::string& path);

}  // namespace amm::sonar
