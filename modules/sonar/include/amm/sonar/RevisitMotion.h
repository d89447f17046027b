// Motion between two visits of the same seabed in a simulated mission (issue 4,
// docs/sonar.md, thesis §5.3 and chapter 6): the sonar's estimate of the
// relative pose between two windows of side-scan blocks recorded at different
// times, compared with the DVL's (integrated over the interval between them,
// so its error is the dead-reckoning drift accumulated in between) and with
// the truth.
//
// Glossary
//   k            step 1..T: control u_k = (v, w, Δt) from t_k − Δt to t_k,
//                then one side-scan block of pings in (t_k − Δt, t_k]
//   x̂_k          DVL pose: dead reckoning of u_1..u_k from x̂_0 = 0 (the
//                start is irrelevant: only relative poses are used)
//   window       W consecutive blocks, steps s..s+W−1 (W = window_blocks); its
//                reference pose is x̂_r at r = s − 1 + ⌊W/2⌋ (a step time near
//                the middle, where the truth is given exactly)
//   t_p, y       a keypoint's ping time and signed across-track ground range
//                (+ port)
//   Δ_p = x̂_r ⊖ x̂(t_p)    ping pose relative to the reference, x̂(t_p) on the
//                DVL arc of the step containing t_p
//   q = Δ_p ⊕ (0, y)       the keypoint in the window's frame (NOT the
//                straight-track x of the block's ground image: on the circle
//                a 15 m window turns 0.5 rad)
//   A ⊖ B        relative pose of window B's reference in window A's frame:
//                sonar (rigid fit of matched q's, BlockMotion.h), DVL (x̂_rA ⊖
//                x̂_rB) and truth (x_rA ⊖ x_rB)
//
// Candidate pairs come from the DVL alone, never from the truth: reference
// poses closer than max_distance_m, time gap ≥ min_time_gap_s, headings within
// max_heading_difference_deg of each other, or (opposite_headings) of opposite
// ones, the case of neighbouring survey lines, where B's image of the shared
// seabed is A's turned by 180° and B's turned descriptors are matched. SIFT
// runs only on the windows that are in some candidate pair.
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/io/Tum.h"
#include "amm/sonar/BlockMotion.h"
#include "amm/sonar/SonarProcessing.h"

namespace amm::sonar
{
/// [sonar_revisit]
struct RevisitConfig
{
    static constexpr const char* kSection = "sonar_revisit";
    int window_blocks = 5;          ///< W: blocks per window (5 blocks of 30 pings ≈ 15 m at 3 m/s)
    int window_stride_blocks = 5;   ///< a window starts every this many blocks
    int max_keypoints_per_window = 200;  ///< SIFT keypoints kept per window, strongest first
    double max_distance_m = 35;     ///< DVL reference poses closer than this [m]
    double max_heading_difference_deg = 20;  ///< |ψ_B − ψ_A| (or its difference from 180°) [deg]
    bool opposite_headings = true;  ///< also pair windows of opposite headings (turned descriptors)
    double min_time_gap_s = 30;     ///< reference times at least this far apart [s]
    /// Matching and RANSAC of the pair (keys ratio, ransac_threshold_m,
    /// min_inliers in this section; stricter than [sonar_motion] by default:
    /// with hundreds of keypoints per window, 3 chance inliers are too easy).
    MatchParams match{0.8, 0.3, 6};

    /// Reads [section] (its own keys and MatchParams') and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [section] key = value: must be …".
    void validate(const std::string& where = "RevisitConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// Keypoints of one window, placed in its reference frame.
struct RevisitWindow
{
    size_t first_step = 0;  ///< s (1-based)
    size_t ref_step = 0;    ///< r: reference pose x̂_r, time t_r
    double t_ref = 0;
    motion::Pose2 dvl_ref;  ///< x̂_r
    bool ok = false;
    std::string why;        ///< when !ok
    size_t keypoints_detected = 0;
    std::vector<SeabedLandmark> landmarks;  ///< x_m, y_m in the reference frame
    std::vector<double> t;                  ///< ping time of each landmark [s]
};

struct RevisitPair
{
    size_t a = 0, b = 0;  ///< window indices, t_a < t_b
    bool opposite = false;  ///< matched with B's turned descriptors
    BlockMotion sonar;
    motion::Pose2 dvl, truth;  ///< relative pose of B's reference in A's frame
    bool has_truth = false;
    double sonar_error_m = 0, dvl_error_m = 0;          ///< |(dx, dy) − truth|
    double sonar_heading_error_rad = 0, dvl_heading_error_rad = 0;  ///< wrapped
};

struct RevisitResult
{
    std::vector<RevisitWindow> windows;
    std::vector<RevisitPair> pairs;  ///< every candidate pair, fitted or not
    size_t fitted = 0;
    std::map<std::string, size_t> warnings;  ///< counted by kind
};

/// Error statistics over the fitted pairs that have a truth (the DVL's over
/// the same pairs); NaN when there is none.
struct RevisitStats
{
    size_t pairs = 0, fitted = 0, compared = 0;
    double sonar_median_m = NAN, sonar_p90_m = NAN, dvl_median_m = NAN, dvl_p90_m = NAN;
    double sonar_heading_median_deg = NAN, dvl_heading_median_deg = NAN;  ///< of |error|
    double ratio_median = NAN;  ///< sonar_median_m / dvl_median_m
};
RevisitStats summarize(const RevisitResult& r);
/// Linear-interpolated quantile q ∈ [0, 1] (NaN for an empty sample).
double quantile(std::vector<double> v, double q);

/// x ⊕ (px, py): a point of x's frame in the world frame.
void composePoint(const motion::Pose2& x, double px, double py, double& wx, double& wy);
/// a ⊖ b: b in a's frame.
motion::Pose2 relativePose(const motion::Pose2& a, const motion::Pose2& b);

/// DVL pose at time t from the dead-reckoned poses x̂_0..x̂_T of `steps`
/// (arc of the step that contains t; clamped to [t_1 − Δt_1, t_T]).
motion::Pose2 dvlPoseAt(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr, double t);

/// Places a keypoint at ping time t_p and across-track range y (+ port) in the
/// frame of `ref`: (x̂_r ⊖ x̂(t_p)) ⊕ (0, y). `side_sign` multiplies y (+1;
/// −1 only to show in tests that the wrong sign breaks the fit).
void placeKeypoint(const std::vector<data::Step>& steps, const std::vector<motion::Pose2>& dr,
                   const motion::Pose2& ref, double t_p, double y, double& qx, double& qy, double side_sign = 1);

/// Windows, candidate pairs and their motions. `truth` (x_0..x_T at the step
/// times, may be empty) is used only for the comparison. Throws InputError
/// when a step has no velocity control or no side-scan block, or when the
/// truth does not fit the steps. `side_sign` as in placeKeypoint.
RevisitResult estimateRevisits(const data::Dataset& ds, const std::vector<io::TimedPose2>& truth,
                               const RevisitConfig& cfg, const ProcessingParams& processing,
                               double side_sign = 1);

}  // namespace amm::sonar
