// Dynamic sonar landmarks in the particle filter (docs/sonar.md). No prior map.
//
// Glossary
//   x_k        a particle: the vehicle pose at the step time t_k
//   t_r        time of the ping (image row) a keypoint lies on
//   Δ_r        pose at t_r relative to the pose at t_k: the arcs of the recent
//              controls run backwards (rigid, so p_r = x_k ⊕ Δ_r per particle)
//   y          signed across-track ground range of the keypoint [m] (+ port)
//   L, σ_L²    a landmark's world position and its (isotropic) variance
//   σ_r, σ_a   keypoint noise across and along track [m]
//
// Features. SIFT runs on a window of 2C + 1 consecutive blocks (C =
// context_blocks) and keeps the keypoints that lie on the rows of the middle
// block, at most max_keypoints_per_block of them by response. A keypoint of a
// single 30-ping block (3 m along track) has its descriptor cut by the block's
// edges, which fall differently on every revisit; in the middle of a window it
// sees the same seabed each time. The price is a delay of C steps, handled by
// Δ_r. Windows are cached by their middle observation (FeatureCache), so
// several filters over one dataset (static, adaptive, oracle) run SIFT once.
//
// A map per particle (Rao-Blackwellised, as FastSLAM 1.0: Montemerlo et al.
// 2002). Landmark j holds one position L_j^i per particle i and a covariance
// P_j shared by all particles (the measurement is linear in the landmark, so
// the per-particle Kalman filters differ only in their means). After each
// resampling the per-particle positions follow the particles' ancestors. A
// landmark is created from every particle's own pose, so each particle's map
// is consistent with its own trajectory: when the vehicle comes back, the
// particles whose whole past fits what it sees gain weight, and their maps
// come with them. (A single map made from the weighted mean would freeze the
// dead-reckoning error of the first pass into every later one.)
//
// Measurement of landmark j by particle i: the keypoint's world position
// z_i = x_i ⊕ Δ_r ⊕ (0, y), noise R = Rot(θ_r)·diag(σ_a², σ_r²)·Rot(θ_r)ᵀ,
// innovation ν_i = z_i − L_j^i, S_j = P_j + R,
//     log ℓ_i = −½ ν_iᵀ S_j⁻¹ ν_i − ½ log det(2π S_j),
// then each particle's landmark is updated: L_j^i += K ν_i, K = P_j S_j⁻¹,
// P_j ← (I − K) P_j. A new landmark starts at L^i = z_i, P = R.
//
// Side-aware, georeferenced. A keypoint's look direction ℓ is the world
// direction from the sonar to it (the mean sensor heading turned +90° for port,
// −90° for starboard), and its descriptor is taken in the frame (across track
// away from the sonar, along track = ℓ turned +90°): the upright descriptor
// for starboard, the one of the image turned by 180° for port (the ground
// image's port columns run towards nadir). Two views of a patch from the same
// side then describe it in the same orientation whichever way each line was
// flown; from opposite sides a rock's highlight and shadow swap and no
// orientation matches, so a landmark is only a candidate for a keypoint whose
// look direction is within max_look_angle_deg of the landmark's. pairs()
// counts the keypoint-landmark pairs in the position gate by side.
//
// Association, position first. For landmark j the innovations' weighted
// mean ν̄ and spread s² (trace/2) give the normalised distance
// m² = |ν̄|²/v, v = tr(S_j)/2 + s²; candidates are landmarks at least
// min_age_steps old with m < gate_sigma and |ν̄| < gate_m, seen from the same
// side, whose georeferenced descriptor is below max_descriptor_distance. Each is scored m² + (d/descriptor_scale)² + log v
// (a Gaussian in position and in descriptor distance); the best is taken
// alone when every other seabed point (farther than same_point_m from it)
// scores at least association_margin worse, otherwise all within the margin
// form a mixture (soft association; no update then). Robust: log(ε +
// exp(log ℓ_i − max_i log ℓ_i)), ε = outlier_weight, so one wrong
// association cannot empty the particle set. A keypoint with no candidate
// and no young landmark within same_point_m (a point already stored from
// this pass) becomes a new landmark.
#pragma once

#include <array>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "amm/filter/SensorModel.h"
#include "amm/motion/VelocityModel.h"
#include "amm/sonar/SonarProcessing.h"

