// Sufficient statistics of the E-step for the M-step
// (docs/motion-models.md#the-inverse-and-its-two-branches, docs/em.md#the-m-step).
//
// Glossary
//   j, t          sampled (smoothed) trajectory and step; x_t → x_{t+1} under u_t
//   Transition    what the motion model keeps of a move, independent of θ
//                 (velocity: both preimages of the exact inverse; odometry: the
//                 true increment)
//   r_t           regressor (r₁², r₂², 1) of the variances at u_t
//   d_c           deviation of channel c (velocity − command, true − odometry increment)
//   m1, m2        its moments over the model's branches, weighted by their
//                 posterior under the current θ: E[d_c], E[d_c²]
//
// The M-step of channel c needs, per sample, (r_t, m1, m2): then
// E[(d − b)²] = m2 − 2·b·m1 + b². A model with two branches (velocity)
// reweights them under every new θ; the transitions themselves stay.
#pragma once

#include <array>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "amm/motion/NoiseTable.h"

namespace amm::em
{
/// One transition's statistics for one channel.
struct ChannelRow
{
    double r1sq = 0, r2sq = 0;  ///< r₁², r₂² of the control (the regressor is (r₁², r₂², 1))
    double m1 = 0, m2 = 0;      ///< E[d], E[d²]
    /// How many transitions the row stands for (its log-likelihood counts w
    /// times): 1, or the discounted count of the online memory ([em] memory).
    double w = 1;
};
using ChannelRows = std::vector<ChannelRow>;

/// What the M-step reads: per channel the rows of every transition, and the
/// mean regressor (r̄₁, r̄₂) as the default operating point of its report.
struct MStepInput
{
    std::array<ChannelRows, motion::kChannels> rows;
    motion::Regressor mean_regressor;
    /// The trajectory each row was drawn with (the same for every channel) and
    /// how many there are: the complete-data information is per trajectory, and
    /// Louis' identity needs each trajectory's score (ChannelLikelihood.h).
    std::vector<uint32_t> group;
    size_t groups = 1;
    size_t size() const { return rows[0].size(); }
    bool empty() const { return rows[0].empty(); }
};

/// The transitions of smoothed trajectories under motion model `Motion`.
template <class Motion>
class MStepData
{
   public:
    using Control = typename Motion::Control;
    using Noise = typename Motion::Noise;
    using State = typename Motion::State;
    struct Sample
    {
        Control u;
        typename Motion::Transition transition;
    };

    /// Adds the move x → x' under u. Throws std::invalid_argument if the
    /// transition is not finite (a programming error upstream).
    void add(const Control& u, const State& x, const State& xn, uint32_t trajectory = 0)
    {
        add({u, Motion::transition(x, xn, u)}, trajectory);
    }
    /// Adds one sample, drawn with trajectory `trajectory` (0 when they are not told apart).
    void add(const Sample& s, uint32_t trajectory = 0)
    {
        if (!Motion::finite(s.transition))
            throw std::invalid_argument("MStepData::add (sample " + std::to_string(samples_.size()) +
                                        "): transition not finite");
        samples_.push_back(s);
        group_.push_back(trajectory);
        groups_ = std::max<size_t>(groups_, size_t{trajectory} + 1);
    }
    /// Adds the transitions of one more trajectory: controls[t] moves poses[t] to
    /// poses[t+1] (poses.size() == controls.size() + 1), steps t ≥ first_step only.
    void addTrajectory(const std::vector<State>& poses, const std::vector<Control>& controls, size_t first_step = 0)
    {
        if (poses.size() != controls.size() + 1)
            throw std::invalid_argument("MStepData::addTrajectory: " + std::to_string(poses.size()) + " poses for " +
                                        std::to_string(controls.size()) + " controls (expected controls + 1)");
        if (first_step >= controls.size()) return;
        const auto id = static_cast<uint32_t>(groups_);
        for (size_t t = first_step; t < controls.size(); ++t) add(controls[t], poses[t], poses[t + 1], id);
    }

    size_t size() const { return samples_.size(); }
    bool empty() const { return samples_.empty(); }
    /// Number of trajectories the samples were drawn with (1 if not told apart).
    size_t trajectories() const { return std::max<size_t>(groups_, 1); }
    void clear()
    {
        samples_.clear();
        group_.clear();
        groups_ = 0;
    }
    void reserve(size_t n) { samples_.reserve(n); }
    const std::vector<Sample>& samples() const { return samples_; }
    const Sample& operator[](size_t i) const { return samples_[i]; }

    /// The M-step's input with branch posteriors under θ.
    MStepInput input(const Noise& theta) const
    {
        MStepInput in;
        for (auto& r : in.rows) r.reserve(samples_.size());
        for (const auto& s : samples_)
        {
            const motion::Regressor r = Motion::regressor(s.u);
            const auto m = Motion::moments(s.transition, s.u, theta);
            for (int c = 0; c < motion::kChannels; ++c)
                in.rows[c].push_back({r.r1 * r.r1, r.r2 * r.r2, m[c].m1, m[c].m2});
        }
        in.mean_regressor = meanRegressor();
        in.group = group_;
        in.groups = trajectories();
        return in;
    }

    /// Mean regressor values (r̄₁, r̄₂) over the samples (the default operating point).
    motion::Regressor meanRegressor() const
    {
        motion::Regressor m;
        if (samples_.empty()) return m;
        for (const auto& s : samples_)
        {
            const motion::Regressor r = Motion::regressor(s.u);
            m.r1 += r.r1;
            m.r2 += r.r2;
        }
        const double n = static_cast<double>(samples_.size());
        return {m.r1 / n, m.r2 / n};
    }

   private:
    std::vector<Sample> samples_;
    std::vector<uint32_t> group_;  ///< trajectory of each sample
    size_t groups_ = 0;            ///< 1 + the largest trajectory index
};

}  // namespace amm::em
