// Dynamic sonar landmarks in the particle filter (DESIGN.md §4). No prior map.
//
// Per step, each CObservationSideScan of Step::other is processed once
// (SonarProcessing: ground range, median, SIFT, ≤ 4 keypoints). A keypoint in
// row r of the block was imaged abeam of the vehicle at the time t_r of ping r,
// at signed across-track ground range y (+ port). For a particle x_k (the pose
// at the step time t_k) the sensor pose at t_r is the arc of the step's control
// run backwards for t_k − t_r:  p_r = x_k ∘ arc(−v, −w, t_k − t_r).
//
//   - Association: the keypoint's predicted world position from the current
//     estimate (ParticleFilter::lastStats().estimate propagated with u_k) is
//     q = p_r ⊕ (0, y). Candidates are stored landmarks within gate_m of q;
//     the nearest descriptor (L2 over the 128 floats) is accepted if it is
//     < max_descriptor_distance and, with two or more candidates, passes
//     Lowe's ratio test d1 < ratio·d2.
//   - Measurement of a matched landmark L, per particle, as the thesis's range
//     sensor: d = L − p_r, signed range ρ = sign(d·left)·|d| (the side), residual
//     e = ρ − y ~ N(0, range_std_m²); with along_std_m > 0 also the along-track
//     offset d·forward ~ N(0, along_std_m²) (the keypoint was abeam). Robust:
//     log(ε + exp(−½ e²/σ²…)), ε = outlier_weight, so a wrong association
//     cannot empty the particle set.
//   - Unmatched keypoints become landmarks at the next call, from the
//     posterior estimate of their step (lastStats() then holds it).
//
// The features of a block are cached by observation (FeatureCache), so several
// filters over the same data (static, adaptive, oracle) run SIFT once.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "amm/data/Dataset.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/sonar/SonarProcessing.h"

namespace amm::io
{
class IniReader;
class IniWriter;
}  // namespace amm::io

namespace amm::sonar
{
/// [sonar_landmarks]
struct LandmarkConfig
{
    static constexpr const char* kSection = "sonar_landmarks";
    double range_std_m = 1.0;   ///< σ of the signed across-track range [m]
    double along_std_m = 1.0;   ///< σ of the along-track offset [m]; 0 = range and side only
    double gate_m = 6;          ///< position gate around the predicted landmark [m]
    double ratio = 0.8;         ///< Lowe's ratio test
    double max_descriptor_distance = 300;  ///< absolute descriptor gate (SIFT norm 512)
    double outlier_weight = 1e-3;          ///< ε of the robust likelihood
    int max_landmarks = 100000;
    /// Landmarks younger than this many steps are not measured: a feature cut by
    /// the border of two consecutive blocks gives a biased keypoint in each and
    /// no information about the motion. A keypoint matching such a young
    /// landmark is not stored again either.
    int min_age_steps = 10;
    /// Candidates closer than this to the best one count as the same seabed
    /// point in the ratio test [m].
    double same_point_m = 1.5;

    void fromIni(io::IniReader& ini);
    void toIni(io::IniWriter& out) const;
};

/// Keypoints of one block with the time of each (ping-interpolated).
struct BlockFeatures
{
    std::vector<SeabedLandmark> landmarks;
    std::vector<double> t;  ///< time of the keypoint's row [s]
    bool ok = false;
};

class FeatureCache
{
   public:
    explicit FeatureCache(ProcessingParams p) : params_(p) {}
    const BlockFeatures& get(const std::shared_ptr<mrpt::obs::CObservation>& obs);
    size_t blocks() const { return cache_.size(); }

   private:
    ProcessingParams params_;
    std::map<const mrpt::obs::CObservation*, std::pair<std::shared_ptr<mrpt::obs::CObservation>, BlockFeatures>> cache_;
};

struct Landmark
{
    double x = 0, y = 0;
    std::array<float, 128> descriptor{};
    size_t created_step = 0, observations = 0;
};

class DynamicLandmarkMap
{
   public:
    DynamicLandmarkMap(LandmarkConfig cfg, std::shared_ptr<FeatureCache> cache);

    /// Installs the likelihood in `pf` (which must outlive the hook's use).
    void install(filter::ParticleFilter& pf);

    /// The likelihood: `est` is the posterior estimate of the previous step.
    bool apply(const data::Step& s, const filter::ParticleSet& p, std::vector<double>& loglik,
               const motion::Pose2& prev_estimate);

    const std::vector<Landmark>& landmarks() const { return map_; }
    size_t matched() const { return matched_; }
    size_t keypoints() const { return keypoints_; }

    /// Pose at time t_k − back on the arc of u ending at x.
    static motion::Pose2 backAlongArc(const motion::Pose2& x, const motion::Control& u, double back);

   private:
    struct Pending
    {
        SeabedLandmark kp;
        double back = 0;
        motion::Control u;
    };
    void flushPending(const motion::Pose2& posterior);

    LandmarkConfig cfg_;
    std::shared_ptr<FeatureCache> cache_;
    std::vector<Landmark> map_;
    std::vector<Pending> pending_;
    size_t step_ = 0, matched_ = 0, keypoints_ = 0;
};

}  // namespace amm::sonar
