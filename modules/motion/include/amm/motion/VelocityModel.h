// Velocity motion model with a final rotation (Thrun, Probabilistic Robotics,
// table 5.3), exact arc integration, exact two-branch inverse and transition
// density (docs/motion-models.md, correcting thesis eqs. 2.1–2.3 and 3.26–3.31).
//
// Glossary
//   x = (x, y, θ)     pose [m, m, rad]
//   u = (v, w, Δt)    commanded velocities [m/s, rad/s] held for Δt [s]
//   (V, W, Γ)         actual velocities and final rotation rate: channels 0, 1, 2
//   s_c               variance of channel c: s_c = v²·a_cv + w²·a_cw + a_c1
//   b_c               bias of channel c (0 and fixed unless learn_bias)
//   (a, b)            displacement x'−x rotated into the frame of x
//   φ = W·Δt          turn along the arc; c = |(a, b)| chord; ℓ = V·Δt arc length
//
// Forward:  a = ℓ·sin φ/φ,  b = ℓ·(1−cos φ)/φ,  θ' = θ + φ + Γ·Δt   (series for small φ)
// Inverse:  the map (V, W) → (a, b) has two preimages with |φ| < 2π:
//   forward  (V > 0):  φ = 2·atan2(b, a),    ℓ =  c·(φ/2)/sin(φ/2)
//   backward (V < 0):  φ = 2·atan2(−b, −a),  ℓ = −c·(φ/2)/sin(φ/2)
// Density:  p(x'|x,u) = Σ_branches N(e_V; s_V)·N(e_W; s_W)·N(e_Γ; s_Γ)·|det J|,
//   J = ∂(V, W, Γ)/∂(x', y', θ'),  |det J| = 2·g(φ/2)/(c·Δt³),  g(α) = α/sin α.
//
// As a motion model of the filter, smoother and EM (docs/filter-and-smoothers.md#motion-models):
// Control = VelocityControl, Noise = VelocityNoise, sample() moves a batch
// under the filter's proposal, Density is log p(x'|x, u) prepared for many
// particles, transition()/moments() give the M-step its per-channel statistics.
#pragma once

#include <array>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/motion/NoiseTable.h"
#include "amm/motion/Pose2.h"
#include "amm/motion/Proposal.h"
#include "amm/motion/TransitionKernel.h"

namespace amm::motion
{
/// A velocity command held for dt.
struct VelocityControl
{
    double v = 0;   ///< commanded translational velocity [m/s]
    double w = 0;   ///< commanded rotational velocity [rad/s]
    double dt = 1;  ///< duration [s], > 0
};

/// Noise of the velocity model ([motion] with model = velocity).
/// INI and output names: a_Vv a_Vw a_V1 a_Wv a_Ww a_W1 a_Gv a_Gw a_G1 b_V b_W b_G.
struct VelocityNoise : NoiseTable
{
    static constexpr const char* kSection = "motion";
    /// The thesis's initial values (all 0.05) for V and W; Γ has only a small
    /// constant term, which keeps the 3-D transition density proper, and is
    /// not learned unless learn_gamma.
    VelocityNoise();
    static const NoiseNames& names();

    bool learnGamma() const { return learn[2]; }
    void setLearnGamma(bool on) { learn[2] = on; }

    /// Reads the coefficients, biases, learn_gamma and learn_bias of
    /// [section] (the key `model` is the caller's: MotionConfig.h).
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError naming `where` and the key for a value out of range.
    void validate(const std::string& where, const std::string& section = kSection) const;
};

/// Actual velocities (V, W, Γ) of one step.
struct Velocities
{
    double V = 0, W = 0, G = 0;
};

/// One preimage of the inverse model.
struct Branch
{
    Velocities vel;
    double log_det_jacobian = 0;  ///< log|det ∂(V,W,Γ)/∂(x',y',θ')|
};

/// Both preimages of (x, x') (forward: V ≥ 0, backward: V ≤ 0).
struct InverseResult
{
    Branch forward, backward;
};

class VelocityModel
{
   public:
    using Control = VelocityControl;
    using Noise = VelocityNoise;
    using State = Pose2;
    using Particles = PoseArray;
    /// What the M-step keeps of a smoothed move: both preimages (θ-free).
    using Transition = InverseResult;
    static constexpr const char* kName = "velocity";
    enum Channel : int
    {
        V = 0,
        W = 1,
        G = 2
    };

    static Regressor regressor(const Control& u) { return {u.v, u.w}; }

    /// Exact integration of (V, W, Γ) over dt from `x`. Continuous in W, no
    /// division by zero (series expansion for |W·dt| < 1e-4).
    static Pose2 propagate(const Pose2& x, const Velocities& vel, double dt)
    {
        return propagate(x, std::cos(x.yaw), std::sin(x.yaw), vel, dt);
    }
    /// The same with cos θ, sin θ of x given.
    static inline Pose2 propagate(const Pose2& x, double cos_yaw, double sin_yaw, const Velocities& vel, double dt);

