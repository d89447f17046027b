// Pre-processing of a block of side-scan pings and SIFT landmarks (docs/sonar.md,
// thesis §5.2).
//
// Glossary
//   R        slant range of a ping [m]; N samples per side, r_s = R/N [m/sample]
//   h        altitude of the sonar above the seabed [m]
//   s        slant range of a sample; g ground (horizontal) range [m]
//   g = sqrt(s² − h²)   flat-seabed slant-to-ground correction; samples with
//                       s < h lie in the water column and are dropped
//   Δg       ground_resolution_m: spacing of the uniform ground grid [m]
//
// Ground image of a block (rows = pings in time order, row 0 = the block's
// reference ping = its first ping):
//   columns [0, P)    port, FAR range at column 0, nadir at column P−1
//   columns [P, 2P)   starboard, nadir at column P, far range at column 2P−1
//   cell centres at ground ranges (j + 0.5)·Δg from nadir.
//
// Seabed points are in the vehicle frame at the reference ping, MRPT's
// convention: x forward along track [m], y to the LEFT [m], so port points have
// y > 0 and starboard points y < 0.
//   x(row) = Σ_{i=1..row} d_i,  d_i = speed_i·(t_i − t_{i−1}) when ping i has
//   navigation, else ping_spacing_m (linear interpolation between rows).
//
// Bad input never crashes: a block that cannot be processed comes back with
// ok = false and a reason; recoverable problems are warnings, counted by kind.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "amm/sonar/SideScanPing.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::sonar
{
/// Options of pre-processing and landmark extraction; INI section [sonar_processing].
struct ProcessingParams
{
    /// Ground-grid spacing Δg [m]. 0.1 m is close to the along-track spacing of
    /// the Iver2 file (~0.12 m/ping), so the image is nearly isotropic for SIFT.
    double ground_resolution_m = 0.1;
    /// Largest ground range kept [m]; 0 = the swath of the highest ping of the
    /// block, sqrt(R² − h_max²), so that every row is filled to the image edge.
    double max_ground_range_m = 0.0;
    /// Length of the along-track median filter [pings], odd. Electrical noise
    /// shows as horizontal lines one ping thick; a median over 3 pings removes a
    /// line of 1 ping and keeps seabed features longer than 2 pings (0.25 m).
    /// 1 disables the filter; 5 removes lines 2 pings thick.
    int median_kernel_pings = 3;
    /// Divide each column by its mean over the block (empirical range-gain
    /// normalisation: removes the fall-off of intensity with range).
    bool column_gain_normalisation = true;
    /// Percentiles mapped to 0 and 255 in the 8-bit image [%].
    double clip_low_percent = 1.0;
    double clip_high_percent = 99.0;
    /// cv::SIFT contrastThreshold; higher than OpenCV's 0.04 keeps only strong
    /// blobs (the thesis uses a high threshold and few landmarks).
    double sift_contrast_threshold = 0.06;
    /// cv::SIFT edgeThreshold and sigma (OpenCV defaults).
    double sift_edge_threshold = 10.0;
    double sift_sigma = 1.6;
    /// Upright descriptors (every keypoint's orientation set to 0 before the
    /// descriptor is computed). A ground-range image is in the sonar's frame
    /// (rows along track, columns away from nadir), and shadows always fall
    /// away from nadir, so rotation invariance only adds ambiguity: a round
    /// rock has no stable dominant orientation, and the same rock imaged twice
    /// gets two descriptors that are rotated copies of each other. SIFT's
    /// extra orientations of one point then collapse into one.
    bool sift_upright = true;
    /// Which blobs become landmarks: `any`, `bright` (highlights: the echo of
    /// an object, at the object) or `dark` (shadows). A shadow falls on the
    /// far side of an object, so two passes that see it from opposite sides
    /// place its shadow keypoints metres apart; highlights stay put.
    enum class Polarity
    {
        Any,
        Bright,
        Dark
    } keypoint_polarity = Polarity::Any;
    /// At most this many keypoints per block, strongest by response (thesis: 4);
    /// SIFT's extra orientations of one point (closer than 1 pixel) count once.
    int max_keypoints_per_block = 4;
    /// Gaussian blur of the 8-bit image before SIFT, σ in pixels (0 = none).
    /// Speckle makes every pixel a random multiple of the seabed's return;
    /// SIFT's gradients at small scales then describe the speckle, which is new
    /// on every pass.
    double despeckle_sigma_px = 0.0;
    /// Keypoints closer to nadir than this are dropped [m]. Near nadir one
    /// slant sample spans a long stretch of seabed (ground step δ·s/g), so
    /// blobs there are smeared across track and do not repeat.
    double min_ground_range_m = 0.0;
    /// Along-track distance between pings without navigation [m].
    double ping_spacing_m = 0.12;
    /// Blocks with fewer pings are skipped (SIFT needs some height).
    int min_pings_per_block = 8;

    /// Reads [section]; every key optional, unknown keys are errors (checkUnknown).
    void fromIni(config::IniReader& ini, const std::string& section = "sonar_processing");
    /// Cross-field checks; throws InputError naming `where`.
    void validate(const std::string& where = "[sonar_processing]") const;
    void toIni(config::IniWriter& out, const std::string& section = "sonar_processing") const;
};

/// A float image, row-major.
struct GroundImage
{
    int rows = 0, cols = 0;
    int port_cols = 0;         ///< P: columns per side (cols = 2P)
    double resolution_m = 0;  ///< Δg
    std::vector<float> data;

    float& at(int r, int c) { return data[size_t(r) * cols + c]; }
    float at(int r, int c) const { return data[size_t(r) * cols + c]; }
};

/// One landmark of a block.
struct SeabedLandmark
{
    double x_m = 0;       ///< along track from the reference ping, + forward
    double y_m = 0;       ///< across track, + port (left), − starboard
    float row = 0;        ///< image coordinates of the keypoint (pixel centres at integers)
    float col = 0;
    float response = 0;   ///< SIFT response
    float size_px = 0;    ///< SIFT keypoint diameter [pixels]
    /// Mean of the 8-bit image within size/4 of the keypoint minus its mean
    /// between size/4 and size/2, over 255: > 0 a bright blob, < 0 a dark one.
    float contrast = 0;
    std::array<float, 128> descriptor{};
    /// With sift_upright: the descriptor of the image turned by 180° about the
    /// keypoint (orientation 180°). Two passes in opposite directions that see
    /// a point on the same side image it turned by 180° (rows run the other
    /// way along track, columns away from nadir on the other side of it), with
    /// the shadows still pointing away from nadir. DynamicLandmarkMap takes the
    /// turned one for port keypoints (its georeferenced frame), RevisitMotion
    /// and RevisitSensor for windows of opposite headings. Without
    /// sift_upright, equal to `descriptor`.
    std::array<float, 128> descriptor_turned{};
};

struct BlockResult
{
    bool ok = false;
    std::string skip_reason;  ///< why the block was skipped (ok == false)
    size_t first_ping = 0, num_pings = 0;
    GroundImage ground;          ///< ground-range image after the median filter
    std::vector<uint8_t> image;  ///< 8-bit normalised image, ground.rows × ground.cols
    std::vector<double> along_m; ///< x of each row [m]
    size_t keypoints_detected = 0;  ///< SIFT keypoints before de-duplication and the cap
    std::vector<SeabedLandmark> landmarks;
    std::vector<std::string> warnings;
    std::map<std::string, size_t> warning_counts;  ///< by kind
};

/// Ground-range row: `ncols` cells at (j + 0.5)·res_m from nadir, linear
/// interpolation of the slant row (near range first). Cells beyond the slant
/// range are 0.
std::vector<float> slantToGround(const std::vector<uint16_t>& row, double slant_range_m, double altitude_m,
                                 double res_m, int ncols);
/// Median over `k` rows (odd) in each column, edges replicated.
void alongTrackMedian(GroundImage& img, int k);
/// Along-track positions of the pings [begin, end) relative to `begin`.
std::vector<double> alongTrackOffsets(const std::vector<SideScanPing>& pings, size_t begin, size_t end,
                                      double ping_spacing_m);
/// Time of each keypoint's row [s]: the ping timestamps, interpolated between
/// rows (rows index `pings`; clamped to its first and last ping).
std::vector<double> keypointTimes(const std::vector<SideScanPing>& pings, const std::vector<SeabedLandmark>& kps);
/// Converts a column coordinate of the ground image to the signed across-track
/// range y [m] (+ port).
double acrossTrack(double col, int port_cols, double res_m);

/// Number of threads OpenCV may use (cv::setNumThreads); 1 = one core, for
/// benchmarks that report single-core figures.
void setOpenCvThreads(int n);

/// The whole chain on pings [begin, end): ground range, median, 8-bit, SIFT, cap.
BlockResult processBlock(const std::vector<SideScanPing>& pings, size_t begin, size_t end,
                         const ProcessingParams& params);

}  // namespace amm::sonar
