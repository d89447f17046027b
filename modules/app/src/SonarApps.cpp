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
#include "amm/io/IniReader.h"
#include "amm/io/InputError.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Tum.h"
#include "amm/sim/Summary.h"
#include "amm/sonar/SideScanIo.h"
#include "amm/sonar/XtfReader.h"

namespace fs = std::filesystem;

namespace amm::app
{
namespace
{
using namespace sonar;  // the sonar algorithms and I/O this app layer drives

std::string fmt(const char* f, double x)
{
    char b[64];
    std::snprintf(b, sizeof b, f, x);
    return b;
}

std::string png(const cv::Mat& img, const std::string& what)
{
    std::vector<uchar> buf;
    if (!cv::imencode(".png", img, buf)) throw std::runtime_error("cannot encode " + what + " as PNG");
    return std::string(buf.begin(), buf.end());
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

struct Processed
{
    SideScanInput in;
    std::vector<BlockResult> blocks;
    std::map<std::string, size_t> warnings;
    double seconds = 0;
};

Processed processAll(const std::string& path, size_t k, size_t step, const ProcessingParams& prm)
{
    Processed P;
    P.in = loadSideScan(path, k);
    if (P.in.kind == "xtf" && step != k) P.in.blocks = splitBlocks(P.in.pings.size(), k, step);
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& [b, e] : P.in.blocks)
    {
        P.blocks.push_back(processBlock(P.in.pings, b, e, prm));
        for (const auto& [kind, n] : P.blocks.back().warning_counts) P.warnings[kind] += n;
    }
    P.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return P;
}

double duration(const std::vector<SideScanPing>& p)
{
    return p.size() < 2 ? 0.0 : mrpt::Clock::toDouble(p.back().timestamp) - mrpt::Clock::toDouble(p.front().timestamp);
}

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
}  // namespace

std::string convertXtfToRawlog(const std::string& in, const std::string& out, size_t k)
{
    if (k == 0) throw io::InputError("--pings-per-block must be >= 1");
    const auto x = readXtf(in);
    if (x.pings.empty()) throw io::InputError(in + ": XTF file has no side-scan pings");
    const std::string tmp = out + ".partial-" + std::to_string(::getpid());
    try
    {
        writeSideScanRawlog(x.pings, k, tmp);
        std::error_code ec;
        fs::rename(tmp, out, ec);
        if (ec) throw io::InputError(out + ": cannot move output into place (" + ec.message() + ")");
    }
    catch (...)
    {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
    std::ostringstream s;
    s << in << ": " << x.pings.size() << " pings (" << x.pings_without_nav << " without navigation) in "
      << splitBlocks(x.pings.size(), k, k).size() << " blocks of up to " << k << " → " << out << "; packets "
      << x.packets << ", skipped " << x.skipped();
    for (const auto& [t, n] : x.skipped_by_type) s << " [type " << t << ": " << n << "]";
    return s.str();
}

std::string runSonarView(const SonarViewOptions& o)
{
    const Processed P = processAll(o.input, o.pings_per_block, o.pings_per_block, o.processing);
    io::OutputDir out(o.out_dir);

    out.write("waterfall_raw.png", png(rawWaterfall(P.in.pings), "raw waterfall"));

    // Processed waterfall: every block's ground image, nadir centred, rows = pings.
    int P2 = 0;
    for (const auto& b : P.blocks) P2 = std::max(P2, b.ground.port_cols);
    cv::Mat proc(static_cast<int>(P.in.pings.size()), std::max(2 * P2, 1), CV_8UC3, cv::Scalar(0, 0, 0));
    std::ostringstream lm;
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
    out.write("waterfall_processed.png", png(proc, "processed waterfall"));
    out.write("landmarks.csv", lm.str());

    std::ostringstream csv;
    csv << "ping,time_unix,lat_deg,lon_deg,heading_deg,speed_mps,altitude_m,depth_m,samples_port,samples_stbd\n";
    for (size_t i = 0; i < P.in.pings.size(); ++i)
    {
        const auto& p = P.in.pings[i];
        csv << i << "," << fmt("%.3f", mrpt::Clock::toDouble(p.timestamp)) << ",";
        if (p.has_nav)
            csv << fmt("%.8f", p.lat_deg) << "," << fmt("%.8f", p.lon_deg) << ","
                << fmt("%.3f", p.heading_rad * 180.0 / M_PI) << "," << fmt("%.4f", p.speed_mps) << ",";
        else
            csv << ",,,,";  // no navigation: empty fields
        csv << fmt("%.3f", p.altitude_m) << "," << (p.has_nav ? fmt("%.3f", p.depth_m) : std::string()) << ","
            << p.port.size() << "," << p.stbd.size() << "\n";
    }
    out.write("pings.csv", csv.str());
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

std::string runSonarMotion(const SonarMotionOptions& o)
{
    if (o.step_pings == 0 || o.pings_per_block == 0) throw io::InputError("block length and step must be >= 1");
    const Processed P = processAll(o.input, o.pings_per_block, o.step_pings, o.processing);
    io::OutputDir out(o.out_dir);

    std::ostringstream bcsv;
    bcsv << "block,first_ping,pings,ok,keypoints_detected,landmarks,skip_reason\n";
    for (size_t i = 0; i < P.blocks.size(); ++i)
    {
        const auto& b = P.blocks[i];
        bcsv << i << "," << b.first_ping << "," << b.num_pings << "," << b.ok << "," << b.keypoints_detected << ","
             << b.landmarks.size() << ",\"" << b.skip_reason << "\"\n";
    }
    out.write("blocks.csv", bcsv.str());

    // Every pair of blocks that share pings (and the next one beyond, as a
    // control without shared pings).
    std::ostringstream csv;
    csv << "block_a,block_b,first_ping_a,first_ping_b,shared_pings,landmarks_a,landmarks_b,matches,inliers,ok,"
           "dx_m,dy_m,dheading_deg,rms_m,nav_offset_m,row_shift_pings,block_offset_pings\n";
    nlohmann::json pairs = nlohmann::json::array();
    size_t nOverlap = 0, nOk = 0, nRowExact = 0, nMatchedOverlap = 0, nMatchesDisjoint = 0, nDisjoint = 0;
    std::vector<double> dxErr;
    for (size_t a = 0; a < P.blocks.size(); ++a)
        for (size_t b = a + 1; b < P.blocks.size(); ++b)
        {
            const auto& A = P.blocks[a];
            const auto& B = P.blocks[b];
            const size_t aEnd = A.first_ping + A.num_pings;
            const size_t shared = B.first_ping < aEnd ? aEnd - B.first_ping : 0;
            const bool control = shared == 0;
            if (!A.ok || !B.ok)
            {
                if (control) break;
                continue;
            }
            const auto m = estimateBlockMotion(A.landmarks, B.landmarks, o.matching);
            const long offsetPings = static_cast<long>(B.first_ping) - static_cast<long>(A.first_ping);
            // Navigation distance from A's reference ping to B's, in A's along-track metres.
            const auto nav = alongTrackOffsets(P.in.pings, A.first_ping, B.first_ping + 1, o.processing.ping_spacing_m);
            std::vector<double> rs;
            for (const auto& mm : m.matches)
                if (mm.inlier) rs.push_back(A.landmarks[mm.a].row - B.landmarks[mm.b].row);
            double rowShift = std::nan("");
            if (!rs.empty())
            {
                std::sort(rs.begin(), rs.end());
                rowShift = rs.size() % 2 ? rs[rs.size() / 2] : 0.5 * (rs[rs.size() / 2 - 1] + rs[rs.size() / 2]);
            }
            if (control)
            {
                ++nDisjoint;
                nMatchesDisjoint += m.matches.size();
            }
            else
            {
                ++nOverlap;
                nMatchedOverlap += m.matches.empty() ? 0 : 1;
                if (m.ok)
                {
                    ++nOk;
                    dxErr.push_back(m.dx_m - nav.back());
                    if (std::abs(rowShift - offsetPings) < 0.5) ++nRowExact;
                }
            }
            csv << a << "," << b << "," << A.first_ping << "," << B.first_ping << "," << shared << ","
                << A.landmarks.size() << "," << B.landmarks.size() << "," << m.matches.size() << "," << m.inliers
                << "," << m.ok << "," << (m.ok ? fmt("%.4f", m.dx_m) : "") << "," << (m.ok ? fmt("%.4f", m.dy_m) : "")
                << "," << (m.ok ? fmt("%.4f", m.dheading_rad * 180 / M_PI) : "") << ","
                << (m.ok ? fmt("%.4f", m.rms_m) : "") << "," << fmt("%.4f", nav.back()) << ","
                << (std::isnan(rowShift) ? "" : fmt("%.2f", rowShift)) << "," << offsetPings << "\n";
            pairs.push_back({{"block_a", a}, {"block_b", b}, {"shared_pings", shared}, {"matches", m.matches.size()},
                             {"inliers", m.inliers}, {"ok", m.ok}, {"why", m.why}});
            if (control) break;  // one pair without shared pings per block, as a control
        }
    out.write("motion.csv", csv.str());
    out.write("config.ini", o.effective_ini);

    auto j = commonSummary(P);
    j["app"] = "amm-sonar-motion";
    j["pings_per_block"] = o.pings_per_block;
    j["step_pings"] = o.step_pings;
    j["overlapping_pairs"] = nOverlap;
    j["overlapping_pairs_with_matches"] = nMatchedOverlap;
    j["overlapping_pairs_fitted"] = nOk;
    j["overlapping_pairs_row_shift_equals_block_offset"] = nRowExact;
    j["disjoint_pairs"] = nDisjoint;
    j["disjoint_pairs_matches"] = nMatchesDisjoint;
    if (!dxErr.empty())
    {
        std::sort(dxErr.begin(), dxErr.end());
        j["median_dx_minus_nav_offset_m"] = dxErr[dxErr.size() / 2];
    }
    j["note"] =
        "Overlapping blocks of one waterfall share pings, so a keypoint's shift between them equals the block "
        "offset by construction (docs/sonar.md): this checks the pipeline, it does not observe motion.";
    j["pairs"] = pairs;

    // Plot with the system Python (matplotlib); the script reads the CSVs.
    const std::string plot = out.stage("motion.png");
    const std::string script = std::string(AMM_SOURCE_DIR) + "/modules/app/scripts/plot_sonar_motion.py";
    const auto tmpDir = fs::temp_directory_path();
    const std::string tag = std::to_string(::getpid());
    const std::string mcsv = (tmpDir / ("amm_sonar_motion_" + tag + ".csv")).string();
    const std::string bcsvPath = (tmpDir / ("amm_sonar_blocks_" + tag + ".csv")).string();
    {
        std::ofstream(mcsv) << csv.str();
        std::ofstream(bcsvPath) << bcsv.str();
    }
    const std::string cmd = o.python + " " + script + " " + mcsv + " " + bcsvPath + " " + plot + " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    fs::remove(mcsv);
    fs::remove(bcsvPath);
    if (rc != 0) throw std::runtime_error("plot failed (" + cmd + ")");
    out.write("summary.json", j.dump(2) + "\n");
    out.commit();

    std::ostringstream s;
    s << o.input << ": " << P.blocks.size() << " blocks, " << nOverlap << " overlapping pairs, " << nOk
      << " fitted, " << nRowExact << " with row shift = block offset → " << o.out_dir;
    return s.str();
}

namespace
{
bool isXtf(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    char c = 0;
    return f.get(c) && static_cast<unsigned char>(c) == 0x7B;
}

bool hasVelocityActions(const std::string& path)
{
    try
    {
        const auto ds = data::loadRawlog(path);
        for (const auto& s : ds.steps)
            if (s.motion_kind != data::Step::Motion::Velocity) return false;
        return !ds.steps.empty();
    }
    catch (const std::exception&)
    {
        return false;  // not a mission rawlog: the overlap mode reports what is wrong with it
    }
}

std::string num(double x, const char* f = "%.4f") { return std::isfinite(x) ? fmt(f, x) : std::string(); }

nlohmann::json numOrNull(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
}  // namespace

SonarMotionMode selectSonarMotionMode(const std::string& requested, const std::string& input,
                                      std::string& ground_truth)
{
    if (requested == "overlap") return SonarMotionMode::Overlap;
    if (requested == "revisit") return SonarMotionMode::Revisit;
    if (requested != "auto")
        throw io::InputError("--mode " + requested + ": expected auto, overlap or revisit");
    if (!ground_truth.empty()) return SonarMotionMode::Revisit;
    if (isXtf(input)) return SonarMotionMode::Overlap;
    const fs::path beside = fs::path(input).parent_path() / "ground_truth.tum";
    std::error_code ec;
    if (!fs::exists(beside, ec) || !hasVelocityActions(input)) return SonarMotionMode::Overlap;
    ground_truth = beside.string();
    return SonarMotionMode::Revisit;
}

std::string runSonarRevisit(const SonarRevisitOptions& o)
{
    const auto t0 = std::chrono::steady_clock::now();
    if (isXtf(o.input))
        throw io::InputError(o.input + ": an XTF file has no DVL velocity actions; the revisit mode needs a "
                                       "mission rawlog (amm-simulate) — use --mode overlap");
    const data::Dataset ds = data::loadRawlog(o.input);
    std::vector<io::TimedPose2> truth;
    if (!o.ground_truth.empty()) truth = io::readTum(o.ground_truth);
    RevisitResult R;
    try
    {
        R = estimateRevisits(ds, truth, o.revisit, o.processing);
    }
    catch (const io::InputError& e)
    {
        // Name the truth file in truth-fit errors.
        const std::string m = e.what();
        if (m.rfind("ground truth:", 0) == 0) throw io::InputError(o.ground_truth + ": " + m.substr(14));
        throw;
    }
    const RevisitStats st = summarize(R);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    io::OutputDir out(o.out_dir);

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
    out.write("windows.csv", wcsv.str());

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
    out.write("pairs.csv", csv.str());
    out.write("config.ini", o.effective_ini);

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
    // Seed of the simulation, from amm-simulate's summary.json beside the rawlog.
    j["seed"] = nullptr;
    {
        const fs::path sj = fs::path(o.input).parent_path() / "summary.json";
        std::ifstream f(sj);
        if (f)
        {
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
    }
    io::IniWriter cfg;
    o.processing.toIni(cfg);
    o.revisit.toIni(cfg);
    j["config"] = cfg.str();
    j["versions"] = {{"amm", sim::projectVersion()}, {"mrpt", MRPT_version_str}, {"opencv", CV_VERSION}};
    j["processing_s"] = seconds;

    const std::string plot = out.stage("revisit.png");
    const std::string script = std::string(AMM_SOURCE_DIR) + "/modules/app/scripts/plot_sonar_revisit.py";
    const std::string pcsv = (fs::temp_directory_path() / ("amm_sonar_revisit_" + std::to_string(::getpid()) + ".csv")).string();
    std::ofstream(pcsv) << csv.str();
    const std::string cmd = o.python + " " + script + " " + pcsv + " " + plot + " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    fs::remove(pcsv);
    if (rc != 0) throw std::runtime_error("plot failed (" + cmd + ")");
    out.write("summary.json", j.dump(2) + "\n");
    out.commit();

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

}  // namespace amm::app
