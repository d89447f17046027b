#include "amm/app/SonarApps.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <mrpt/version.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "amm/data/Dataset.h"
#include "amm/config/IniReader.h"
#include "amm/app/Plots.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Tum.h"
#include "amm/sim/Summary.h"
#include "amm/sonar/SideScanIo.h"
#include "amm/sonar/XtfReader.h"
#include "amm/core/Math.h"

namespace fs = std::filesystem;

namespace amm::app
{
namespace
{
using sonar::BlockResult;
using sonar::SideScanPing;

/// printf-style formatting of one number.
std::string fmt(const char* f, double x)
{
    char b[64];
    std::snprintf(b, sizeof b, f, x);
    return b;
}

/// The image encoded as PNG bytes; `what` names it in the error.
std::string png(const cv::Mat& img, const std::string& what)
{
    std::vector<uchar> buf;
    if (!cv::imencode(".png", img, buf)) throw std::runtime_error("cannot encode " + what + " as PNG");
    return std::string(buf.begin(), buf.end());
}

/// Runs the plotting script modules/app/scripts/SCRIPT with the system Python
/// (matplotlib) on the CSVs, each written to a temporary file NAME_PID.csv
/// (removed afterwards), and the PNG to write; throws when the script fails.
void plot(const std::string& python, const std::string& script,
          const std::vector<std::pair<std::string, std::string>>& csvs, const std::string& png_path)
{
    const auto tmpDir = fs::temp_directory_path();
    const std::string tag = std::to_string(::getpid());
    std::string cmd = python + " " + std::string(AMM_SOURCE_DIR) + "/modules/app/scripts/" + script;
    std::vector<std::string> files;
    for (const auto& [name, text] : csvs)
    {
        files.push_back((tmpDir / (name + "_" + tag + ".csv")).string());
        std::ofstream(files.back()) << text;
        cmd += " " + files.back();
    }
    cmd += " " + png_path + " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    for (const auto& f : files) fs::remove(f);
    if (rc != 0) throw std::runtime_error("plot failed (" + cmd + ")");
}

/// Slant-range waterfall of all pings: port far range at the left, nadir in
/// the middle, starboard far range at the right; 1–99 % percentile stretch.
cv::Mat rawWaterfall(const std::vector<SideScanPing>& pings)
{
    size_t n = 0;
    for (const auto& p : pings) n = std::max({n, p.port.size(), p.stbd.size()});
    cv::Mat f(static_cast<int>(pings.size()), static_cast<int>(2 * n), CV_32F, cv::Scalar(0));
    for (int r = 0; r < f.rows; ++r)
    {
        const auto& p = pings[r];
        for (size_t i = 0; i < p.port.size(); ++i) f.at<float>(r, static_cast<int>(n - 1 - i)) = p.port[i];
        for (size_t i = 0; i < p.stbd.size(); ++i) f.at<float>(r, static_cast<int>(n + i)) = p.stbd[i];
    }
    std::vector<float> v(f.begin<float>(), f.end<float>());
    cv::Mat out;
    if (v.empty()) return cv::Mat(1, 1, CV_8U, cv::Scalar(0));
    std::sort(v.begin(), v.end());
    const float lo = v[v.size() / 100], hi = v[v.size() * 99 / 100];
    const double scale = hi > lo ? 255.0 / (hi - lo) : 0.0;
    f.convertTo(out, CV_8U, scale, -lo * scale);
    return out;
}

/// A side-scan input and its processed blocks.
struct Processed
{
    sonar::SideScanInput in;
    std::vector<BlockResult> blocks;
    std::map<std::string, size_t> warnings;
    double seconds = 0;
};

/// Loads the input (XTF or side-scan rawlog) and runs processBlock on each block
/// (for XTF, blocks of k pings starting every `step` pings).
Processed processAll(const std::string& path, size_t k, size_t step, const sonar::ProcessingParams& prm)
{
    Processed P;
    P.in = sonar::loadSideScan(path, k);
    if (P.in.kind == "xtf" && step != k) P.in.blocks = sonar::splitBlocks(P.in.pings.size(), k, step);
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& [b, e] : P.in.blocks)
    {
        P.blocks.push_back(sonar::processBlock(P.in.pings, b, e, prm));
        for (const auto& [kind, n] : P.blocks.back().warning_counts) P.warnings[kind] += n;
    }
    P.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return P;
}

/// Time from the first ping to the last [s].
double duration(const std::vector<SideScanPing>& p)
{
    return p.size() < 2 ? 0.0 : mrpt::Clock::toDouble(p.back().timestamp) - mrpt::Clock::toDouble(p.front().timestamp);
}

/// The figures of summary.json that amm-sonar-view and the overlap mode share.
nlohmann::json commonSummary(const Processed& P)
{
    nlohmann::json j;
    j["input"] = P.in.path;
    j["input_kind"] = P.in.kind;
    j["pings"] = P.in.pings.size();
    size_t nav = 0;
    for (const auto& p : P.in.pings) nav += p.has_nav;
    j["pings_with_nav"] = nav;
    j["duration_s"] = duration(P.in.pings);
    j["xtf_packets"] = P.in.packets;
    nlohmann::json sk = nlohmann::json::object();
    for (const auto& [t, n] : P.in.skipped_by_type) sk[std::to_string(t)] = n;
    j["xtf_skipped_packets_by_type"] = sk;
    j["blocks"] = P.blocks.size();
    size_t ok = 0, lm = 0;
    nlohmann::json per = nlohmann::json::array(), skipped = nlohmann::json::array();
    for (size_t i = 0; i < P.blocks.size(); ++i)
    {
        const auto& b = P.blocks[i];
        ok += b.ok;
        lm += b.landmarks.size();
        per.push_back(b.landmarks.size());
        if (!b.ok) skipped.push_back({{"block", i}, {"reason", b.skip_reason}});
    }
    j["blocks_processed"] = ok;
    j["blocks_skipped"] = skipped;
    j["landmarks"] = lm;
    j["landmarks_per_block"] = per;
    nlohmann::json w = nlohmann::json::object();
    for (const auto& [kind, n] : P.warnings) w[kind] = n;
    j["warnings"] = w;
    j["processing_s"] = P.seconds;
    j["realtime_factor"] = P.seconds > 0 ? duration(P.in.pings) / P.seconds : 0.0;
    return j;
}

/// Processed waterfall: every block's ground image, nadir centred, rows = pings,
/// its landmarks circled; their rows go to `landmarks_csv` (landmarks.csv).
cv::Mat processedWaterfall(const Processed& P, std::ostringstream& landmarks_csv)
{
    int P2 = 0;
    for (const auto& b : P.blocks) P2 = std::max(P2, b.ground.port_cols);
    cv::Mat proc(static_cast<int>(P.in.pings.size()), std::max(2 * P2, 1), CV_8UC3, cv::Scalar(0, 0, 0));
    auto& lm = landmarks_csv;
    lm << "block,first_ping,landmark,ping,row,col,x_m,y_m,response,size_px\n";
    for (size_t bi = 0; bi < P.blocks.size(); ++bi)
    {
        const auto& b = P.blocks[bi];
        if (!b.ok) continue;
        const int off = P2 - b.ground.port_cols;
        const cv::Mat g(b.ground.rows, b.ground.cols, CV_8UC1, const_cast<uint8_t*>(b.image.data()));
        cv::Mat bgr;
        cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
        bgr.copyTo(proc(cv::Rect(off, static_cast<int>(b.first_ping), b.ground.cols, b.ground.rows)));
        for (size_t k = 0; k < b.landmarks.size(); ++k)
        {
            const auto& L = b.landmarks[k];
            const cv::Point2f c(L.col + off, L.row + b.first_ping);
            cv::circle(proc, c, std::max(3, static_cast<int>(L.size_px / 2)), cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
            cv::drawMarker(proc, c, cv::Scalar(0, 255, 255), cv::MARKER_CROSS, 5, 1);
            lm << bi << "," << b.first_ping << "," << k << "," << fmt("%.2f", b.first_ping + L.row) << ","
               << fmt("%.2f", L.row) << "," << fmt("%.2f", L.col) << "," << fmt("%.3f", L.x_m) << ","
               << fmt("%.3f", L.y_m) << "," << fmt("%.5f", L.response) << "," << fmt("%.2f", L.size_px) << "\n";
        }
        cv::line(proc, cv::Point(0, static_cast<int>(b.first_ping)), cv::Point(proc.cols - 1, static_cast<int>(b.first_ping)),
                 cv::Scalar(0, 160, 0), 1);
    }
    return proc;
}

/// A waterfall image with axes (pings and time down, metres across, port and
/// starboard labelled), resampled by plots.py to a size a screen shows.
void writeWaterfall(const Processed& P, const cv::Mat& image, const std::string& name, const std::string& what,
                    double half_width_m, const std::string& x_label, io::OutputDir& out)
{
    out.write("." + name, png(image, what));
    nlohmann::json spec{{"kind", "waterfall"},
                        {"image", out.stagedPath("." + name)},
                        {"half_width_m", half_width_m},
                        {"x_label", x_label},
                        {"pings", P.in.pings.size()},
                        {"title", fs::path(P.in.path).filename().string() + ": " + what}};
    if (!P.in.pings.empty())
    {
        spec["t0_s"] = 0.0;
        spec["t1_s"] = mrpt::Clock::toDouble(P.in.pings.back().timestamp) - mrpt::Clock::toDouble(P.in.pings.front().timestamp);
    }
    runPlots(spec, {name}, "", out);
    out.discard("." + name);
}

/// pings.csv: time, navigation (empty fields without) and sample counts of each ping.
std::string pingsCsv(const std::vector<SideScanPing>& pings)
{
    std::ostringstream csv;
    csv << "ping,time_unix,lat_deg,lon_deg,heading_deg,speed_mps,altitude_m,depth_m,samples_port,samples_stbd\n";
    for (size_t i = 0; i < pings.size(); ++i)
    {
        const auto& p = pings[i];
        csv << i << "," << fmt("%.3f", mrpt::Clock::toDouble(p.timestamp)) << ",";
        if (p.has_nav)
            csv << fmt("%.8f", p.lat_deg) << "," << fmt("%.8f", p.lon_deg) << ","
                << fmt("%.3f", p.heading_rad / kDegToRad) << "," << fmt("%.4f", p.speed_mps) << ",";
        else
            csv << ",,,,";  // no navigation: empty fields
        csv << fmt("%.3f", p.altitude_m) << "," << (p.has_nav ? fmt("%.3f", p.depth_m) : std::string()) << ","
            << p.port.size() << "," << p.stbd.size() << "\n";
    }
    return csv.str();
}
}  // namespace

std::string convertXtfToRawlog(const std::string& in, const std::string& out, size_t k)
{
    if (k == 0) throw InputError("--pings-per-block must be >= 1");
    const auto x = sonar::readXtf(in);
    if (x.pings.empty()) throw InputError(in + ": XTF file has no side-scan pings");
    const std::string tmp = out + ".partial-" + std::to_string(::getpid());
    try
    {
        sonar::writeSideScanRawlog(x.pings, k, tmp);
        std::error_code ec;
        fs::rename(tmp, out, ec);
        if (ec) throw InputError(out + ": cannot move output into place (" + ec.message() + ")");
    }
    catch (...)
    {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
    std::ostringstream s;
    s << in << ": " << x.pings.size() << " pings (" << x.pings_without_nav << " without navigation) in "
      << sonar::splitBlocks(x.pings.size(), k, k).size() << " blocks of up to " << k << " → " << out << "; packets "
      << x.packets << ", skipped " << x.skipped();
    for (const auto& [t, n] : x.skipped_by_type) s << " [type " << t << ": " << n << "]";
    return s.str();
}

std::string runSonarView(const SonarViewOptions& o)
{
    const Processed P = processAll(o.input, o.pings_per_block, o.pings_per_block, o.processing);
    io::OutputDir out(o.out_dir);
    std::ostringstream lm;
    const cv::Mat processed = processedWaterfall(P, lm);
    writeWaterfall(P, rawWaterfall(P.in.pings), "waterfall_raw.png", "raw waterfall (slant range)",
                   P.in.pings.empty() ? 0.0 : P.in.pings.front().slant_range_m, "slant range [m]", out);
    writeWaterfall(P, processed, "waterfall_processed.png",
                   "processed waterfall (ground range; keypoints circled, block starts green)",
                   0.5 * processed.cols * o.processing.ground_resolution_m, "ground range [m]", out);
    out.write("landmarks.csv", lm.str());
    out.write("pings.csv", pingsCsv(P.in.pings));
    out.write("config.ini", o.effective_ini);
    auto j = commonSummary(P);
    j["app"] = "amm-sonar-view";
    j["pings_per_block"] = o.pings_per_block;
    out.write("summary.json", j.dump(2) + "\n");
    out.commit();

    std::ostringstream s;
    s << o.input << ": " << P.in.pings.size() << " pings, " << P.blocks.size() << " blocks ("
      << j["blocks_processed"].get<size_t>() << " processed), " << j["landmarks"].get<size_t>() << " landmarks → "
      << o.out_dir;
    return s.str();
}

namespace
{
/// blocks.csv: one row per block (first ping, length, keypoints, landmarks, why skipped).
std::string blocksCsv(const Processed& P)
{
    std::ostringstream bcsv;
    bcsv << "block,first_ping,pings,ok,keypoints_detected,landmarks,skip_reason\n";
    for (size_t i = 0; i < P.blocks.size(); ++i)
    {
        const auto& b = P.blocks[i];
        bcsv << i << "," << b.first_ping << "," << b.num_pings << "," << b.ok << "," << b.keypoints_detected << ","
             << b.landmarks.size() << ",\"" << b.skip_reason << "\"\n";
    }
    return bcsv.str();
}

/// Counts over the block pairs of the overlap mode, for summary.json.
struct OverlapTally
{
    size_t overlap = 0, fitted = 0, row_exact = 0, matched_overlap = 0;
    size_t disjoint = 0, matches_disjoint = 0;
    std::vector<double> dx_err;  ///< fitted dx − navigation offset, overlapping pairs [m]
};

/// One pair of blocks A, B (B starting later) and the motion fitted between them.
struct BlockPair
{
    size_t a = 0, b = 0, shared = 0;  ///< block indices, pings they share
    sonar::BlockMotion m;
    double nav_m = 0;          ///< navigation distance from A's reference ping to B's [m]
    double row_shift = NAN;    ///< median row shift of the inliers (NaN without inliers)
    long offset_pings = 0;     ///< B.first_ping − A.first_ping
};

/// The pair (a, b): rigid fit, navigation offset, median row shift of the inliers.
BlockPair fitPair(const Processed& P, const SonarMotionOptions& o, size_t a, size_t b, size_t shared)
{
    const auto& A = P.blocks[a];
    const auto& B = P.blocks[b];
    BlockPair q;
    q.a = a, q.b = b, q.shared = shared;
    q.m = sonar::estimateBlockMotion(A.landmarks, B.landmarks, o.overlap.match);
    q.offset_pings = static_cast<long>(B.first_ping) - static_cast<long>(A.first_ping);
    // Navigation distance from A's reference ping to B's, in A's along-track metres.
    q.nav_m = sonar::alongTrackOffsets(P.in.pings, A.first_ping, B.first_ping + 1, o.processing.ping_spacing_m).back();
    std::vector<double> rs;
    for (const auto& mm : q.m.matches)
        if (mm.inlier) rs.push_back(A.landmarks[mm.a].row - B.landmarks[mm.b].row);
    q.row_shift = std::nan("");
    if (!rs.empty())
    {
        std::sort(rs.begin(), rs.end());
        q.row_shift = rs.size() % 2 ? rs[rs.size() / 2] : 0.5 * (rs[rs.size() / 2 - 1] + rs[rs.size() / 2]);
    }
    return q;
}

/// Adds the pair to the counts: a control without shared pings, or an overlapping pair.
void tally(const BlockPair& q, OverlapTally& t)
{
    if (q.shared == 0)
    {
        ++t.disjoint;
        t.matches_disjoint += q.m.matches.size();
        return;
    }
    ++t.overlap;
    t.matched_overlap += q.m.matches.empty() ? 0 : 1;
    if (q.m.ok)
    {
        ++t.fitted;
        t.dx_err.push_back(q.m.dx_m - q.nav_m);
        if (std::abs(q.row_shift - q.offset_pings) < 0.5) ++t.row_exact;
    }
}

/// The pair's row of motion.csv.
std::string motionCsvRow(const Processed& P, const BlockPair& q)
{
    const auto& A = P.blocks[q.a];
    const auto& B = P.blocks[q.b];
    const auto& m = q.m;
    std::ostringstream csv;
    csv << q.a << "," << q.b << "," << A.first_ping << "," << B.first_ping << "," << q.shared << ","
        << A.landmarks.size() << "," << B.landmarks.size() << "," << m.matches.size() << "," << m.inliers << ","
        << m.ok << "," << (m.ok ? fmt("%.4f", m.dx_m) : "") << "," << (m.ok ? fmt("%.4f", m.dy_m) : "") << ","
        << (m.ok ? fmt("%.4f", m.dheading_rad * 180 / M_PI) : "") << "," << (m.ok ? fmt("%.4f", m.rms_m) : "")
        << "," << fmt("%.4f", q.nav_m) << "," << (std::isnan(q.row_shift) ? "" : fmt("%.2f", q.row_shift)) << ","
        << q.offset_pings << "\n";
    return csv.str();
}

/// motion.csv, the "pairs" of summary.json and their counts: every pair of
/// processed blocks that share pings, and the next one beyond, as a control
/// without shared pings.
std::string overlapPairs(const Processed& P, const SonarMotionOptions& o, nlohmann::json& pairs, OverlapTally& t)
{
    std::string csv =
        "block_a,block_b,first_ping_a,first_ping_b,shared_pings,landmarks_a,landmarks_b,matches,inliers,ok,"
        "dx_m,dy_m,dheading_deg,rms_m,nav_offset_m,row_shift_pings,block_offset_pings\n";
    pairs = nlohmann::json::array();
    for (size_t a = 0; a < P.blocks.size(); ++a)
        for (size_t b = a + 1; b < P.blocks.size(); ++b)
        {
            const size_t aEnd = P.blocks[a].first_ping + P.blocks[a].num_pings;
            const size_t shared = P.blocks[b].first_ping < aEnd ? aEnd - P.blocks[b].first_ping : 0;
            if (P.blocks[a].ok && P.blocks[b].ok)
            {
                const BlockPair q = fitPair(P, o, a, b, shared);
                tally(q, t);
                csv += motionCsvRow(P, q);
                pairs.push_back({{"block_a", a}, {"block_b", b}, {"shared_pings", shared},
                                 {"matches", q.m.matches.size()}, {"inliers", q.m.inliers}, {"ok", q.m.ok},
                                 {"why", q.m.why}});
            }
            if (shared == 0) break;  // one pair without shared pings per block, as a control
        }
    return csv;
}

/// summary.json of the overlap mode.
nlohmann::json motionSummary(const Processed& P, const SonarMotionOptions& o, OverlapTally t,
                             const nlohmann::json& pairs)
{
    auto j = commonSummary(P);
    j["app"] = "amm-sonar-motion";
    j["pings_per_block"] = o.pings_per_block;
    j["step_pings"] = o.step_pings;
    j["overlapping_pairs"] = t.overlap;
    j["overlapping_pairs_with_matches"] = t.matched_overlap;
    j["overlapping_pairs_fitted"] = t.fitted;
    j["overlapping_pairs_row_shift_equals_block_offset"] = t.row_exact;
    j["disjoint_pairs"] = t.disjoint;
    j["disjoint_pairs_matches"] = t.matches_disjoint;
    if (!t.dx_err.empty())
    {
        std::sort(t.dx_err.begin(), t.dx_err.end());
        j["median_dx_minus_nav_offset_m"] = t.dx_err[t.dx_err.size() / 2];
    }
    j["note"] =
        "Overlapping blocks of one waterfall share pings, so a keypoint's shift between them equals the block "
        "offset by construction (docs/sonar.md): this checks the pipeline, it does not observe motion.";
    j["pairs"] = pairs;
    return j;
}
}  // namespace

std::string runSonarMotion(const SonarMotionOptions& o)
{
    if (o.step_pings == 0 || o.pings_per_block == 0) throw InputError("block length and step must be >= 1");
    sonar::ProcessingParams processing = o.processing;
    processing.max_keypoints_per_block = o.overlap.max_keypoints_per_block;
    const Processed P = processAll(o.input, o.pings_per_block, o.step_pings, processing);
    io::OutputDir out(o.out_dir);
    const std::string bcsv = blocksCsv(P);
    out.write("blocks.csv", bcsv);
    nlohmann::json pairs;
    OverlapTally t;
    const std::string csv = overlapPairs(P, o, pairs, t);
    out.write("motion.csv", csv);
    out.write("config.ini", o.effective_ini);
    const auto j = motionSummary(P, o, t, pairs);
    plot(o.python, "plot_sonar_motion.py", {{"amm_sonar_motion", csv}, {"amm_sonar_blocks", bcsv}},
         out.stage("motion.png"));
    out.write("summary.json", j.dump(2) + "\n");
    out.commit();

    std::ostringstream s;
    s << o.input << ": " << P.blocks.size() << " blocks, " << t.overlap << " overlapping pairs, " << t.fitted
      << " fitted, " << t.row_exact << " with row shift = block offset → " << o.out_dir;
    if (t.fitted == 0 && t.overlap > 0)
        log::warn("no overlapping pair fitted: " + std::to_string(t.overlap - t.matched_overlap) +
                  " had no match, the others fewer than [sonar_motion] min_inliers = " +
                  std::to_string(o.overlap.match.min_inliers) + " RANSAC inliers (see pairs[].why in summary.json); "
                  "more keypoints per block ([sonar_motion] max_keypoints_per_block = " +
                  std::to_string(o.overlap.max_keypoints_per_block) +
                  ") or a looser [sonar_motion] ratio give more matches");
    return s.str();
}

namespace
{
/// Whether the file starts like an XTF file (FileFormat 0x7B).
bool isXtf(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    char c = 0;
    return f.get(c) && static_cast<unsigned char>(c) == 0x7B;
}

/// Whether the file is a mission rawlog whose every step has a velocity action (the DVL).
bool hasVelocityActions(const std::string& path)
{
    try
    {
        const auto ds = data::loadRawlog(path);
        for (const auto& s : ds.steps)
            if (!std::holds_alternative<motion::VelocityControl>(s.u)) return false;
        return !ds.steps.empty();
    }
    catch (const std::exception&)
    {
        return false;  // not a mission rawlog: the overlap mode reports what is wrong with it
    }
}

/// A CSV number, empty when not finite.
std::string num(double x, const char* f = "%.4f") { return std::isfinite(x) ? fmt(f, x) : std::string(); }

/// A JSON number, null when not finite.
nlohmann::json numOrNull(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
}  // namespace

SonarMotionMode selectSonarMotionMode(const std::string& requested, const std::string& input,
                                      std::string& ground_truth)
{
    if (requested == "overlap") return SonarMotionMode::Overlap;
    if (requested == "revisit") return SonarMotionMode::Revisit;
    if (requested != "auto")
        throw InputError("--mode " + requested + ": expected auto, overlap or revisit");
    if (!ground_truth.empty()) return SonarMotionMode::Revisit;
    if (isXtf(input)) return SonarMotionMode::Overlap;
    const fs::path beside = fs::path(input).parent_path() / "ground_truth.tum";
    std::error_code ec;
    if (!fs::exists(beside, ec) || !hasVelocityActions(input)) return SonarMotionMode::Overlap;
    ground_truth = beside.string();
    return SonarMotionMode::Revisit;
}

namespace
{
/// The mission rawlog (not an XTF file) and its truth, if given.
data::Dataset loadMission(const SonarRevisitOptions& o, std::vector<io::TimedPose2>& truth)
{
    if (isXtf(o.input))
        throw InputError(o.input + ": an XTF file has no DVL velocity actions; the revisit mode needs a "
                                       "mission rawlog (amm-simulate) — use --mode overlap");
    data::Dataset ds = data::loadRawlog(o.input);
    if (!o.ground_truth.empty()) truth = io::readTum(o.ground_truth);
    return ds;
}

/// estimateRevisits, with the truth file named in truth-fit errors.
sonar::RevisitResult estimateNamingTruth(const data::Dataset& ds, const std::vector<io::TimedPose2>& truth,
                                         const SonarRevisitOptions& o)
{
    try
    {
        return sonar::estimateRevisits(ds, truth, o.revisit, o.processing);
    }
    catch (const InputError& e)
    {
        const std::string m = e.what();
        if (m.rfind("ground truth:", 0) == 0) throw InputError(o.ground_truth + ": " + m.substr(14));
        throw;
    }
}

/// windows.csv: each window's steps, DVL reference pose and landmarks, or why not processed.
std::string windowsCsv(const sonar::RevisitResult& R)
{
    std::ostringstream wcsv;
    wcsv << "window,first_step,ref_step,t_ref_s,dvl_x_m,dvl_y_m,dvl_heading_deg,ok,keypoints_detected,landmarks,"
            "skip_reason\n";
    for (size_t i = 0; i < R.windows.size(); ++i)
    {
        const auto& w = R.windows[i];
        wcsv << i << "," << w.first_step << "," << w.ref_step << "," << fmt("%.3f", w.t_ref) << ","
             << fmt("%.3f", w.dvl_ref.x) << "," << fmt("%.3f", w.dvl_ref.y) << ","
             << fmt("%.3f", w.dvl_ref.yaw * 180 / M_PI) << "," << w.ok << "," << w.keypoints_detected << ","
             << w.landmarks.size() << ",\"" << w.why << "\"\n";
    }
    return wcsv.str();
}

/// pairs.csv: each candidate pair's sonar, DVL and true motion and their errors
/// (empty fields where there is none).
std::string pairsCsv(const sonar::RevisitResult& R)
{
    const double deg = 180 / M_PI;
    std::ostringstream csv;
    csv << "pair,window_a,window_b,step_a,step_b,t_a_s,t_b_s,time_gap_s,opposite,landmarks_a,landmarks_b,matches,"
           "inliers,ok,rms_m,sonar_dx_m,sonar_dy_m,sonar_dheading_deg,dvl_dx_m,dvl_dy_m,dvl_dheading_deg,"
           "truth_dx_m,truth_dy_m,truth_dheading_deg,sonar_error_m,dvl_error_m,sonar_heading_error_deg,"
           "dvl_heading_error_deg,why\n";
    for (size_t i = 0; i < R.pairs.size(); ++i)
    {
        const auto& p = R.pairs[i];
        const auto& A = R.windows[p.a];
        const auto& B = R.windows[p.b];
        const bool ok = p.sonar.ok;
        const double nan = std::nan("");
        csv << i << "," << p.a << "," << p.b << "," << A.ref_step << "," << B.ref_step << "," << fmt("%.3f", A.t_ref)
            << "," << fmt("%.3f", B.t_ref) << "," << fmt("%.3f", B.t_ref - A.t_ref) << "," << p.opposite << ","
            << A.landmarks.size() << "," << B.landmarks.size() << "," << p.sonar.matches.size() << ","
            << p.sonar.inliers << "," << ok << "," << num(ok ? p.sonar.rms_m : nan) << ","
            << num(ok ? p.sonar.dx_m : nan) << "," << num(ok ? p.sonar.dy_m : nan) << ","
            << num(ok ? p.sonar.dheading_rad * deg : nan) << "," << num(p.dvl.x) << "," << num(p.dvl.y) << ","
            << num(p.dvl.yaw * deg) << "," << num(p.has_truth ? p.truth.x : nan) << ","
            << num(p.has_truth ? p.truth.y : nan) << "," << num(p.has_truth ? p.truth.yaw * deg : nan) << ","
            << num(ok && p.has_truth ? p.sonar_error_m : nan) << "," << num(p.has_truth ? p.dvl_error_m : nan)
            << "," << num(ok && p.has_truth ? p.sonar_heading_error_rad * deg : nan) << ","
            << num(p.has_truth ? p.dvl_heading_error_rad * deg : nan) << ",\"" << p.sonar.why << "\"\n";
    }
    return csv.str();
}

/// j["seed"]: the seed of the simulation, from amm-simulate's summary.json
/// beside the rawlog (null when there is none; a warning when it is unreadable).
void simulationSeed(const std::string& input, nlohmann::json& j)
{
    j["seed"] = nullptr;
    const fs::path sj = fs::path(input).parent_path() / "summary.json";
    std::ifstream f(sj);
    if (!f) return;
    try
    {
        const auto s = nlohmann::json::parse(f);
        if (s.contains("seed")) j["seed"] = s["seed"];
    }
    catch (const std::exception&)
    {
        j["warnings"]["unreadable_simulation_summary"] = 1;
    }
}

/// summary.json of the revisit mode.
nlohmann::json revisitSummary(const SonarRevisitOptions& o, const data::Dataset& ds, const sonar::RevisitResult& R,
                              const sonar::RevisitStats& st, double seconds)
{
    nlohmann::json j;
    j["app"] = "amm-sonar-motion";
    j["mode"] = "revisit";
    j["input"] = o.input;
    j["ground_truth"] = o.ground_truth.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.ground_truth);
    j["steps"] = ds.steps.size();
    j["windows"] = R.windows.size();
    size_t wok = 0;
    for (const auto& w : R.windows) wok += w.ok;
    j["windows_processed"] = wok;
    j["pairs_tried"] = st.pairs;
    j["pairs_fitted"] = st.fitted;
    j["pairs_compared"] = st.compared;
    size_t opp = 0, oppFit = 0;
    for (const auto& p : R.pairs) opp += p.opposite, oppFit += p.opposite && p.sonar.ok;
    j["pairs_opposite_headings"] = opp;
    j["pairs_opposite_headings_fitted"] = oppFit;
    j["sonar_error_m"] = {{"median", numOrNull(st.sonar_median_m)}, {"p90", numOrNull(st.sonar_p90_m)}};
    j["dvl_error_m"] = {{"median", numOrNull(st.dvl_median_m)}, {"p90", numOrNull(st.dvl_p90_m)}};
    j["sonar_over_dvl_median"] = numOrNull(st.ratio_median);
    j["sonar_heading_abs_error_deg_median"] = numOrNull(st.sonar_heading_median_deg);
    j["dvl_heading_abs_error_deg_median"] = numOrNull(st.dvl_heading_median_deg);
    j["note"] =
        "Errors over the fitted pairs with a ground truth: sonar = |rigid fit (dx, dy) - truth|, dvl = |DVL "
        "dead reckoning between the two window references - truth| (the drift accumulated in between). Pairs "
        "are chosen from the DVL alone.";
    nlohmann::json w = nlohmann::json::object();
    for (const auto& [kind, n] : R.warnings) w[kind] = n;
    j["warnings"] = w;
    simulationSeed(o.input, j);
    config::IniWriter cfg;
    o.processing.toIni(cfg);
    o.revisit.toIni(cfg);
    j["config"] = cfg.str();
    j["versions"] = {{"amm", sim::projectVersion()}, {"mrpt", MRPT_version_str}, {"opencv", CV_VERSION}};
    j["processing_s"] = seconds;
    return j;
}

/// The one-line report of the revisit mode.
std::string revisitReport(const SonarRevisitOptions& o, const sonar::RevisitResult& R, const sonar::RevisitStats& st)
{
    std::ostringstream s;
    s << o.input << ": revisit mode, " << R.windows.size() << " windows, " << st.pairs << " candidate pairs, "
      << st.fitted << " fitted";
    if (st.compared > 0)
        s << "; displacement error median sonar " << fmt("%.3f", st.sonar_median_m) << " m, DVL "
          << fmt("%.3f", st.dvl_median_m) << " m";
    for (const auto& [kind, n] : R.warnings) s << "; warning " << kind << " ×" << n;
    s << " → " << o.out_dir;
    return s.str();
}
}  // namespace

std::string runSonarRevisit(const SonarRevisitOptions& o)
{
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<io::TimedPose2> truth;
    const data::Dataset ds = loadMission(o, truth);
    const sonar::RevisitResult R = estimateNamingTruth(ds, truth, o);
    const sonar::RevisitStats st = sonar::summarize(R);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    io::OutputDir out(o.out_dir);
    out.write("windows.csv", windowsCsv(R));
    const std::string csv = pairsCsv(R);
    out.write("pairs.csv", csv);
    out.write("config.ini", o.effective_ini);
    const nlohmann::json j = revisitSummary(o, ds, R, st, seconds);
    plot(o.python, "plot_sonar_revisit.py", {{"amm_sonar_revisit", csv}}, out.stage("revisit.png"));
    out.write("summary.json", j.dump(2) + "\n");
    out.commit();
    return revisitReport(o, R, st);
}

}  // namespace amm::app
