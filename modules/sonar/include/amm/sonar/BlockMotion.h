// Motion between two side-scan blocks from their SIFT landmarks (docs/sonar.md,
// thesis §5.3): kNN matches with Lowe's ratio test → RANSAC over 2-point rigid
// hypotheses → least-squares rigid 2-D fit of the inliers.
//
// Glossary
//   p_A, p_B   a matched seabed point in the vehicle frames of blocks A and B
//              (x forward, y left, at each block's reference ping) [m]
//   p_A = R(Δψ)·p_B + t     the fitted rigid motion: t = (dx, dy) is the origin
//              of B (its reference ping) seen from A, Δψ the heading change
//              from A to B (counter-clockwise positive, MRPT's yaw convention)
//
// Caveat (docs/sonar.md): two overlapping blocks of ONE waterfall share pings,
// so a keypoint's shift between them equals the block offset by construction;
// such a result checks the pipeline, it does not observe motion.
#pragma once

#include <string>
#include <vector>

#include "amm/sonar/SonarProcessing.h"

namespace amm::sonar
{
/// Options of matching and fitting; INI section [sonar_motion].
struct MatchParams
{
    /// Lowe's ratio: accept the nearest descriptor if d1 < ratio·d2.
    double ratio = 0.8;
    /// RANSAC inlier distance [m] (about 3 ground cells of 0.1 m).
    double ransac_threshold_m = 0.3;
    /// Fewest RANSAC inliers for a fit. 2 points fix a 2-D rigid motion but
    /// cannot check it; 3 give one independent check.
    int min_inliers = 3;

    static constexpr const char* kSection = "sonar_motion";
    /// Reads [section] and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [section] key = value: must be …".
    void validate(const std::string& where = "MatchParams", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// [sonar_motion]: amm-sonar-motion's overlap mode: the matching, and its own
/// cap on the keypoints per block. The filter's landmarks want few, strong
/// keypoints ([sonar_processing] max_keypoints_per_block, 4 as in the thesis);
/// a rigid fit between two blocks needs several matches: with 4 keypoints the
/// Iver2 file's 13 overlapping pairs fit none (1 match each), with 40 it fits 12.
struct OverlapMotionConfig
{
    static constexpr const char* kSection = "sonar_motion";
    MatchParams match;
    int max_keypoints_per_block = 40;

    /// Reads [section] (its own key and MatchParams') and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where = "OverlapMotionConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

struct LandmarkMatch
{
    int a = -1, b = -1;  ///< indices into the landmark lists
    float distance = 0;  ///< descriptor distance
    bool inlier = false;
};

struct BlockMotion
{
    bool ok = false;
    std::string why;  ///< when !ok
    std::vector<LandmarkMatch> matches;
    size_t inliers = 0;
    double dx_m = 0, dy_m = 0, dheading_rad = 0;
    double rms_m = 0;  ///< RMS residual of the inliers after the rigid fit
};

/// Matches B's landmarks against A's. With a single candidate in A (no second
/// neighbour), the ratio test cannot be applied and the match is kept.
std::vector<LandmarkMatch> matchLandmarks(const std::vector<SeabedLandmark>& a,
                                          const std::vector<SeabedLandmark>& b, double ratio);

/// Least-squares rigid fit p_A ≈ R p_B + t (2-D Kabsch) of paired points.
void fitRigid2D(const std::vector<std::pair<double, double>>& pa, const std::vector<std::pair<double, double>>& pb,
                double& dx, double& dy, double& dpsi);

BlockMotion estimateBlockMotion(const std::vector<SeabedLandmark>& a, const std::vector<SeabedLandmark>& b,
                                const MatchParams& params);

}  // namespace amm::sonar
