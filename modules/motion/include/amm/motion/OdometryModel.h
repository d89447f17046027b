// Odometry motion model with learnable noise: the odometry counterpart of the
// velocity model (VelocityModel.h), the model MRPT's mmGaussian is an instance of.
//
// Glossary
//   x = (x, y, θ)        pose [m, m, rad]
//   δ = (Δx, Δy, Δφ)     odometry increment in the robot frame of x (Control::odo_*)
//   δ' = (X, Y, P)       true increment in the robot frame:  x' = x ⊕ δ'
//   d = |(Δx, Δy)|       odometry translation;  r = Δφ  its rotation
//   s_c                  variance of channel c ∈ {X, Y, P}: s_c = a_ct·d² + a_cr·r² + a_c1
//                        (MotionParams, stored at the indices of V, W, Γ)
//
// Forward:  δ' = δ + b + ε,  ε_c ~ N(0, s_c) independent;  x' = x ⊕ δ'
//           (x' = x + R(θ)·(X, Y),  θ' = θ + P).
// Inverse:  exact and unique: δ' = x' ⊖ x = (R(θ)ᵀ(x' − x), wrap(θ' − θ)).
// Density:  p(x' | x, δ) = Π_c N(δ'_c − δ_c − b_c; s_c), because the map
//           δ' → x' is a rotation plus a translation, |det ∂δ'/∂x'| = 1.
// The heading error is wrapped to (−π, π]: exact up to the wrapped tails of
// N(0, s_P), which are below e^−50 for any s_P ≤ (0.44 rad)².
#pragma once

#include <cmath>

#include "amm/motion/MotionParams.h"
#include "amm/motion/VelocityModel.h"

namespace amm::motion
{
/// True increment (X, Y, P) in the robot frame.
struct Increment
{
    double x = 0, y = 0, yaw = 0;
};

class OdometryModel
{
   public:
    /// The control of an odometry increment (robot frame, as MRPT's
    /// CActionRobotMovement2D::rawOdometryIncrementReading).
    static Control control(double dx, double dy, double dyaw, double dt = 1.0)
    {
        Control u;
        u.dt = dt;
        u.odo_x = dx;
        u.odo_y = dy;
        u.odo_yaw = dyaw;
        return u;
    }
    /// Regressor values (d, |Δφ|) of the variances: s_c = p.variance(c, d, |Δφ|).
    static double translation(const Control& u) { return std::hypot(u.odo_x, u.odo_y); }
    static double rotation(const Control& u) { return std::abs(u.odo_yaw); }

    /// x ⊕ δ'.
    static Pose2 compose(const Pose2& x, double cos_yaw, double sin_yaw, const Increment& d)
    {
        return {x.x + cos_yaw * d.x - sin_yaw * d.y, x.y + sin_yaw * d.x + cos_yaw * d.y,
                wrapToPiInline(x.yaw + d.yaw)};
    }
    static Pose2 compose(const Pose2& x, const Increment& d)
    {
        return compose(x, std::cos(x.yaw), std::sin(x.yaw), d);
    }
    /// The exact inverse x' ⊖ x.
    static Increment inverse(const Pose2& x, const Pose2& xn)
    {
        const double c = std::cos(x.yaw), s = std::sin(x.yaw);
        const double dx = xn.x - x.x, dy = xn.y - x.y;
        return {c * dx + s * dy, -s * dx + c * dy, wrapToPi(xn.yaw - x.yaw)};
    }

    /// Draws δ' ~ p(δ' | δ).
    static Increment sampleIncrement(const Control& u, const MotionParams& p,
                                     mrpt::random::CRandomGenerator& rng);
    /// Draws x' ~ p(x' | x, δ).
    static Pose2 sample(const Pose2& x, const Control& u, const MotionParams& p,
                        mrpt::random::CRandomGenerator& rng);

    /// Errors δ' − δ − b of the three channels (heading wrapped).
    static Increment errors(const Increment& d, const Control& u, const MotionParams& p)
    {
        return {d.x - u.odo_x - p.b[0], d.y - u.odo_y - p.b[1], wrapToPi(d.yaw - u.odo_yaw - p.b[2])};
    }
    /// log p(x' | x, δ).
    static double logDensity(const Pose2& x, const Pose2& xn, const Control& u, const MotionParams& p);
};

/// log p(x' | x, δ) for one fixed (δ, θ), prepared for many evaluations
/// (backward smoothing); same value as OdometryModel::logDensity.
class OdometryDensity
{
   public:
    OdometryDensity(const Control& u, const MotionParams& p);
    /// With cos θ, sin θ of x given.
    double operator()(const Pose2& x, double cos_yaw, double sin_yaw, const Pose2& xn) const
    {
        const double dx = xn.x - x.x, dy = xn.y - x.y;
        const double eX = cos_yaw * dx + sin_yaw * dy - mX_;
        const double eY = -sin_yaw * dx + cos_yaw * dy - mY_;
        const double eP = wrapToPiInline(wrapToPiInline(xn.yaw - x.yaw) - mP_);
        return log_const_ - kX_ * eX * eX - kY_ * eY * eY - kP_ * eP * eP;
    }
    double operator()(const Pose2& x, const Pose2& xn) const
    {
        return (*this)(x, std::cos(x.yaw), std::sin(x.yaw), xn);
    }

   private:
    double mX_, mY_, mP_, kX_, kY_, kP_, log_const_;
};

}  // namespace amm::motion
