// amm-simulate CONFIG.ini --out DIR [--seed S] [--set SECTION.KEY=VALUE ...]
//
// Simulates the thesis world (ini/thesis.ini) and writes into DIR:
// simulation.rawlog, ground_truth.tum, map.ini, true_params.csv, config.ini
// (the effective configuration, seed included) and summary.json. With a
// [sonar] section the rawlog holds a side-scan block per step and the DVL as
// the velocity input, and no beacon ranges. With a [laser] section it is the
// laser world: odometry actions and laser scans on a grid, map.gridmap.gz
// instead of map.ini, true_params.csv with the odometry noise. Outputs
// appear only when the whole run succeeded.
#include <chrono>
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/config/IniReader.h"
#include "amm/app/Localize.h"
#include "amm/app/ProjectConfig.h"
#include "amm/io/OutputDir.h"
#include "amm/sim/SimConfig.h"
#include "amm/sim/Simulator.h"
#include "amm/sim/Summary.h"
#include "amm/sonar/SonarSimulator.h"

#include <optional>

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-simulate", [&] {
        using namespace amm;
        const app::Cli cli(argc, argv,
                           {{"out", true, false, "output folder (created if needed)"},
                            {"seed", true, false, "random seed (default: [simulation] seed)"},
                            {"set", true, true, "override SECTION.KEY=VALUE of the configuration"}},
                           "amm-simulate CONFIG.ini --out DIR [--seed S] [--set SECTION.KEY=VALUE ...]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const auto t0 = std::chrono::steady_clock::now();
        const std::string config = cli.positional(0, "CONFIG.ini");
        const std::string outDir = cli.require("out");

        // The whole project configuration is validated, so the same INI drives
        // every app; the simulator uses its own sections.
        const app::ProjectConfig project = app::loadProjectConfig(config, cli.all("set"));
        sim::SimConfig cfg = project.sim;
        if (cli.has("seed"))
            cfg.seed = static_cast<uint64_t>(cli.getInt("seed", 0, 0, std::numeric_limits<long long>::max()));

        if (project.laser)
        {
            // The laser world: odometry and scans on a grid ([laser]).
            const auto map = app::loadLaserWorldMap(project);
            std::cerr << "amm-simulate: laser world, " << cfg.steps << " steps on " << map->describe() << ", "
                      << cfg.changes.size() << " changes, seed " << cfg.seed << std::endl;
            sim::LaserSimStats st;
            const sim::SimResult result = sim::simulateLaser(cfg, *project.laser, map, cfg.seed, &st);
            io::OutputDir out(outDir);
            sim::writeLaserOutputs(cfg, result, *map, out);
            out.write("config.ini", project.effectiveIni(cfg.seed));
            const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            out.write("summary.json", app::laserSimSummary(project, cfg, result, st, *map, wall).dump(2) + "\n");
            out.commit();
            std::cerr << "amm-simulate: wrote " << outDir << " (" << st.laps << " laps, " << wall << " s)" << std::endl;
            return 0;
        }
        // What the filter will see and what changes, as it is simulated.
        std::string changes;
        for (const auto& c : cfg.changes) changes += (changes.empty() ? "" : "; ") + c.text();
        if (project.sonar)
        {
            const auto& d = project.sonar->dvl_changes;  // STEP STD_V STD_W triples
            for (size_t i = 0; i + 2 < d.size(); i += 3)
                changes += (changes.empty() ? "" : "; ") + std::to_string(static_cast<int>(d[i])) + " DVL std " +
                           config::formatDouble(d[i + 1]) + " m/s, " + config::formatDouble(d[i + 2]) + " rad/s";
        }
        std::cerr << "amm-simulate: " << cfg.steps << " steps, sensor: "
                  << (project.sonar ? std::string("side-scan sonar (no beacon ranges)")
                     : cfg.sensor == sim::SimConfig::Sensor::RangeBearing
                         ? std::to_string(cfg.numLandmarks()) + " landmarks (range and bearing)"
                         : std::to_string(cfg.numLandmarks()) + " beacons (ranges)")
                  << ", changes: " << (changes.empty() ? std::string("none") : changes) << ", seed " << cfg.seed
                  << std::endl;
        sim::SimResult result = sim::simulate(cfg, cfg.seed);
        std::optional<sonar::SonarSimStats> sonarStats;
        if (project.sonar)
        {
            // Side-scan blocks on the true path; the DVL replaces the controls
            // and the beacon ranges are dropped (sonar landmarks alone).
            sonarStats = sonar::addSonar(result, *project.sonar, cfg.seed);
            std::cerr << "amm-simulate: sonar: " << sonarStats->blocks << " blocks of " << project.sonar->pings_per_step
                      << " pings, " << sonarStats->features << " seabed features, " << sonarStats->noise_lines
                      << " noise lines" << std::endl;
        }

        io::OutputDir out(outDir);
        sim::writeOutputs(cfg, result, out);
        out.write("config.ini", project.effectiveIni(cfg.seed));
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        auto summary = sim::summaryJson(cfg, result, wall);
        if (sonarStats)
            summary["sonar"] = app::sonarJson(*sonarStats);
        out.write("summary.json", summary.dump(2) + "\n");
        out.commit();
        std::cerr << "amm-simulate: wrote " << outDir << " (" << wall << " s)" << std::endl;
        return 0;
    });
}
