#include "amm/app/Plots.h"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "amm/io/OutputDir.h"

namespace amm::app
{
void runPlots(nlohmann::json spec, const std::vector<std::string>& pngs, const std::string& dir, io::OutputDir& out)
{
    const std::string script = std::string(AMM_SOURCE_DIR) + "/modules/app/scripts/plots.py";
    for (const auto& p : pngs) spec["out"][p] = out.stage(dir + p);
    const std::string specPath = out.stage(dir + ".plot_spec.json");
    std::ofstream(specPath) << spec.dump();
    const std::string cmd = "/usr/bin/python3 '" + script + "' '" + specPath + "'";
    const int rc = std::system(cmd.c_str());
    out.discard(dir + ".plot_spec.json");
    if (rc != 0) throw std::runtime_error("plotting failed (exit " + std::to_string(rc) + "): " + cmd);
}

}  // namespace amm::app
