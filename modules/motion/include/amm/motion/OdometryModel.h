// Odometry motion model with learnable noise: the odometry counterpart of the
// velocity model (VelocityModel.h), the model MRPT's mmGaussian is an instance
// of (docs/motion-models.md#the-odometry-model).
//
// Glossary
//   x = (x, y, θ)        pose [m, m, rad]
//   δ = (Δx, Δy, Δφ)     odometry increment in the robot frame of x (OdometryControl)
//   δ' = (X, Y, P)       true increment in the robot frame: channels 0, 1, 2;  x' = x ⊕ δ'
//   d = |(Δx, Δy)|       odometry translation;  r = |Δφ| its rotation: the regressor (d, r)
//   s_c                  variance of channel c ∈ {X, Y, P}: s_c = a_ct·d² + a_cr·r² + a_c1
//
// Forward:  δ' = δ + b + ε,  ε_c ~ N(0, s_c) independent;  x' = x ⊕ δ'
//           (x' = x + R(θ)·(X, Y),  θ' = θ + P).
// Inverse:  exact and unique: δ' = x' ⊖ x = (R(θ)ᵀ(x' − x), wrap(θ' − θ)).
// Density:  p(x' | x, δ) = Π_c N(δ'_c − δ_c − b_c; s_c), because the map
//           δ' → x' is a rotation plus a translation, |det ∂δ'/∂x'| = 1.
// The heading error is wrapped to (−π, π]: exact up to the wrapped tails of
// N(0, s_P), which are below e^−50 for s_P ≤ (0.31 rad)² (e^−28 at 0.44 rad).
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/motion/NoiseTable.h"
#include "amm/motion/Pose2.h"
#include "amm/motion/Proposal.h"
#include "amm/motion/TransitionKernel.h"

namespace amm::motion
{
/// An odometry increment in the robot frame (MRPT's
/// CActionRobotMovement2D::rawOdometryIncrementReading) and its duration.
struct OdometryControl
{
    double dx = 0, dy = 0, dyaw = 0;  ///< [m, m, rad]
    double dt = 1;                    ///< [s], > 0 (used only for reports)
};

/// Noise of the odometry model ([motion] with model = odometry).
/// INI and output names: a_Xt a_Xr a_X1 a_Yt a_Yr a_Y1 a_Pt a_Pr a_P1 b_X b_Y b_P.
struct OdometryNoise : NoiseTable
{
    static constexpr const char* kSection = "motion";
    /// MRPT's default odometry noise (CActionRobotMovement2D mmGaussian) in
    /// variance form (OdometryModel.cpp says how); every channel is learned.
    OdometryNoise();
    static const NoiseNames& names();

    /// Reads the coefficients, biases and learn_bias of [section]; learn_gamma
    /// is refused (every channel is learned).
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    void validate(const std::string& where, const std::string& section = kSection) const;
};

/// True increment (X, Y, P) in the robot frame.
struct Increment
{
    double x = 0, y = 0, yaw = 0;
};

class OdometryModel
{
   public:
    using Control = OdometryControl;
    using Noise = OdometryNoise;
    using State = Pose2;
    using Particles = PoseArray;
    /// What the M-step keeps of a smoothed move: the true increment.
    using Transition = Increment;
    static constexpr const char* kName = "odometry";
    enum Channel : int
    {
        X = 0,
        Y = 1,
        P = 2
    };

    /// Regressor values (d, |Δφ|) of the variances.
    static Regressor regressor(const Control& u) { return {translation(u), rotation(u)}; }
    static double translation(const Control& u) { return std::hypot(u.dx, u.dy); }
    static double rotation(const Control& u) { return std::abs(u.dyaw); }

