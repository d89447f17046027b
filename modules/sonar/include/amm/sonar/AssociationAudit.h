// Which of the landmark map's associations were right, judged against the true
// trajectory of a simulated run (docs/sonar.md, "Association audit").
//
// A keypoint's true seabed position is where it lies under the true pose at
// the time of its row, z* = x*(t_r) ⊕ (0, y): the geometry of the map's own
// prediction with the true pose in place of a particle's. A landmark's true
// position is that of the keypoint it was made from. An association is right
// when the two lie within tolerance_m of each other.
//
// Per keypoint, one outcome:
//   right            associated with one landmark, and it is the same seabed point
//   wrong            associated with one landmark of another seabed point
//   soft_right       a mixture of landmarks (soft association) holding a right one
//   soft_wrong       a mixture without one
//   missed_descriptor  not associated although a right landmark was a candidate
//                    (in the position gate, old enough, seen from the same side):
//                    the descriptors differed too much
//   missed_gate      not associated, a right landmark old enough and seen from the
//                    same side existed, but outside the position gate: the
//                    estimate had drifted away from it (or, rarely, the map's
//                    look-angle test with the estimated headings refused it). Of
//                    these, missed_gate_sigma_only counts those the map's gate
//                    refused with |ν̄| ≤ gate_m: the gate in standard deviations
//                    (gate_sigma) shut them out, not the one in metres
//   unseen           none of the above: the keypoint was new (or only its young
//                    twin of this pass existed)
// "Seen from the same side" uses the true look directions and the map's
// max_look_angle_deg; "old enough" its min_age_steps. Keypoints whose time, or
// whose associated landmarks' keypoint times, lie outside the true track are
// not judged (untimed()). Runs with associate_keypoints = false have no
// keypoint events.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "amm/motion/Pose2.h"
#include "amm/sonar/DynamicLandmarkMap.h"

namespace amm::sim
{
struct SimResult;
}

namespace amm::sonar
{
/// The true trajectory: poses at increasing times, linearly interpolated
/// between them (a step of the sonar missions is a few metres of arc: the chord
/// is within centimetres of it).
class TrueTrack
{
   public:
    TrueTrack() = default;
    /// t strictly increasing, one pose per time; throws std::invalid_argument otherwise.
    TrueTrack(std::vector<double> t, std::vector<motion::Pose2> poses);
    /// A simulation's x_0..x_T at its step times, x_0 one control interval before the first step.
    static TrueTrack ofSimulation(const sim::SimResult& s);
    /// The pose at time t; nothing outside [t.front(), t.back()].
    std::optional<motion::Pose2> at(double t) const;
    bool empty() const { return t_.empty(); }

   private:
    std::vector<double> t_;
    std::vector<motion::Pose2> poses_;
};

/// Keypoint outcomes (see the file comment), per step or summed.
struct AuditCounts
{
    size_t keypoints = 0;
    size_t right = 0, wrong = 0, soft_right = 0, soft_wrong = 0;
    size_t missed_descriptor = 0, missed_gate = 0, unseen = 0;
    size_t missed_gate_sigma_only = 0;  ///< of missed_gate: refused by gate_sigma alone

    AuditCounts& operator+=(const AuditCounts& o);
};

/// The sum of per-step counts.
AuditCounts sum(const std::vector<AuditCounts>& steps);

class AssociationAudit
{
   public:
    AssociationAudit(TrueTrack truth, const LandmarkConfig& cfg, double tolerance_m = 1.5);
    /// Observes `map` from now on (DynamicLandmarkMap::setObserver; replaces any observer).
    void attach(DynamicLandmarkMap& map);
    /// Judges one keypoint event of the map (what attach() installs).
    void observe(const DynamicLandmarkMap::Event& e);

    /// Outcomes per step: element k − 1 for step k (steps without a keypoint are zero).
    const std::vector<AuditCounts>& perStep() const { return steps_; }
    AuditCounts total() const { return sum(steps_); }
    /// Distances [m] between the true positions of each unique association's keypoint and landmark.
    const std::vector<double>& uniqueDistances() const { return distances_; }
    /// Keypoints not judged: their time, or that of an associated landmark's keypoint, lies outside the true track.
    size_t untimed() const { return untimed_; }
    double tolerance() const { return tol_; }

   private:
    struct TrueLandmark
    {
        double x = 0, y = 0, look_x = 0, look_y = 0;
        size_t created_step = 0;
    };
    /// Index of a right landmark old enough and seen from the same side as the
    /// keypoint (the nearest), or −1.
    int rightLandmark(double x, double y, double look_x, double look_y, size_t step) const;

    TrueTrack truth_;
    double tol_, gate_m_, min_look_cos_;
    size_t min_age_;
    std::vector<std::optional<TrueLandmark>> landmarks_;  ///< by the map's index; empty if its keypoint was untimed
    std::vector<AuditCounts> steps_;
    std::vector<double> distances_;
    size_t untimed_ = 0;
};

}  // namespace amm::sonar
