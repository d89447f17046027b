#include "amm/sonar/RevisitMotion.h"

#include <limits>
#include <algorithm>
#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sonar/CObservationSideScan.h"
#include "amm/sonar/SonarSimulator.h"
#include "amm/core/Math.h"

namespace amm::sonar
{
void RevisitConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const RevisitConfig before = *this;
    try
    {
        ini.claimSection(s);
        window_blocks = ini.getInt32(s, "window_blocks", window_blocks);
        window_stride_blocks = ini.getInt32(s, "window_stride_blocks", window_stride_blocks);
        max_keypoints_per_window = ini.getInt32(s, "max_keypoints_per_window", max_keypoints_per_window);
        max_distance_m = ini.getDouble(s, "max_distance_m", max_distance_m);
        max_heading_difference_deg = ini.getDouble(s, "max_heading_difference_deg", max_heading_difference_deg);
        opposite_headings = ini.getBool(s, "opposite_headings", opposite_headings);
        min_time_gap_s = ini.getDouble(s, "min_time_gap_s", min_time_gap_s);
        match.fromIni(ini, s);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void RevisitConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    check.range("window_blocks", window_blocks, 1, 1000);
    check.range("window_stride_blocks", window_stride_blocks, 1, 1000);
    check.range("max_keypoints_per_window", max_keypoints_per_window, 1, 100000);
    check.range("max_distance_m", max_distance_m, config::Bounds::gt(0));
    check.range("max_heading_difference_deg", max_heading_difference_deg, config::Bounds::closed(0, 90));
    check.range("min_time_gap_s", min_time_gap_s, config::Bounds::ge(0));
    match.validate(where, s, ini);
}

void RevisitConfig::toIni(config::IniWriter& out, const std::string& s) const
{
    out.set(s, "window_blocks", window_blocks);
    out.set(s, "window_stride_blocks", window_stride_blocks);
    out.set(s, "max_keypoints_per_window", max_keypoints_per_window);
    out.set(s, "max_distance_m", max_distance_m);
    out.set(s, "max_heading_difference_deg", max_heading_difference_deg);
    out.set(s, "opposite_headings", opposite_headings);
    out.set(s, "min_time_gap_s", min_time_gap_s);
    match.toIni(out, s);
}

namespace
{
const CObservationSideScan* blockOf(const data::Step& s)
{
    for (const auto& o : s.other)
        if (const auto* b = dynamic_cast<const CObservationSideScan*>(o.get()); b && !b->pings.empty()) return b;
    return nullptr;
}


}  // namespace

double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const double pos = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (pos - i) * (v[j] - v[i]);
}

RevisitStats summarize(const RevisitResult& r)
{
    RevisitStats st;
    st.pairs = r.pairs.size();
    st.fitted = r.fitted;
    std::vector<double> se, de, sh, dh;
    for (const auto& p : r.pairs)
        if (p.sonar.ok && p.has_truth)
        {
            se.push_back(p.sonar_error_m);
            de.push_back(p.dvl_error_m);
            sh.push_back(std::abs(p.sonar_heading_error_rad) * 180 / M_PI);
            dh.push_back(std::abs(p.dvl_heading_error_rad) * 180 / M_PI);
        }
    st.compared = se.size();
    if (se.empty()) return st;
    st.sonar_median_m = quantile(se, 0.5);
    st.sonar_p90_m = quantile(se, 0.9);
    st.dvl_median_m = quantile(de, 0.5);
    st.dvl_p90_m = quantile(de, 0.9);
    st.sonar_heading_median_deg = quantile(sh, 0.5);
    st.dvl_heading_median_deg = quantile(dh, 0.5);
    st.ratio_median = st.dvl_median_m > 0 ? st.sonar_median_m / st.dvl_median_m : NAN;
    return st;
}

void composePoint(const motion::Pose2& x, double px, double py, double& wx, double& wy)
{
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    wx = x.x + c * px - s * py;
    wy = x.y + s * px + c * py;
}

motion::Pose2 relativePose(const motion::Pose2& a, const motion::Pose2& b) { return motion::between(a, b); }

motion::Pose2 dvlPoseAt(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr, double t)
{
    if (steps.empty()) return dr.at(0);
    // First step whose end time is >= t; its arc starts at x̂_{k−1}.
    auto it = std::lower_bound(steps.begin(), steps.end(), t,
                               [](const data::Step& s, double tt) { return s.t < tt; });
    if (it == steps.end()) return dr.back();
    const size_t k = static_cast<size_t>(it - steps.begin()) + 1;
    const auto& u = std::get<motion::VelocityControl>(it->u);  // checkSteps: every step has one
    const double start = it->t - u.dt;
    const double tau = std::clamp(t - start, 0.0, u.dt);
    return motion::VelocityModel::propagate(dr[k - 1], motion::Velocities{u.v, u.w, 0}, tau);
}

