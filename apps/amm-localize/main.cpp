// amm-localize CONFIG.ini --rawlog FILE --out DIR [--mode static|adaptive|oracle]
//              [--ground-truth FILE] [--true-params FILE] [--map FILE]
//              [--seed S] [--set SECTION.KEY=VALUE ...]
// Runs the particle filter over a rawlog (GUI-less playback) and writes
// trajectory.tum, steps.csv, summary.json and the effective config.ini.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "amm/app/Cli.h"
#include "amm/app/Localize.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/RawlogRun.h"
#include "amm/config/InputError.h"
#include "amm/io/OutputDir.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-localize", [&] {
        using namespace amm;
        auto options = app::rawlogRunOptions();
        options.push_back({"mode", true, false, "static (default), adaptive (online EM) or oracle"});
        options.push_back({"true-params", true, false, "true_params.csv for oracle mode (default: beside the rawlog)"});
        app::Cli cli(argc, argv, options, "amm-localize CONFIG.ini --rawlog FILE --out DIR [options]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const app::Mode mode = app::parseMode(cli.get("mode").value_or("static"));
        const app::RawlogRun in = app::loadRawlogRun(cli);
        const auto& cfg = in.cfg;
        const auto& ds = in.ds;
        const auto& map = in.map;
        const auto& rawlog = in.rawlog;
        const auto& ini = in.ini;
        const auto& truthFile = in.truth_file;
        const uint64_t seed = in.seed;
        std::cerr << "amm-localize: " << ds.steps.size() << " steps, " << map.beacons.size() << " beacons, "
                  << (cfg.sonar_landmarks ? "sonar landmarks, " : "") << cfg.filter.particles << " particles\n";
        const std::string trueParamsFile =
            cli.get("true-params").value_or((std::filesystem::path(rawlog).parent_path() / "true_params.csv").string());
        io::OutputDir out(cli.require("out"));
        const app::RunTrace run = app::withMotionModel(cfg.motion, [&](const auto& noise) {
            using Noise = std::decay_t<decltype(noise)>;
            using Motion = typename motion::ModelOf<Noise>::type;
            std::vector<Noise> trueParams;
            if (mode == app::Mode::Oracle)
            {
                if constexpr (std::is_same_v<Noise, motion::VelocityNoise>)
                    trueParams = app::readTrueParams(trueParamsFile, ds);
                else
                    throw InputError("--mode oracle needs the simulator's true_params.csv of a velocity-model run");
            }
            return app::runFilter<Motion>(cfg, ds, map, seed, mode, noise, &trueParams);
        });
        const auto truth = in.truthAtSteps();
        const app::ErrorFigures err = app::errorFigures(run, truth);

        out.write("trajectory.tum", app::formatTrajectory(run));
        out.write("steps.csv", app::formatStepsCsv(run, truth));
        out.write("config.ini", cfg.effectiveIni(seed));
        nlohmann::json j;
        j["app"] = "amm-localize";
        j["config"] = ini;
        j["rawlog"] = rawlog;
        j["ground_truth"] = truthFile ? nlohmann::json(*truthFile) : nlohmann::json(nullptr);
        j["mode"] = app::modeName(mode);
        j["log_evidence"] = run.log_evidence;
        j["em_updates"] = run.em_updates;
        j["seed"] = seed;
        j["steps"] = ds.steps.size();
        j["particles"] = cfg.filter.particles;
        j["wall_seconds"] = run.wall_seconds;
        j["steps_with_truth"] = err.steps_with_truth;
        const bool hasTruth = err.steps_with_truth > 0;
        j["rmse_xy"] = hasTruth ? nlohmann::json(err.rmse_xy) : nlohmann::json(nullptr);
        j["mean_err_xy"] = hasTruth ? nlohmann::json(err.mean_err_xy) : nlohmann::json(nullptr);
        j["rmse_yaw"] = hasTruth ? nlohmann::json(err.rmse_yaw) : nlohmann::json(nullptr);
        nlohmann::json params = nlohmann::json::object();
        for (const auto& n : run.param_names) params[n] = motion::parameter(run.params.back(), run.names, n);
        j["params"] = params;
        j["warnings"] = {{"rejected_observations", run.rejected_observations},
                         {"unknown_beacon_measurements", run.unknown_beacon_measurements},
                         {"em_failed_updates", run.em_failed_updates}};
        if (cfg.sonar_landmarks)
            j["sonar"] = app::sonarJson(run);
        j["versions"] = app::versionsJson();
        out.write("summary.json", j.dump(2) + "\n");
        out.commit();
        std::cerr << "amm-localize: done in " << run.wall_seconds << " s";
        if (hasTruth) std::cerr << ", rmse_xy " << err.rmse_xy;
        std::cerr << "\n";
        return 0;
    });
}
