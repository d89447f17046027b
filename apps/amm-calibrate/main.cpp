// amm-calibrate CONFIG.ini --rawlog FILE --out DIR [--ground-truth FILE] [--map FILE]
//               [--seed S] [--calibrated-rawlog] [--set SECTION.KEY=VALUE ...]
// Batch EM over a whole rawlog (app::Calibrate): learns the motion-noise
// parameters and writes them as an INI section to paste (learned_motion.ini),
// the EM trace (em_trace.csv), the filter run with the learned noise
// (steps.csv, trajectory.tum), summary.json and the effective config.ini.
#include <iostream>

#include "amm/app/Calibrate.h"
#include "amm/app/Cli.h"
#include "amm/io/OutputDir.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-calibrate", [&] {
        using namespace amm;
        auto options = app::rawlogRunOptions();
        options.push_back({"calibrated-rawlog", false, false,
                           "odometry model: also write calibrated.rawlog, the input with every "
                           "CActionRobotMovement2D's noise recomputed with the fitted mmGaussian "
                           "(for MRPT's pf-localization / ro-localization)"});
        options.push_back({"no-plots", false, false, "skip trajectory.png, error.png and em_trace.png"});
        const app::Cli cli(argc, argv, options, "amm-calibrate CONFIG.ini --rawlog FILE --out DIR [options]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const app::RawlogRun in = app::loadRawlogRun(cli);
        io::OutputDir out(cli.require("out"));
        app::Calibrate(in, {cli.has("calibrated-rawlog"), !cli.has("no-plots")}).run(out);
        out.commit();
        return 0;
    });
}