void placeKeypoint(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr,
                   const motion::Pose2& ref, double t_p, double y, double& qx, double& qy, double side_sign)
{
    const motion::Pose2 d = relativePose(ref, dvlPoseAt(steps, dr, t_p));
    composePoint(d, 0.0, side_sign * y, qx, qy);
}

namespace
{
/// Every step must carry a velocity action (the DVL) and some step a side-scan block.
void checkSteps(const data::Dataset& ds)
{
    const auto& steps = ds.steps;
    if (steps.empty()) throw InputError(ds.source + ": no steps");
    size_t withBlock = 0;
    for (size_t k = 0; k < steps.size(); ++k)
    {
        if (!std::holds_alternative<motion::VelocityControl>(steps[k].u))
            throw InputError(ds.source + ": step " + std::to_string(k + 1) +
                                 " has no velocity action (amm::CActionVelocity, the DVL reading): the revisit "
                                 "mode integrates the DVL (use --mode overlap for a plain side-scan rawlog)");
        withBlock += blockOf(steps[k]) != nullptr;
    }
    if (withBlock == 0)
        throw InputError(ds.source + ": no step has a side-scan block (amm::CObservationSideScan)");
}

/// The truth must be x_0..x_T at the step times (messages start "ground truth:").
void checkTruth(const std::vector<io::TimedPose2>& truth, const std::vector<data::Step>& steps)
{
    const size_t T = steps.size();
    if (truth.size() != T + 1)
        throw InputError("ground truth: " + std::to_string(truth.size()) + " poses, expected " +
                             std::to_string(T + 1) + " (x_0..x_T for the rawlog's " + std::to_string(T) + " steps)");
    for (size_t k = 1; k <= T; ++k)
        if (std::abs(truth[k].t - steps[k - 1].t) > 1e-3 * std::max(1.0, std::abs(steps[k - 1].t)))
            throw InputError("ground truth: pose " + std::to_string(k) + " at t = " + std::to_string(truth[k].t) +
                                 " s, but step " + std::to_string(k) + " of the rawlog is at t = " +
                                 std::to_string(steps[k - 1].t) + " s");
}

/// Windows of W blocks every window_stride_blocks steps, with their DVL reference poses.
std::vector<RevisitWindow> makeWindows(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr,
                                       const RevisitConfig& cfg)
{
    std::vector<RevisitWindow> windows;
    const size_t T = steps.size(), W = static_cast<size_t>(cfg.window_blocks);
    for (size_t s = 1; s + W - 1 <= T; s += static_cast<size_t>(cfg.window_stride_blocks))
    {
        RevisitWindow w;
        w.first_step = s;
        w.ref_step = s - 1 + W / 2;
        w.t_ref = w.ref_step == 0 ? steps[0].t - std::get<motion::VelocityControl>(steps[0].u).dt : steps[w.ref_step - 1].t;
        w.dvl_ref = dr[w.ref_step];
        windows.push_back(std::move(w));
    }
    return windows;
}

/// Candidate pairs from the DVL navigation only (into R.pairs); returns, per
/// window, whether it is in some pair.
std::vector<char> candidatePairs(const RevisitConfig& cfg, RevisitResult& R)
{
    const double maxTurn = cfg.max_heading_difference_deg * kDegToRad;
    std::vector<char> used(R.windows.size(), 0);
    for (size_t a = 0; a < R.windows.size(); ++a)
        for (size_t b = a + 1; b < R.windows.size(); ++b)
        {
            const auto& A = R.windows[a];
            const auto& B = R.windows[b];
            if (B.t_ref - A.t_ref < cfg.min_time_gap_s) continue;
            if (std::hypot(B.dvl_ref.x - A.dvl_ref.x, B.dvl_ref.y - A.dvl_ref.y) >= cfg.max_distance_m) continue;
            const double turn = std::abs(motion::wrapToPi(B.dvl_ref.yaw - A.dvl_ref.yaw));
            const bool same = turn <= maxTurn, opposite = cfg.opposite_headings && M_PI - turn <= maxTurn;
            if (!same && !opposite) continue;
            RevisitPair p;
            p.a = a, p.b = b;
            p.opposite = opposite && !same;
            used[a] = used[b] = 1;
            R.pairs.push_back(std::move(p));
        }
    return used;
}

/// The pings of the window's W blocks, concatenated (equal sample counts and
/// range); false, with w.why and a counted warning, when they cannot be.
bool windowPings(const std::vector<data::Step>& steps, size_t W, RevisitWindow& w,
                 std::map<std::string, size_t>& warnings, std::vector<SideScanPing>& pings)
{
    const CObservationSideScan* first = nullptr;
    for (size_t k = w.first_step; k < w.first_step + W; ++k)
    {
        const auto* b = blockOf(steps[k - 1]);
        if (!b)
        {
            w.why = "step " + std::to_string(k) + " has no side-scan block";
            ++warnings["step_without_block"];
            return false;
        }
        if (!first) first = b;
        for (const auto& p : b->pings)
            if (p.port.size() != first->pings[0].port.size() || p.stbd.size() != first->pings[0].stbd.size() ||
                p.slant_range_m != first->pings[0].slant_range_m)
            {
                w.why = "step " + std::to_string(k) + ": block's sample counts or range differ";
                ++warnings["window_blocks_differ"];
                return false;
            }
        pings.insert(pings.end(), b->pings.begin(), b->pings.end());
    }
    return true;
}

/// SIFT on the window's pings; its landmarks placed in the window's reference
/// frame by the DVL (placeKeypoint).
void processWindow(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr, size_t W,
                   const ProcessingParams& prm, double side_sign, RevisitWindow& w,
                   std::map<std::string, size_t>& warnings)
{
    std::vector<SideScanPing> pings;
    if (!windowPings(steps, W, w, warnings, pings)) return;
    const auto b = processBlock(pings, 0, pings.size(), prm);
    for (const auto& [kind, n] : b.warning_counts) warnings[kind] += n;
    w.keypoints_detected = b.keypoints_detected;
    if (!b.ok)
    {
        w.why = b.skip_reason;
        ++warnings["window_not_processed"];
        return;
    }
    w.ok = true;
    w.landmarks = b.landmarks;
    w.t = keypointTimes(pings, w.landmarks);
    for (size_t j = 0; j < w.landmarks.size(); ++j)
    {
        double qx, qy;
        placeKeypoint(steps, dr, w.dvl_ref, w.t[j], w.landmarks[j].y_m, qx, qy, side_sign);
        w.landmarks[j].x_m = qx;
        w.landmarks[j].y_m = qy;
    }
}

/// Motion of one pair: DVL, truth (when given) and the sonar's rigid fit of
/// the two windows' landmarks (B's turned descriptors for opposite headings).
void pairMotion(const std::vector<RevisitWindow>& windows, const std::vector<io::TimedPose2>& truth,
                const MatchParams& match, RevisitPair& p)
{
    const auto& A = windows[p.a];
    const auto& B = windows[p.b];
    p.dvl = relativePose(A.dvl_ref, B.dvl_ref);
    if (!truth.empty())
    {
        const auto& ta = truth[A.ref_step];
        const auto& tb = truth[B.ref_step];
        p.truth = relativePose({ta.x, ta.y, ta.yaw}, {tb.x, tb.y, tb.yaw});
        p.has_truth = true;
        p.dvl_error_m = std::hypot(p.dvl.x - p.truth.x, p.dvl.y - p.truth.y);
        p.dvl_heading_error_rad = motion::wrapToPi(p.dvl.yaw - p.truth.yaw);
    }
    if (!A.ok || !B.ok)
    {
        p.sonar.why = "window " + std::to_string(A.ok ? p.b : p.a) + " not processed: " + (A.ok ? B.why : A.why);
        return;
    }
    std::vector<SeabedLandmark> lb = B.landmarks;
    if (p.opposite)
        for (auto& L : lb) L.descriptor = L.descriptor_turned;
    p.sonar = estimateBlockMotion(A.landmarks, lb, match);
    if (p.sonar.ok && p.has_truth)
    {
        p.sonar_error_m = std::hypot(p.sonar.dx_m - p.truth.x, p.sonar.dy_m - p.truth.y);
        p.sonar_heading_error_rad = motion::wrapToPi(p.sonar.dheading_rad - p.truth.yaw);
    }
}
}  // namespace

