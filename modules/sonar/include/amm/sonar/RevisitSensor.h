// Revisits as a sensor of the particle filter: the relative pose between two
// windows of side-scan blocks that image the same seabed, fitted from their
// images (the machinery of amm-sonar-motion's revisit mode, RevisitMotion.h),
// weighs each particle by how well its own poses at the two windows agree
// with the fit (docs/sonar.md, "Revisits in the filter").
//
// Glossary
//   window c     W consecutive blocks (W = [sonar_revisit] window_blocks), one
//                every window_stride_blocks steps; its reference step r is the
//                (⌊W/2⌋ + 1)-th, its keypoints (up to max_keypoints_per_window,
//                SIFT on the W blocks at once) are placed in the frame of the
//                reference pose on the arcs of the DVL controls
//   x_r^i        particle i's pose at window c's reference step: the pose at
//                the step the window completes, moved back along the controls
//                (one rigid motion for every particle), stored with the window
//                and re-indexed by the ancestors after every resampling
//   T            the fit: window c's reference pose in the frame of an earlier
//                window p's (BlockMotion: dx, dy, dheading), from matched
//                keypoints and RANSAC
//   e_i          T − (x_p^i ⊖ x_c^i), heading wrapped
//   log ℓ_i      −½ (e_x² + e_y²)/σ_t² − ½ e_θ²/σ_θ²  (σ_t = revisit_std_m,
//                σ_θ = revisit_std_deg), made robust as the landmarks'
//                likelihood: log(ε + ℓ_i / max ℓ), ε = outlier_weight
//
// Candidates for a new window are the earlier windows at least min_time_gap_s
// older whose weighted-mean reference pose lies within max_distance_m plus
// three standard deviations of the current particle cloud, with headings
// within max_heading_difference_deg (or opposite, with opposite_headings: the
// turned descriptors are matched); the nearest revisit_max_fits are fitted and
// the one with the most inliers weighs the particles, provided its inliers lie on
// the same side of both sonars (a fit between views from opposite sides matched
// highlights with shadows). A fit far outside the cloud is not rejected: it is
// what corrects a filter whose noise is too small (measured: a χ² gate on the
// cloud's spread of x_p^i ⊖ x_c^i refused every fit of the static filter after
// the DVL change, 28 of 28 on seed 101 of the repeat survey). The likelihood depends on
// a particle's past, like the landmark map's (the genealogy smoother is the
// formally consistent one; docs/sonar.md).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "amm/filter/SensorModel.h"
#include "amm/motion/VelocityModel.h"
#include "amm/sonar/DynamicLandmarkMap.h"
#include "amm/sonar/RevisitMotion.h"

namespace amm::sonar
{
class RevisitSensor : public filter::SensorModel
{
   public:
    /// `cache` is shared by the filters over one dataset: each window's SIFT runs once.
    RevisitSensor(const LandmarkConfig& landmarks, const RevisitConfig& revisit, std::shared_ptr<FeatureCache> cache);

    /// The coming step: its time, the DVL control into it, its observations.
    void setObservation(double t, const motion::VelocityControl& u,
                        const std::vector<std::shared_ptr<mrpt::obs::CObservation>>& observations);
    bool addLogLikelihood(const filter::ParticleView& view, double* loglik) override;

    size_t windows() const { return windows_.size(); }
    size_t fits() const { return fits_; }        ///< windows weighed by a fit
    size_t attempts() const { return attempts_; }  ///< pairs fitted (successful or not)
    size_t rejectedSide() const { return rejected_side_; }    ///< fits between views from opposite sides
    /// Every fit that weighed: (reference step of the new window, of the earlier one, inliers).
    const std::vector<std::array<size_t, 3>>& fitLog() const { return fit_log_; }

    /// What one fit said, for tests and diagnostics.
    struct Fit
    {
        size_t step = 0, window = 0, earlier = 0;  ///< the step and the two windows' reference steps
        BlockMotion motion;
        motion::Pose2 predicted;  ///< weighted mean of x_p^i ⊖ x_c^i
    };
    void setObserver(std::function<void(const Fit&)> f) { observer_ = std::move(f); }

   private:
    struct Window
    {
        size_t ref_step = 0;
        double t_ref = 0;
        std::vector<SeabedLandmark> landmarks;
        std::vector<float> x, y, yaw;  ///< per particle x_r^i
        motion::Pose2 mean;
    };
    /// The processed keypoints of the window of the last W blocks (cached).
    const BlockFeatures& process(size_t first, size_t ref);
    /// Stores the new window with every particle's reference pose.
    void store(const filter::ParticleView& view, const BlockFeatures& f, size_t ref, const std::vector<double>& w);
    /// The best fit of the newest window against the earlier candidates (ok = false if none).
    std::pair<BlockMotion, size_t> bestFit(double cloud_std);
    /// The fit's inliers lie on the same side of both sonars (opposite_headings: opposite signs of y).
    static bool sameSide(const Window& a, const std::vector<SeabedLandmark>& b, const BlockMotion& m,
                         bool opposite_headings);


    LandmarkConfig lcfg_;
    RevisitConfig rcfg_;
    std::shared_ptr<FeatureCache> cache_;
    // The DVL's steps so far: time, control, dead-reckoned pose from 0 (x̂_0 = 0).
    std::vector<double> t_;
    std::vector<motion::VelocityControl> u_;
    std::vector<motion::Pose2> dr_{motion::Pose2{}};
    std::vector<std::shared_ptr<mrpt::obs::CObservation>> blocks_;  ///< per step (null: none)
    std::vector<Window> windows_;
    std::vector<std::array<size_t, 3>> fit_log_;
    size_t step_ = 0, fits_ = 0, attempts_ = 0, rejected_side_ = 0;
    std::function<void(const Fit&)> observer_;
};

}  // namespace amm::sonar
