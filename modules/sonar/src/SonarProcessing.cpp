#include "amm/sonar/SonarProcessing.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"

namespace amm::sonar
{
void ProcessingParams::fromIni(config::IniReader& ini, const std::string& s)
{
    ini.claimSection(s);
    ground_resolution_m = ini.getDouble(s, "ground_resolution_m", ground_resolution_m, config::Bounds::gt(0));
    max_ground_range_m = ini.getDouble(s, "max_ground_range_m", max_ground_range_m, config::Bounds::ge(0));
    median_kernel_pings = static_cast<int>(ini.getInt(s, "median_kernel_pings", median_kernel_pings, 1, 99));
    column_gain_normalisation = ini.getBool(s, "column_gain_normalisation", column_gain_normalisation);
    clip_low_percent = ini.getDouble(s, "clip_low_percent", clip_low_percent, config::Bounds::closed(0, 100));
    clip_high_percent = ini.getDouble(s, "clip_high_percent", clip_high_percent, config::Bounds::closed(0, 100));
    sift_contrast_threshold =
        ini.getDouble(s, "sift_contrast_threshold", sift_contrast_threshold, config::Bounds::gt(0));
    sift_edge_threshold = ini.getDouble(s, "sift_edge_threshold", sift_edge_threshold, config::Bounds::gt(0));
    sift_sigma = ini.getDouble(s, "sift_sigma", sift_sigma, config::Bounds::gt(0));
    sift_upright = ini.getBool(s, "sift_upright", sift_upright);
    keypoint_polarity = ini.getEnum(s, "keypoint_polarity", keypoint_polarity,
                                    {{"any", Polarity::Any}, {"bright", Polarity::Bright}, {"dark", Polarity::Dark}});
    max_keypoints_per_block =
        static_cast<int>(ini.getInt(s, "max_keypoints_per_block", max_keypoints_per_block, 0, 100000));
    ping_spacing_m = ini.getDouble(s, "ping_spacing_m", ping_spacing_m, config::Bounds::gt(0));
    min_ground_range_m = ini.getDouble(s, "min_ground_range_m", min_ground_range_m, config::Bounds::ge(0));
    despeckle_sigma_px = ini.getDouble(s, "despeckle_sigma_px", despeckle_sigma_px, config::Bounds::closed(0, 50));
    min_pings_per_block = static_cast<int>(ini.getInt(s, "min_pings_per_block", min_pings_per_block, 1, 100000));
    validate(ini.name() + ": [" + s + "]");
}

void ProcessingParams::validate(const std::string& where) const
{
    auto fail = [&](const std::string& what) { throw InputError(where + " " + what); };
    if (!(ground_resolution_m > 0)) fail("ground_resolution_m = " + config::formatDouble(ground_resolution_m) + ": must be > 0");
    if (median_kernel_pings < 1 || median_kernel_pings % 2 == 0)
        fail("median_kernel_pings = " + std::to_string(median_kernel_pings) + ": must be odd and >= 1");
    if (!(clip_low_percent < clip_high_percent))
        fail("clip_low_percent = " + config::formatDouble(clip_low_percent) + ", clip_high_percent = " +
             config::formatDouble(clip_high_percent) + ": must have clip_low_percent < clip_high_percent");
    if (!(sift_contrast_threshold > 0)) fail("sift_contrast_threshold: must be > 0");
    if (max_keypoints_per_block < 0) fail("max_keypoints_per_block: must be >= 0");
    if (!(ping_spacing_m > 0)) fail("ping_spacing_m: must be > 0");
}

void ProcessingParams::toIni(config::IniWriter& out, const std::string& s) const
{
    out.set(s, "ground_resolution_m", ground_resolution_m);
    out.set(s, "max_ground_range_m", max_ground_range_m);
    out.set(s, "median_kernel_pings", median_kernel_pings);
    out.set(s, "column_gain_normalisation", column_gain_normalisation);
    out.set(s, "clip_low_percent", clip_low_percent);
    out.set(s, "clip_high_percent", clip_high_percent);
    out.set(s, "sift_contrast_threshold", sift_contrast_threshold);
    out.set(s, "sift_edge_threshold", sift_edge_threshold);
    out.set(s, "sift_sigma", sift_sigma);
    out.set(s, "sift_upright", sift_upright);
    out.set(s, "keypoint_polarity", keypoint_polarity == Polarity::Bright ? "bright"
                                    : keypoint_polarity == Polarity::Dark ? "dark"
                                                                          : "any");
    out.set(s, "max_keypoints_per_block", max_keypoints_per_block);
    out.set(s, "ping_spacing_m", ping_spacing_m);
    out.set(s, "min_ground_range_m", min_ground_range_m);
    out.set(s, "despeckle_sigma_px", despeckle_sigma_px);
    out.set(s, "min_pings_per_block", min_pings_per_block);
}

void setOpenCvThreads(int n) { cv::setNumThreads(n); }

std::vector<float> slantToGround(const std::vector<uint16_t>& row, double slant_range_m, double altitude_m,
                                 double res_m, int ncols)
{
    std::vector<float> out(std::max(ncols, 0), 0.0f);
    const int n = static_cast<int>(row.size());
    if (n == 0 || !(slant_range_m > 0)) return out;
    const double rs = slant_range_m / n;
    const double h2 = altitude_m * altitude_m;
    for (int j = 0; j < ncols; ++j)
    {
        const double g = (j + 0.5) * res_m;
        const double s = std::sqrt(g * g + h2);
        const double f = s / rs - 0.5;  // fractional sample index (centres at (i+0.5)·rs)
        if (f > n - 1) break;           // beyond the slant range
        const int i = std::max(0, static_cast<int>(std::floor(f)));
        const double a = std::clamp(f - i, 0.0, 1.0);
        const int i1 = std::min(i + 1, n - 1);
        out[j] = static_cast<float>((1 - a) * row[i] + a * row[i1]);
    }
    return out;
}

void alongTrackMedian(GroundImage& img, int k)
{
    if (k <= 1 || img.rows == 0) return;
    const int h = k / 2;
    const GroundImage src = img;
    std::vector<float> win(k);
    for (int c = 0; c < img.cols; ++c)
        for (int r = 0; r < img.rows; ++r)
        {
            for (int d = -h; d <= h; ++d) win[d + h] = src.at(std::clamp(r + d, 0, img.rows - 1), c);
            std::nth_element(win.begin(), win.begin() + h, win.end());
            img.at(r, c) = win[h];
        }
}

std::vector<double> keypointTimes(const std::vector<SideScanPing>& pings, const std::vector<SeabedLandmark>& kps)
{
    std::vector<double> t;
    const int n = static_cast<int>(pings.size());
    for (const auto& L : kps)
    {
        const double r = std::clamp(static_cast<double>(L.row), 0.0, double(n - 1));
        const int r0 = static_cast<int>(std::floor(r)), r1 = std::min(r0 + 1, n - 1);
        const double t0 = mrpt::Clock::toDouble(pings[r0].timestamp), t1 = mrpt::Clock::toDouble(pings[r1].timestamp);
        t.push_back(t0 + (r - r0) * (t1 - t0));
    }
    return t;
}

std::vector<double> alongTrackOffsets(const std::vector<SideScanPing>& pings, size_t begin, size_t end,
                                      double ping_spacing_m)
{
    std::vector<double> x;
    if (end <= begin) return x;
    x.reserve(end - begin);
    x.push_back(0.0);
    for (size_t i = begin + 1; i < end; ++i)
    {
        const auto& p = pings[i];
        const double dt = mrpt::Clock::toDouble(p.timestamp) - mrpt::Clock::toDouble(pings[i - 1].timestamp);
        double d = ping_spacing_m;
        if (p.has_nav && std::isfinite(p.speed_mps) && p.speed_mps >= 0 && dt > 0 && std::isfinite(dt))
            d = p.speed_mps * dt;
        x.push_back(x.back() + d);
    }
    return x;
}

double acrossTrack(double col, int port_cols, double res_m)
{
    if (col < port_cols - 0.5) return (port_cols - col - 0.5) * res_m;  // port: + (left)
    return -(col - port_cols + 0.5) * res_m;                       // starboard: −
}

namespace
{
/// Counts a recoverable problem of the block by kind and keeps its message.
void warn(BlockResult& b, const std::string& kind, const std::string& msg)
{
    ++b.warning_counts[kind];
    b.warnings.push_back(msg);
}

/// Marks the block as not processed, with its reason counted as a warning; returns false.
bool skip(BlockResult& b, const std::string& kind, const std::string& reason)
{
    b.ok = false;
    b.skip_reason = reason;
    ++b.warning_counts[kind];
    b.warnings.push_back(reason);
    return false;
}

/// An altitude the slant-to-ground correction can use: in (0, slant range).
bool validAltitude(const SideScanPing& p)
{
    return std::isfinite(p.altitude_m) && p.altitude_m > 0 && p.altitude_m < p.slant_range_m;
}

/// Rows must be usable: both sides present with equal length, a positive range.
bool checkRows(const std::vector<SideScanPing>& pings, size_t begin, size_t end, BlockResult& b)
{
    for (size_t i = begin; i < end; ++i)
    {
        const auto& p = pings[i];
        if (p.port.empty() || p.stbd.empty() || p.port.size() != p.stbd.size())
            return skip(b, "mismatched_rows", "ping " + std::to_string(i) + ": port has " + std::to_string(p.port.size()) +
                                                  " samples, starboard " + std::to_string(p.stbd.size()) +
                                                  " (expected equal, non-zero)");
        if (!(p.slant_range_m > 0) || !std::isfinite(p.slant_range_m))
            return skip(b, "bad_range", "ping " + std::to_string(i) + ": slant range " + std::to_string(p.slant_range_m) +
                                            " m (expected > 0)");
    }
    return true;
}

/// Altitude of each ping of the block, the highest one and the shortest range.
struct BlockAltitudes
{
    std::vector<double> h_m;  ///< per ping of the block
    double max_h_m = 0, min_range_m = 0;
};

/// Altitudes: a ping with altitude outside (0, R) borrows the nearest valid one
/// (a warning); false (block skipped) when no ping has a valid altitude.
bool blockAltitudes(const std::vector<SideScanPing>& pings, size_t begin, size_t end, const std::string& where,
                    BlockResult& b, BlockAltitudes& a)
{
    a.h_m.assign(b.num_pings, 0.0);
    std::vector<int> valid;
    for (size_t i = begin; i < end; ++i)
        if (validAltitude(pings[i])) valid.push_back(static_cast<int>(i));
    if (valid.empty())
        return skip(b, "bad_altitude", where + ": no ping has an altitude in (0, slant range) (altitude " +
                                           std::to_string(pings[begin].altitude_m) + " m, range " +
                                           std::to_string(pings[begin].slant_range_m) + " m)");
    a.max_h_m = 0;
    a.min_range_m = pings[begin].slant_range_m;
    for (size_t i = begin; i < end; ++i)
    {
        double h = pings[i].altitude_m;
        if (!validAltitude(pings[i]))
        {
            const int near = *std::min_element(valid.begin(), valid.end(), [&](int x, int c) {
                return std::abs(x - static_cast<int>(i)) < std::abs(c - static_cast<int>(i));
            });
            h = pings[near].altitude_m;
            std::ostringstream m;
            m << "ping " << i << ": altitude " << pings[i].altitude_m << " m not in (0, " << pings[i].slant_range_m
              << ") m; used " << h << " m from ping " << near;
            warn(b, "altitude_substituted", m.str());
        }
        a.h_m[i - begin] = h;
        a.max_h_m = std::max(a.max_h_m, h);
        a.min_range_m = std::min(a.min_range_m, pings[i].slant_range_m);
    }
    return true;
}

/// Ground-range image of the block (b.ground) after the along-track median;
/// false (block skipped) when the swath gives fewer than 8 columns per side.
bool groundImage(const std::vector<SideScanPing>& pings, size_t begin, const BlockAltitudes& a,
                 const ProcessingParams& prm, const std::string& where, BlockResult& b)
{
    double swath = std::sqrt(a.min_range_m * a.min_range_m - a.max_h_m * a.max_h_m);
    if (prm.max_ground_range_m > 0) swath = std::min(swath, prm.max_ground_range_m);
    const int P = static_cast<int>(std::floor(swath / prm.ground_resolution_m));
    if (P < 8)
        return skip(b, "narrow_swath", where + ": ground swath " + std::to_string(swath) + " m gives " +
                                           std::to_string(P) + " columns per side (need >= 8)");
    GroundImage& g = b.ground;
    g.rows = static_cast<int>(b.num_pings);
    g.port_cols = P;
    g.cols = 2 * P;
    g.resolution_m = prm.ground_resolution_m;
    g.data.assign(size_t(g.rows) * g.cols, 0.0f);
    for (int r = 0; r < g.rows; ++r)
    {
        const auto& p = pings[begin + r];
        const auto port = slantToGround(p.port, p.slant_range_m, a.h_m[r], g.resolution_m, P);
        const auto stbd = slantToGround(p.stbd, p.slant_range_m, a.h_m[r], g.resolution_m, P);
        for (int j = 0; j < P; ++j)
        {
            g.at(r, P - 1 - j) = port[j];
            g.at(r, P + j) = stbd[j];
        }
    }
    alongTrackMedian(g, prm.median_kernel_pings);
    return true;
}

/// The image's samples, each column divided by its mean when `normalise` (range gain).
std::vector<float> columnGainNormalised(const GroundImage& g, bool normalise)
{
    std::vector<float> v = g.data;
    if (!normalise) return v;
    for (int c = 0; c < g.cols; ++c)
    {
        double m = 0;
        for (int r = 0; r < g.rows; ++r) m += v[size_t(r) * g.cols + c];
        m /= g.rows;
        for (int r = 0; r < g.rows; ++r) v[size_t(r) * g.cols + c] = m > 0 ? float(v[size_t(r) * g.cols + c] / m) : 0.0f;
    }
    return v;
}

/// The q-th percentile (nearest rank) of `v`, which it partially reorders.
float percentile(std::vector<float>& v, double q)
{
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q / 100.0 * (v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

/// 8-bit image (b.image): column gain, then the clip percentiles mapped to 0
/// and 255; false (block skipped) when the block has no contrast.
bool normaliseTo8Bit(const ProcessingParams& prm, const std::string& where, BlockResult& b)
{
    const GroundImage& g = b.ground;
    const auto [mnIt, mxIt] = std::minmax_element(g.data.begin(), g.data.end());
    if (*mnIt == *mxIt)
        return skip(b, "no_contrast", where + ": every sample is " + std::to_string(*mnIt) +
                                          " (all-black or all-saturated block)");
    const std::vector<float> v = columnGainNormalised(g, prm.column_gain_normalisation);
    std::vector<float> sorted = v;
    const float lo = percentile(sorted, prm.clip_low_percent), hi = percentile(sorted, prm.clip_high_percent);
    if (!(hi > lo))
        return skip(b, "no_contrast", where + ": percentiles " + std::to_string(prm.clip_low_percent) + "% and " +
                                          std::to_string(prm.clip_high_percent) + "% are equal (" +
                                          std::to_string(lo) + "): no contrast to normalise");
    b.image.resize(v.size());
    for (size_t i = 0; i < v.size(); ++i)
        b.image[i] = static_cast<uint8_t>(std::lround(std::clamp((v[i] - lo) / (hi - lo), 0.0f, 1.0f) * 255.0f));
    return true;
}

/// SIFT keypoints of the block with their descriptors (rows match `kps`).
struct SiftKeypoints
{
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;         ///< at each keypoint's orientation (0 when upright)
    cv::Mat desc_turned;  ///< upright only: at orientation 180°; else empty
    size_t detected = 0;  ///< keypoints SIFT found, before de-duplication
};

/// Upright SIFT: detect, drop the orientation copies (same point and scale),
/// then compute the descriptors at angle 0 and at 180°.
SiftKeypoints uprightSift(cv::SIFT& sift, const cv::Mat& img)
{
    SiftKeypoints s;
    std::vector<cv::KeyPoint> det;
    sift.detect(img, det);
    s.detected = det.size();
    std::stable_sort(det.begin(), det.end(),
                     [](const cv::KeyPoint& a, const cv::KeyPoint& c) { return a.response > c.response; });
    for (auto& kp : det)
    {
        bool dup = false;
        for (const auto& k : s.kps)
            dup = dup || (std::abs(k.pt.x - kp.pt.x) < 1e-3f && std::abs(k.pt.y - kp.pt.y) < 1e-3f &&
                          std::abs(k.size - kp.size) < 1e-3f);
        if (dup) continue;
        kp.angle = 0;
        s.kps.push_back(kp);
    }
    if (!s.kps.empty())
    {
        sift.compute(img, s.kps, s.desc);
        auto turned = s.kps;
        for (auto& kp : turned) kp.angle = 180;
        sift.compute(img, turned, s.desc_turned);
    }
    return s;
}

/// Blurs the 8-bit image in place (despeckle_sigma_px), then runs SIFT on it.
SiftKeypoints detectKeypoints(cv::Mat& img, const ProcessingParams& prm)
{
    if (prm.despeckle_sigma_px > 0)
    {
        cv::Mat blurred;
        cv::GaussianBlur(img, blurred, cv::Size(0, 0), prm.despeckle_sigma_px, prm.despeckle_sigma_px, cv::BORDER_REFLECT);
        blurred.copyTo(img);  // into b.image: the image the keypoints are found on
    }
    auto sift = cv::SIFT::create(0, 3, prm.sift_contrast_threshold, prm.sift_edge_threshold, prm.sift_sigma);
    if (prm.sift_upright) return uprightSift(*sift, img);
    SiftKeypoints s;
    sift->detectAndCompute(img, cv::noArray(), s.kps, s.desc);
    s.detected = s.kps.size();  // including orientation duplicates
    return s;
}

/// Polarity of each keypoint: mean of its inner disc minus mean of the ring
/// around it, over 255 (> 0 bright, < 0 dark).
std::vector<float> keypointContrast(const std::vector<cv::KeyPoint>& kps, const BlockResult& b)
{
    const GroundImage& g = b.ground;
    std::vector<float> contrast(kps.size(), 0.0f);
    for (size_t k = 0; k < kps.size(); ++k)
    {
        const double r1 = std::max(1.0, kps[k].size / 4.0), r2 = std::max(2.0, kps[k].size / 2.0);
        const int cx = static_cast<int>(std::lround(kps[k].pt.x)), cy = static_cast<int>(std::lround(kps[k].pt.y));
        const int R = static_cast<int>(std::ceil(r2));
        double si = 0, so = 0;
        int ni = 0, no = 0;
        for (int dy = -R; dy <= R; ++dy)
            for (int dx = -R; dx <= R; ++dx)
            {
                const int x = cx + dx, y = cy + dy;
                if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) continue;
                const double d = std::hypot(double(dx), double(dy));
                const double v = b.image[size_t(y) * g.cols + x];
                if (d <= r1)
                    si += v, ++ni;
                else if (d <= r2)
                    so += v, ++no;
            }
        if (ni && no) contrast[k] = static_cast<float>((si / ni - so / no) / 255.0);
    }
    return contrast;
}

/// Indices of the keypoints that become landmarks, strongest first: at most
/// max_keypoints_per_block, outside min_ground_range_m, of the wanted polarity,
/// and one per seabed point (SIFT repeats a keypoint once per dominant
/// orientation; the strongest copy of keypoints closer than 1 pixel is kept).
std::vector<int> selectKeypoints(const std::vector<cv::KeyPoint>& all, const std::vector<float>& contrast,
                                 const GroundImage& g, const ProcessingParams& prm)
{
    std::vector<int> order(all.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int c) { return all[a].response > all[c].response; });
    std::vector<int> kept;
    for (const int k : order)
    {
        if (static_cast<int>(kept.size()) >= prm.max_keypoints_per_block) break;
        if (std::abs(acrossTrack(all[k].pt.x, g.port_cols, g.resolution_m)) < prm.min_ground_range_m) continue;
        if ((prm.keypoint_polarity == ProcessingParams::Polarity::Bright && !(contrast[k] > 0)) ||
            (prm.keypoint_polarity == ProcessingParams::Polarity::Dark && !(contrast[k] < 0)))
            continue;
        bool dup = false;
        for (const int j : kept)
        {
            const double dx = all[k].pt.x - all[j].pt.x, dy = all[k].pt.y - all[j].pt.y;
            dup = dup || (dx * dx + dy * dy < 1.0);
        }
        if (!dup) kept.push_back(k);
    }
    return kept;
}

/// Landmark of keypoint k: image position, seabed position (x from the rows'
/// along-track offsets, y across track) and its descriptors.
SeabedLandmark makeLandmark(const SiftKeypoints& s, int k, float contrast, const BlockResult& b)
{
    const auto& kp = s.kps[k];
    const GroundImage& g = b.ground;
    SeabedLandmark L;
    L.row = kp.pt.y;
    L.col = kp.pt.x;
    L.response = kp.response;
    L.size_px = kp.size;
    L.contrast = contrast;
    L.y_m = acrossTrack(kp.pt.x, g.port_cols, g.resolution_m);
    const double rr = std::clamp(static_cast<double>(kp.pt.y), 0.0, double(g.rows - 1));
    const int r0 = static_cast<int>(std::floor(rr));
    const int r1 = std::min(r0 + 1, g.rows - 1);
    L.x_m = b.along_m[r0] + (rr - r0) * (b.along_m[r1] - b.along_m[r0]);
    for (int d = 0; d < 128; ++d) L.descriptor[d] = s.desc.at<float>(k, d);
    for (int d = 0; d < 128; ++d)
        L.descriptor_turned[d] = s.desc_turned.empty() ? L.descriptor[d] : s.desc_turned.at<float>(k, d);
    return L;
}

/// SIFT on the 8-bit image, strongest `max_keypoints_per_block` by response, as landmarks.
void extractLandmarks(const ProcessingParams& prm, const std::string& where, BlockResult& b)
{
    cv::Mat img(b.ground.rows, b.ground.cols, CV_8UC1, b.image.data());
    const SiftKeypoints s = detectKeypoints(img, prm);
    b.keypoints_detected = s.detected;
    const std::vector<float> contrast = keypointContrast(s.kps, b);
    for (const int k : selectKeypoints(s.kps, contrast, b.ground, prm))
        b.landmarks.push_back(makeLandmark(s, k, contrast[k], b));
    if (b.landmarks.empty())
        warn(b, "no_keypoints", where + ": no SIFT keypoint above contrast threshold " +
                                    std::to_string(prm.sift_contrast_threshold));
}
}  // namespace

BlockResult processBlock(const std::vector<SideScanPing>& pings, size_t begin, size_t end,
                         const ProcessingParams& prm)
{
    BlockResult b;
    end = std::min(end, pings.size());
    b.first_ping = begin;
    b.num_pings = end > begin ? end - begin : 0;
    const std::string where = "pings " + std::to_string(begin) + ".." + std::to_string(end == 0 ? 0 : end - 1);
    if (b.num_pings == 0)
    {
        skip(b, "empty_block", "block with no pings");
        return b;
    }
    if (static_cast<int>(b.num_pings) < prm.min_pings_per_block)
    {
        skip(b, "short_block", where + ": " + std::to_string(b.num_pings) + " pings, fewer than min_pings_per_block = " +
                                   std::to_string(prm.min_pings_per_block));
        return b;
    }
    BlockAltitudes alt;
    if (!checkRows(pings, begin, end, b) || !blockAltitudes(pings, begin, end, where, b, alt) ||
        !groundImage(pings, begin, alt, prm, where, b) || !normaliseTo8Bit(prm, where, b))
        return b;
    b.along_m = alongTrackOffsets(pings, begin, end, prm.ping_spacing_m);
    extractLandmarks(prm, where, b);
    b.ok = true;
    return b;
}

}  // namespace amm::sonar
