// amm-sonar-motion IN --out DIR [--mode auto|overlap|revisit] [--ground-truth FILE]
//                  [--pings-per-block K] [--step S] [--ini FILE] [--set SECTION.KEY=VALUE]
// Overlap mode: landmark matching and rigid motion between overlapping blocks
// of one waterfall (BlockMotion.h). Revisit mode: windows of a simulated
// mission that image the same seabed at different times, sonar vs DVL vs truth
// (RevisitMotion.h).
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/SonarApps.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-sonar-motion", [&] {
        const amm::app::Cli cli(
            argc, argv,
            {{"out", true, false, "output folder"},
             {"mode", true, false,
              "auto (default): revisit when a ground truth is given, or the rawlog has DVL velocity actions and "
              "ground_truth.tum lies beside it; else overlap"},
             {"ground-truth", true, false, "TUM poses x_0..x_T of the mission (revisit mode)"},
             {"pings-per-block", true, false, "pings per block (default 64; overlap mode)"},
             {"step", true, false, "a block starts every STEP pings (default 32: half overlap; overlap mode)"},
             {"ini", true, false, "INI file with [sonar_processing], [sonar_motion] and [sonar_revisit]"},
             {"set", true, true, "override SECTION.KEY=VALUE"}},
            "amm-sonar-motion IN(.xtf|.rawlog) --out DIR");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const std::string input = cli.positional(0, "IN");
        std::string truth = cli.get("ground-truth").value_or("");
        const auto mode = amm::app::selectSonarMotionMode(cli.get("mode").value_or("auto"), input, truth);
        // The whole project configuration: any of the project's INI files will do.
        const auto cfg = amm::app::loadProjectConfig(cli.get("ini").value_or(""), cli.all("set"));
        const amm::sonar::ProcessingParams& processing = cfg.sonar_processing;
        const amm::sonar::OverlapMotionConfig& overlap = cfg.sonar_motion;
        const amm::sonar::RevisitConfig& revisit = cfg.sonar_revisit;
        if (mode == amm::app::SonarMotionMode::Revisit)
        {
            if (cli.has("pings-per-block") || cli.has("step"))
                throw amm::InputError("--pings-per-block and --step apply to the overlap mode; the revisit "
                                          "mode uses the rawlog's blocks ([sonar_revisit] window_blocks)");
            amm::app::SonarRevisitOptions o;
            o.input = input;
            o.out_dir = cli.require("out");
            o.ground_truth = truth;
            o.processing = processing;
            o.revisit = revisit;
            amm::config::IniWriter w;
            processing.toIni(w);
            revisit.toIni(w);
            o.effective_ini = w.str();
            std::cout << amm::app::runSonarRevisit(o) << std::endl;
            return 0;
        }
        if (!truth.empty()) throw amm::InputError("--ground-truth applies to the revisit mode only");
        amm::app::SonarMotionOptions o;
        o.input = input;
        o.out_dir = cli.require("out");
        o.pings_per_block = static_cast<size_t>(
            cli.getInt("pings-per-block", static_cast<long long>(o.pings_per_block), 1, 1000000));
        o.step_pings = static_cast<size_t>(cli.getInt("step", static_cast<long long>(o.pings_per_block / 2 > 0 ? o.pings_per_block / 2 : 1), 1, 1000000));
        o.processing = processing;
        o.overlap = overlap;
        amm::config::IniWriter w;
        o.processing.toIni(w);
        o.overlap.toIni(w);
        o.effective_ini = w.str();
        std::cout << amm::app::runSonarMotion(o) << std::endl;
        return 0;
    });
}
