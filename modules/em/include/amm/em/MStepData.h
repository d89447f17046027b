// Sufficient statistics of the E-step for the M-step (docs/motion-models.md#the-inverse-and-its-two-branches, docs/em.md#the-m-step).
//
// Glossary
//   j, t          sampled (smoothed) trajectory and step; x_t → x_{t+1} under u_t
//   u_t           control (v_t, w_t, Δt) that moves pose t to pose t+1
//   (V, W, Γ)_k   velocities of branch k ∈ {f (forward, V ≥ 0), b (backward, V ≤ 0)}
//                 of the exact two-branch inverse of x_t → x_{t+1}
//   p_t           posterior probability of the forward branch under the current
//                 parameters θ_old (VelocityModel::forwardBranchProbability)
//   d_{c,k}       raw deviation of channel c on branch k: V_k − v, W_k − w, Γ_k
//   e_{c,k}(b)    motion error d_{c,k} − b_c (it depends on the bias, so the
//                 per-branch velocities are stored, not e²)
//
// The M-step needs, per sample and channel, the branch-weighted moments
//   m1 = p·d_f + (1−p)·d_b,   m2 = p·d_f² + (1−p)·d_b²,
// so that E[e²](b) = p·(d_f − b)² + (1−p)·(d_b − b)² = m2 − 2·b·m1 + b².
#pragma once

#include <cstddef>
#include <vector>

#include "amm/motion/MotionParams.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

namespace amm::em
{
/// One transition x_t → x_{t+1} of one sampled trajectory.
struct TransitionSample
{
    motion::Control u;
    motion::InverseResult inv;  ///< both branches (velocities and log|det J|)
    double p_forward = 1.0;     ///< posterior of the forward branch, in [0, 1]
    /// Odometry model: inv.forward.vel holds the true increment (X, Y, P), the
    /// backward branch is empty (log-Jacobian −∞) and p_forward = 1.
    motion::MotionModel model = motion::MotionModel::Velocity;
};

/// Regressor of the variances at a sample's control: (v², w², 1), or for the
/// odometry model (d², Δφ², 1).
inline motion::Regressor regressor(const TransitionSample& s)
{
    if (s.model == motion::MotionModel::Odometry)
        return {s.u.odo_x * s.u.odo_x + s.u.odo_y * s.u.odo_y, s.u.odo_yaw * s.u.odo_yaw, 1.0};
    return motion::regressor(s.u.v, s.u.w);
}

/// Branch-weighted moments of one channel's deviation d = (velocity − command).
struct ChannelMoments
{
    double m1 = 0;  ///< p·d_f + (1−p)·d_b
    double m2 = 0;  ///< p·d_f² + (1−p)·d_b²
};

class MStepData
{
   public:
    /// Adds one transition. Throws std::invalid_argument if a velocity is not
    /// finite, dt ≤ 0 or p_forward ∉ [0, 1] (a programming error upstream).
    void add(const motion::Control& u, const motion::InverseResult& inv, double p_forward);

    /// Adds a sample as it is (e.g. one kept from an earlier window).
    void add(const TransitionSample& s) { samples_.push_back(s); }
    /// The sample of the move x → x' under control u and `model` (p_forward = 1
    /// until reweight()).
    static TransitionSample transition(const motion::Control& u, const motion::Pose2& x,
                                       const motion::Pose2& xn, motion::MotionModel model);

    /// Adds one odometry-model transition with true increment d = x' ⊖ x.
    void addOdometry(const motion::Control& u, const motion::Increment& d);

    /// Adds the transitions of one trajectory: controls[t] moves poses[t] to
    /// poses[t+1] (so poses.size() == controls.size() + 1), steps t ≥ first_step
    /// only (e.g. to skip a burn-in). Branch posteriors are computed under `p`.
    void addTrajectory(const std::vector<motion::Pose2>& poses,
                       const std::vector<motion::Control>& controls, const motion::MotionParams& p,
                       size_t first_step = 0);

    /// Recomputes every p_forward under new parameters (the inverse does not
    /// depend on θ, so an EM loop on fixed trajectories only needs this).
    void reweight(const motion::MotionParams& p);

    size_t size() const { return samples_.size(); }
    bool empty() const { return samples_.empty(); }
    void clear() { samples_.clear(); }
    void reserve(size_t n) { samples_.reserve(n); }
    const std::vector<TransitionSample>& samples() const { return samples_; }
    const TransitionSample& operator[](size_t i) const { return samples_[i]; }

    /// Branch-weighted moments of channel c for sample i.
    ChannelMoments moments(motion::Channel c, size_t i) const;

    /// Mean commanded (v̄, w̄) over all samples (the default operating point);
    /// odometry model: (mean d, mean |Δφ|) in v, w.
    motion::Control meanControl() const;

    /// Mean expected forward-branch probability (diagnostic: 1 − fraction of
    /// the posterior mass on backward moves).
    double meanForwardProbability() const;

   private:
    std::vector<TransitionSample> samples_;
};

/// Raw deviation of channel c for velocities `vel` under control u (no bias);
/// odometry model: the true increment in `vel` minus the odometry's.
inline double deviation(motion::Channel c, const motion::Velocities& vel, const motion::Control& u,
                        motion::MotionModel model = motion::MotionModel::Velocity)
{
    if (model == motion::MotionModel::Odometry)
    {
        switch (c)
        {
            case motion::Channel::V: return vel.V - u.odo_x;
            case motion::Channel::W: return vel.W - u.odo_y;
            case motion::Channel::G: return motion::wrapToPi(vel.G - u.odo_yaw);
        }
        return 0.0;
    }
    switch (c)
    {
        case motion::Channel::V: return vel.V - u.v;
        case motion::Channel::W: return vel.W - u.w;
        case motion::Channel::G: return vel.G;
    }
    return 0.0;
}

}  // namespace amm::em