RevisitResult estimateRevisits(const data::Dataset& ds, const std::vector<io::TimedPose2>& truth,
                               const RevisitConfig& cfg, const ProcessingParams& processing, double side_sign)
{
    const auto& steps = ds.steps;
    checkSteps(ds);
    if (!truth.empty()) checkTruth(truth, steps);
    const auto dr = motion::VelocityModel::deadReckoning(motion::Pose2{0, 0, 0}, data::velocityControls(ds));

    RevisitResult R;
    R.windows = makeWindows(steps, dr, cfg);
    const std::vector<char> used = candidatePairs(cfg, R);
    // SIFT on the windows that are in some pair.
    ProcessingParams prm = processing;
    prm.max_keypoints_per_block = cfg.max_keypoints_per_window;
    for (size_t i = 0; i < R.windows.size(); ++i)
    {
        if (!used[i])
            R.windows[i].why = "in no candidate pair";
        else
            processWindow(steps, dr, static_cast<size_t>(cfg.window_blocks), prm, side_sign, R.windows[i], R.warnings);
    }
    for (auto& p : R.pairs)
    {
        pairMotion(R.windows, truth, cfg.match, p);
        R.fitted += p.sonar.ok;
    }
    if (R.pairs.empty()) ++R.warnings["no_candidate_pairs"];
    else if (R.fitted == 0) ++R.warnings["no_pair_fitted"];
    return R;
}

}  // namespace amm::sonar
