// The work of the sonar apps (amm-xtf2rawlog, amm-sonar-view, amm-sonar-motion),
// as functions tests can call; each app's main.cpp only parses its command line.
// The sonar algorithms and the I/O of sonar data are in modules/sonar; this is
// the app layer over them: CSV, JSON and PNG outputs, the plots (scripts in
// modules/app/scripts) and the output folders. Every output goes through
// io::OutputDir or a temporary name, so a failed run leaves no partial output.
#pragma once

#include <string>

#include "amm/sonar/BlockMotion.h"
#include "amm/sonar/RevisitMotion.h"
#include "amm/sonar/SonarProcessing.h"

namespace amm::app
{
/// Default block length: 64 pings ≈ 7.3 s ≈ 7.7 m along track on the Iver2
/// file, comparable with the 2 × ~28 m swath, and long enough for SIFT's
/// coarser octaves; 461 pings give 7 full blocks and one of 13.
constexpr size_t kDefaultPingsPerBlock = 64;

/// XTF → rawlog of CObservationSideScan blocks (written to a temporary name,
/// renamed into place). Returns a one-line report.
std::string convertXtfToRawlog(const std::string& in, const std::string& out, size_t pings_per_block);

struct SonarViewOptions
{
    std::string input, out_dir;
    size_t pings_per_block = kDefaultPingsPerBlock;  ///< for XTF input
    sonar::ProcessingParams processing;
    std::string effective_ini;  ///< written as config.ini
};
/// Writes waterfall_raw.png, waterfall_processed.png, pings.csv,
/// landmarks.csv, config.ini, summary.json. Returns a one-line report.
std::string runSonarView(const SonarViewOptions& o);

struct SonarMotionOptions
{
    std::string input, out_dir;
    size_t pings_per_block = kDefaultPingsPerBlock;
    size_t step_pings = kDefaultPingsPerBlock / 2;  ///< block start every step pings
    sonar::ProcessingParams processing;  ///< its max_keypoints_per_block is replaced by overlap's
    sonar::OverlapMotionConfig overlap;
    std::string effective_ini;
    std::string python = "/usr/bin/python3";  ///< with matplotlib, for the plot
};
/// Writes motion.csv, blocks.csv, motion.png, config.ini, summary.json.
std::string runSonarMotion(const SonarMotionOptions& o);

/// How amm-sonar-motion pairs images: `overlap` (overlapping blocks of one
/// waterfall, XTF or side-scan rawlog) or `revisit` (windows of a simulated
/// mission that image the same seabed at different times, RevisitMotion.h).
enum class SonarMotionMode
{
    Overlap,
    Revisit
};

/// Resolves --mode (`auto`, `overlap`, `revisit`). `auto` is `revisit` when a
/// ground truth is given, or when the input is a rawlog with velocity actions
/// (the DVL) and `ground_truth.tum` lies beside it (then `ground_truth` is set
/// to that file); otherwise `overlap`. Throws InputError for an unknown mode.
SonarMotionMode selectSonarMotionMode(const std::string& requested, const std::string& input,
                                      std::string& ground_truth);

struct SonarRevisitOptions
{
    std::string input, out_dir;
    std::string ground_truth;  ///< TUM x_0..x_T; empty: no comparison with the truth
    sonar::ProcessingParams processing;
    sonar::RevisitConfig revisit;
    std::string effective_ini;
    std::string python = "/usr/bin/python3";  ///< with matplotlib, for the plot
};
/// Revisit mode: writes pairs.csv, windows.csv, revisit.png, config.ini,
/// summary.json. Returns a one-line report.
std::string runSonarRevisit(const SonarRevisitOptions& o);

}  // namespace amm::app