namespace mrpt::obs
{
class CObservation;
}

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::sonar
{
/// [sonar_landmarks]
struct LandmarkConfig
{
    static constexpr const char* kSection = "sonar_landmarks";
    double range_std_m = 0.3;   ///< σ_r: keypoint noise across track [m]
    double along_std_m = 0.3;   ///< σ_a: keypoint noise along track [m]
    double gate_sigma = 3;      ///< gate in standard deviations of the predicted position [1]
    double gate_m = 6;          ///< largest gate [m]
    double descriptor_scale = 150;    ///< s_d of the association score [SIFT units]
    double association_margin = 4;    ///< score margin for a unique association [1]
    double max_descriptor_distance = 350;  ///< absolute descriptor gate (SIFT norm 512)
    double outlier_weight = 1e-3;          ///< ε of the robust likelihood
    int max_landmarks = 100000;
    /// Landmarks younger than this many steps are not measured: re-seeing a
    /// point of the same pass says nothing about the drift and would only
    /// shrink the particle cloud. A keypoint matching such a young landmark
    /// is not stored again either.
    int min_age_steps = 10;
    /// Candidates closer than this to the best one count as the same seabed
    /// point in the ratio test [m].
    double same_point_m = 1.0;
    /// C: blocks of context on each side of the block whose keypoints are used.
    int context_blocks = 1;
    /// Largest angle between the look directions of a landmark and a keypoint
    /// for them to be compared [deg]; 180 = compare views from any side.
    double max_look_angle_deg = 60;
    /// Revisits in the filter (RevisitSensor.h): windows of [sonar_revisit]
    /// fitted against earlier ones weigh the particles.
    bool revisit_fits = false;
    /// Keypoints associated one by one with the landmark map (this class);
    /// false leaves only the revisit fits (needs revisit_fits).
    bool associate_keypoints = true;
    double revisit_std_m = 0.5;    ///< σ_t of a fit's translation [m], > 0
    double revisit_std_deg = 1.5;  ///< σ_θ of its heading [deg], > 0
    int revisit_max_fits = 5;      ///< earlier windows fitted per new window, ≥ 1

    /// Reads [section] and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [section] key = value: must be …".
    void validate(const std::string& where = "LandmarkConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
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
    /// Features of one block on its own.
    const BlockFeatures& get(const std::shared_ptr<mrpt::obs::CObservation>& obs);
    /// Features of window[middle], SIFT run over the concatenated window
    /// (consecutive side-scan blocks with equal sample counts; a block that
    /// does not fit is left out of the context).
    const BlockFeatures& get(const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& window, size_t middle);
    size_t blocks() const { return cache_.size(); }
    const ProcessingParams& params() const { return params_; }
    /// Whole windows of RevisitSensor, keyed by their first block: null if not stored yet.
    const BlockFeatures* window(const mrpt::obs::CObservation* first) const
    {
        const auto it = windows_.find(first);
        return it == windows_.end() ? nullptr : &it->second.second;
    }
    const BlockFeatures& storeWindow(const std::shared_ptr<mrpt::obs::CObservation>& first, BlockFeatures f)
    {
        return windows_.emplace(first.get(), std::make_pair(first, std::move(f))).first->second.second;
    }

   private:
    using Cache = std::map<const mrpt::obs::CObservation*, std::pair<std::shared_ptr<mrpt::obs::CObservation>, BlockFeatures>>;
    ProcessingParams params_;
    Cache cache_, windows_;
};

/// The predicted particles' normalised weights (the previous posterior's) into w;
/// uniform when the view has no log-weights or none is finite.
void normalisedWeights(const filter::ParticleView& view, std::vector<double>& w);
/// Per-particle columns after a resampling: col[i] ← col[a[i]]; nothing when a
/// is the identity. Sensor models that keep state per particle call it.
void followAncestors(const std::vector<uint32_t>& a, const std::vector<std::vector<float>*>& columns);

/// A landmark as the map reports it: the weighted mean over the particles.
struct Landmark
{
    double x = 0, y = 0;
    double var = 0;  ///< tr(P)/2 [m²]
    double pxx = 0, pxy = 0, pyy = 0;  ///< P, shared by the particles [m²]
    std::array<float, 128> descriptor{};  ///< georeferenced (see the file comment)
    double look_x = 0, look_y = 0;        ///< look direction when it was made (unit)
    size_t created_step = 0, observations = 0;
};

/// Keypoint-landmark pairs in the position gate, by the side they were seen from.
struct SidePairs
{
    size_t same_side = 0, opposite_side = 0;
};

/// The landmarks as a sensor model of the filter (filter::SensorModel): the
/// caller hands it each step's side-scan blocks and the DVL's control
/// (setObservation) before every filter step, also at steps without a block;
/// it keeps one map per particle and follows the filter's ancestors.
class DynamicLandmarkMap : public filter::SensorModel
{
   public:
    DynamicLandmarkMap(LandmarkConfig cfg, std::shared_ptr<FeatureCache> cache);

    /// The coming step: its time, the control that moved the vehicle into it
    /// and its observations (the side-scan block among them, if any).
    void setObservation(double t, const motion::VelocityControl& u,
                        const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& observations);
    /// Weighs the predicted particles with this step's keypoints and updates
    /// every particle's map; false if no keypoint was associated.
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override;

    const std::vector<Landmark>& landmarks() const { return map_; }
    /// Particle i's position of landmark j.
    std::pair<double, double> landmarkOf(size_t j, size_t i) const { return {lx_[j][i], ly_[j][i]}; }
    size_t matched() const { return matched_; }
    size_t keypoints() const { return keypoints_; }
    /// Keypoints associated with more than one landmark (soft association).
    size_t ambiguous() const { return ambiguous_; }
    const SidePairs& pairs() const { return pairs_; }
    /// The keypoint's descriptor in the georeferenced frame (port: turned by 180°).
    static const std::array<float, 128>& georeferenced(const SeabedLandmark& kp)
    {
        return kp.y_m > 0 ? kp.descriptor_turned : kp.descriptor;
    }
    /// The other one: the keypoint as a view from the opposite side would describe it.
    static const std::array<float, 128>& otherSide(const SeabedLandmark& kp)
    {
        return kp.y_m > 0 ? kp.descriptor : kp.descriptor_turned;
    }

    /// What the map did with one keypoint, for tests and diagnostics.
    struct Event
    {
        size_t step = 0;
        double t = 0;                ///< time of the keypoint's row [s]
        double y_m = 0;              ///< its signed across-track range [m]
        int created = -1;            ///< index of the landmark made from it (at the next step), or −1
        std::vector<int> associated; ///< landmarks it was associated with (empty: none)
        std::vector<std::pair<double, int>> candidates;  ///< (descriptor distance, landmark) in the gate
        /// (|ν̄|, landmark) of the old landmarks the position gate refused (filled only
        /// when an observer is set): beyond gate_m or beyond gate_sigma.
        std::vector<std::pair<double, int>> gated;
        double qx = 0, qy = 0;       ///< predicted world position [m]
    };
    void setObserver(std::function<void(const Event&)> f) { observer_ = std::move(f); }

    /// Pose at time t_k − back on the arc of u ending at x.
    static motion::Pose2 backAlongArc(const motion::Pose2& x, const motion::VelocityControl& u, double back);

   private:
    /// A keypoint's predicted world position per particle and its noise.
    struct Prediction
    {
        std::vector<double> zx, zy;       ///< z_i per particle
        double qx = 0, qy = 0, qvar = 0;  ///< weighted mean and spread of z
        double Rxx = 0, Rxy = 0, Ryy = 0; ///< keypoint noise in the world frame
        double look_x = 0, look_y = 0;    ///< look direction (unit, world)
    };
    /// The landmarks a keypoint is associated with (empty: none), its gate candidates, and
    /// whether a young landmark of this pass is at the same point.
    struct Association
    {
        std::vector<int> use;
        std::vector<std::pair<double, int>> candidates;
        std::vector<std::pair<double, int>> gated;  ///< refused by the position gate (observed runs only)
        bool young = false;
    };

    /// Δ: pose at time t relative to the pose at the newest recorded step.
    motion::Pose2 relativePose(double t) const;
    void refreshMean(size_t j, const std::vector<double>& w);
    /// The features of the middle block of the window, once C blocks follow it; null before.
    const BlockFeatures* windowFeatures();
    void predict(const SeabedLandmark& kp, double t, const filter::ParticleSet& ps, Prediction& pr) const;
    Association associate(const SeabedLandmark& kp, const Prediction& pr);
    void createLandmark(const SeabedLandmark& kp, const Prediction& pr);
    /// Adds the robust mixture likelihood over the associated landmarks; false if it is zero everywhere.
    bool addMixtureLikelihood(const std::vector<int>& use, const Prediction& pr, double* loglik);
    /// Kalman update of every particle's position of landmark j.
    void update(int j, const Prediction& pr);

    LandmarkConfig cfg_;
    std::shared_ptr<FeatureCache> cache_;
    std::vector<Landmark> map_;
    std::vector<std::vector<float>> lx_, ly_;  ///< per landmark, per particle
    std::deque<std::shared_ptr<mrpt::obs::CObservation>> window_;
    std::deque<std::pair<double, motion::VelocityControl>> controls_;  ///< (t_k, u_k), newest last
    std::shared_ptr<mrpt::obs::CObservation> block_;  ///< this step's side-scan block, or null
    std::vector<double> w_, tmp_;
    std::vector<double> gauss_;  ///< per associated landmark: ixx, ixy, iyy, lognorm
    std::vector<double> lls_;    ///< per associated landmark, one particle's terms
    Prediction pred_;
    size_t step_ = 0, matched_ = 0, keypoints_ = 0, ambiguous_ = 0;
    SidePairs pairs_;
    std::function<void(const Event&)> observer_;
};

}  // namespace amm::sonar