    /// Draws (V, W, Γ) from the model at control u.
    static Velocities sampleVelocities(const Control& u, const Noise& n, Rng& rng);
    /// Draws x' ~ p(x' | x, u).
    static Pose2 sample(const Pose2& x, const Control& u, const Noise& n, Rng& rng);
    /// Moves a batch under the proposal q (Proposal.h), adding log p/q to logw
    /// (and writing p/q to ratio[i] if ratio is given). Particles [begin, end)
    /// only (end = npos: to the last); disjoint ranges may run at once.
    static void sample(PoseArray& ps, const Control& u, const Noise& n, const Proposal& q, Rng& rng, double* logw,
                       size_t begin = 0, size_t end = static_cast<size_t>(-1), double* ratio = nullptr);
    /// Particle i of ps moved by (V, W, Γ) over dt, in place. Its cos/sin of the
    /// new yaw are those of the old rotated by φ and Γ·Δt (angle addition, with
    /// sin φ and cos φ shared with the arc), not recomputed: one sincos per move.
    static inline void advance(PoseArray& ps, size_t i, const Velocities& vel, double dt);
    /// sample() of disjoint ranges may run on several threads at once.
    static constexpr bool kConcurrentSampling = true;
    /// The filter's proposal inflations per channel: `main` for V and W, `aux` for Γ.
    static std::array<double, kChannels> proposalInflation(double main, double aux) { return {{main, main, aux}}; }

    /// The controls integrated without noise from x0: poses x0..x_T.
    static std::vector<Pose2> deadReckoning(const Pose2& x0, const std::vector<Control>& us);

    /// Both preimages (V, W, Γ) of the move x → x' and their log-Jacobians.
    static InverseResult inverse(const Pose2& x, const Pose2& xn, double dt);
    /// Jacobian ∂(V, W, Γ)/∂(x', y', θ') of the forward branch (analytic).
    static std::array<std::array<double, 3>, 3> inverseJacobian(const Pose2& x, const Pose2& xn, double dt);
    /// log of one branch's density term given the noise model.
    static double branchLogDensity(const Branch& br, const Control& u, const Noise& n);
    /// log p(x' | x, u), both branches (log-sum-exp).
    static double logDensity(const Pose2& x, const Pose2& xn, const Control& u, const Noise& n);
    /// Posterior probability of the forward branch given (x, x', u, n).
    static double forwardBranchProbability(const InverseResult& inv, const Control& u, const Noise& n);

    /// The M-step's view of a move: its two preimages.
    static Transition transition(const Pose2& x, const Pose2& xn, const Control& u) { return inverse(x, xn, u.dt); }
    /// False if a transition cannot enter the M-step (a velocity not finite).
    static bool finite(const Transition& t);
    /// Branch-weighted moments of the deviations d_V = V − v, d_W = W − w,
    /// d_Γ = Γ, the branches weighted by their posterior under θ.
    static std::array<ChannelMoments, kChannels> moments(const Transition& t, const Control& u, const Noise& theta);

    /// log p(x' | x, u) for one fixed (u, θ), prepared for evaluation over many
    /// particles (backward smoothing): same value as logDensity, with the
    /// per-control constants hoisted and the inverse written with sin α = b/c,
    /// so one atan2 serves both branches (α_b = α ∓ π).
    class Density
    {
       public:
        Density(const Control& u, const Noise& n);
        double operator()(const Pose2& x, const Pose2& xn) const
        {
            return (*this)(x, std::cos(x.yaw), std::sin(x.yaw), xn);
        }
        /// With cos θ, sin θ of x given (shared across many x').
        inline double operator()(const Pose2& x, double cos_yaw, double sin_yaw, const Pose2& xn) const;

       private:
        /// One preimage: false if it carries no density (half turn); else g and the exponent.
        inline bool branch(double alpha, double c, double bsin, double sign, double dtheta, double& g,
                           double& quad) const;
        double inv_dt_, mV_, mW_, mG_, kV_, kW_, kG_, log_const_;
    };
    /// The smoother's kernel over one step's particles.
    using Kernel = PlanarKernel<Density>;
    static State state(const Particles& ps, size_t i) { return ps.pose(i); }
};

inline Pose2 VelocityModel::propagate(const Pose2& x, double c0, double s0, const Velocities& vel, double dt)
{
    constexpr double kSmallTurn = 1e-4;  // |φ| below which the series is used
    const double phi = vel.W * dt, ell = vel.V * dt;
    double s1, s2;  // sin φ / φ and (1 − cos φ) / φ
    if (std::abs(phi) < kSmallTurn)
    {
        const double p2 = phi * phi;
        s1 = 1.0 - p2 / 6.0;
        s2 = phi * (0.5 - p2 / 24.0);
    }
    else
    {
        s1 = std::sin(phi) / phi;
        s2 = (1.0 - std::cos(phi)) / phi;
    }
    const double a = ell * s1, b = ell * s2;
    return {x.x + a * c0 - b * s0, x.y + a * s0 + b * c0, wrapToPi(x.yaw + phi + vel.G * dt)};
}

namespace detail
{
/// sin and cos of a small angle (|x| <= 0.1) by their Taylor series to x⁹ and
/// x¹⁰ (Horner, multiplications only): the first omitted terms are below 3e-18
/// relative (x¹¹/11!, x¹²/12!).
inline void smallSinCos(double x, double& s, double& c)
{
    const double x2 = x * x;
    s = x * (1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880)))));
    c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800)))));
}
}  // namespace detail

