// The apps' figures: a JSON spec handed to modules/app/scripts/plots.py
// (matplotlib, Debian's /usr/bin/python3). The PNGs are staged in the run's
// output folder like every other output.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace amm::io
{
class OutputDir;
}

namespace amm::app
{
/// Stages `pngs` (names under `dir`, e.g. "seed_3/" or "") in `out`, puts
/// their temporary paths into spec["out"], runs plots.py on the spec and
/// removes the spec; throws std::runtime_error if the script fails.
void runPlots(nlohmann::json spec, const std::vector<std::string>& pngs, const std::string& dir, io::OutputDir& out);

}  // namespace amm::app