    /// x ⊕ δ'.
    static Pose2 compose(const Pose2& x, double cos_yaw, double sin_yaw, const Increment& d)
    {
        return motion::compose(x, cos_yaw, sin_yaw, d.x, d.y, d.yaw);
    }
    static Pose2 compose(const Pose2& x, const Increment& d) { return compose(x, std::cos(x.yaw), std::sin(x.yaw), d); }
    /// The exact inverse x' ⊖ x.
    static Increment inverse(const Pose2& x, const Pose2& xn)
    {
        const Pose2 d = between(x, xn);
        return {d.x, d.y, d.yaw};
    }

    /// Draws δ' ~ p(δ' | δ).
    static Increment sampleIncrement(const Control& u, const Noise& n, Rng& rng);
    /// Draws x' ~ p(x' | x, δ).
    static Pose2 sample(const Pose2& x, const Control& u, const Noise& n, Rng& rng);
    /// Moves a batch under the proposal q (Proposal.h), adding log p/q to logw
    /// (and writing p/q to ratio[i] if ratio is given). Particles [begin, end)
    /// only (end = npos: to the last); disjoint ranges may run at once.
    static void sample(PoseArray& ps, const Control& u, const Noise& n, const Proposal& q, Rng& rng, double* logw,
                       size_t begin = 0, size_t end = static_cast<size_t>(-1), double* ratio = nullptr);
    /// sample() of disjoint ranges may run on several threads at once.
    static constexpr bool kConcurrentSampling = true;
    /// The filter's proposal inflations: `main` for all of X, Y, P. Unlike Γ,
    /// the heading channel P carries much of the odometry's error, and EM can
    /// only learn a larger variance than the current one from particles that
    /// explored it.
    static std::array<double, kChannels> proposalInflation(double main, double /*aux*/) { return {{main, main, main}}; }

    /// Errors δ' − δ − b of the three channels (heading wrapped).
    static Increment errors(const Increment& d, const Control& u, const Noise& n)
    {
        return {d.x - u.dx - n.b[X], d.y - u.dy - n.b[Y], wrapToPi(d.yaw - u.dyaw - n.b[P])};
    }
    /// log p(x' | x, δ).
    static double logDensity(const Pose2& x, const Pose2& xn, const Control& u, const Noise& n);

    static Transition transition(const Pose2& x, const Pose2& xn, const Control&) { return inverse(x, xn); }
    static bool finite(const Transition& t) { return std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.yaw); }
    /// Deviations of the true increment from the odometry's (one branch: m2 = m1²).
    static std::array<ChannelMoments, kChannels> moments(const Transition& t, const Control& u, const Noise&)
    {
        const double d[kChannels] = {t.x - u.dx, t.y - u.dy, wrapToPi(t.yaw - u.dyaw)};
        return {{{d[0], d[0] * d[0]}, {d[1], d[1] * d[1]}, {d[2], d[2] * d[2]}}};
    }

    /// log p(x' | x, δ) for one fixed (δ, θ), prepared for many evaluations
    /// (backward smoothing); same value as logDensity.
    class Density
    {
       public:
        Density(const Control& u, const Noise& n);
        /// With cos θ, sin θ of x given.
        double operator()(const Pose2& x, double cos_yaw, double sin_yaw, const Pose2& xn) const
        {
            const double dx = xn.x - x.x, dy = xn.y - x.y;
            const double eX = cos_yaw * dx + sin_yaw * dy - mX_;
            const double eY = -sin_yaw * dx + cos_yaw * dy - mY_;
            const double eP = wrapToPi(wrapToPi(xn.yaw - x.yaw) - mP_);
            return log_const_ - kX_ * eX * eX - kY_ * eY * eY - kP_ * eP * eP;
        }
        double operator()(const Pose2& x, const Pose2& xn) const
        {
            return (*this)(x, std::cos(x.yaw), std::sin(x.yaw), xn);
        }

       private:
        double mX_, mY_, mP_, kX_, kY_, kP_, log_const_;
    };
    /// The smoother's kernel over one step's particles.
    using Kernel = PlanarKernel<Density>;
    static State state(const Particles& ps, size_t i) { return ps.pose(i); }
};

}  // namespace amm::motion