inline void VelocityModel::advance(PoseArray& ps, size_t i, const Velocities& vel, double dt)
{
    constexpr double kSmallTurn = 1e-4;  // |φ| below which the series is used (as propagate())
    const double c0 = ps.cos_yaw[i], s0 = ps.sin_yaw[i];
    const double phi = vel.W * dt, ell = vel.V * dt, gamma = vel.G * dt;
    double s1, s2, sp, cp;  // sin φ / φ, (1 − cos φ) / φ, sin φ, cos φ
    if (std::abs(phi) < kSmallTurn)
    {
        const double p2 = phi * phi;
        s1 = 1.0 - p2 / 6.0;
        s2 = phi * (0.5 - p2 / 24.0);
        detail::smallSinCos(phi, sp, cp);
    }
    else
    {
        sp = std::sin(phi);
        cp = std::cos(phi);
        const double inv_phi = 1.0 / phi;
        s1 = sp * inv_phi;
        s2 = (1.0 - cp) * inv_phi;
    }
    const double a = ell * s1, b = ell * s2;
    ps.x[i] += a * c0 - b * s0;
    ps.y[i] += a * s0 + b * c0;
    ps.yaw[i] = wrapToPi(ps.yaw[i] + phi + gamma);
    double sg, cg;  // Γ·Δt is the final rotation: small unless its noise is large
    if (std::abs(gamma) <= 0.1)
        detail::smallSinCos(gamma, sg, cg);
    else
    {
        sg = std::sin(gamma);
        cg = std::cos(gamma);
    }
    const double cpsi = cp * cg - sp * sg, spsi = sp * cg + cp * sg;  // ψ = φ + Γ·Δt
    ps.cos_yaw[i] = c0 * cpsi - s0 * spsi;
    ps.sin_yaw[i] = s0 * cpsi + c0 * spsi;
}

inline bool VelocityModel::Density::branch(double alpha, double c, double bsin, double sign, double dtheta,
                                           double& g, double& quad) const
{
    // g = α / sin α with sin α = bsin / c (series for small α); quad = the
    // Gaussian exponent. log|det J| = log(2g/c) − 3 log Δt is added by the caller.
    if (std::abs(alpha) < 1e-4)
        g = 1.0 + alpha * alpha / 6.0;
    else
    {
        if (std::abs(bsin) <= 1e-12 * c) return false;  // half turn, or c = 0 (0/0): zero density
        g = alpha * c / bsin;
    }
    const double eV = sign * c * g * inv_dt_ - mV_;
    const double eW = 2.0 * alpha * inv_dt_ - mW_;
    const double eG = wrapToPi(dtheta - 2.0 * alpha) * inv_dt_ - mG_;
    quad = kV_ * eV * eV + kW_ * eW * eW + kG_ * eG * eG;
    return true;
}

inline double VelocityModel::Density::operator()(const Pose2& x, double c0, double s0, const Pose2& xn) const
{
    const double dx = xn.x - x.x, dy = xn.y - x.y;
    const double a = c0 * dx + s0 * dy, b = -s0 * dx + c0 * dy;
    const double c = std::sqrt(a * a + b * b);
    const double alpha = std::atan2(b, a);
    const double dtheta = xn.yaw - x.yaw;
    const double logc = std::log(2.0 / std::max(c, 1e-12));  // log(2/c), shared by both branches
    double gf, qf, gb, qb;
    const bool hf = branch(alpha, c, b, +1.0, dtheta, gf, qf);
    const bool hb = branch(alpha > 0 ? alpha - kPi : alpha + kPi, c, -b, -1.0, dtheta, gb, qb);
    if (!hf && !hb) return kNegInf;
    if (!hb) return log_const_ + logc + std::log(gf) - qf;
    if (!hf) return log_const_ + logc + std::log(gb) - qb;
    // Usually one branch is negligible: log(g_b/g_f) <= g_b/g_f − 1 bounds its
    // term without a logarithm; below e^−40 of the other it cannot change the sum.
    if (qb - qf > 40.0 + (gb / gf - 1.0)) return log_const_ + logc + std::log(gf) - qf;
    if (qf - qb > 40.0 + (gf / gb - 1.0)) return log_const_ + logc + std::log(gb) - qb;
    const double lf = std::log(gf) - qf, lb = std::log(gb) - qb;
    return log_const_ + logc + logAddExp(lf, lb);
}

}  // namespace amm::motion
