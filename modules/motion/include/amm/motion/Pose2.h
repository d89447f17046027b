// Planar poses, one at a time and as the structure of arrays that the
// particle filter moves in batches.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "amm/core/Math.h"

namespace amm::motion
{
struct Pose2
{
    double x = 0, y = 0, yaw = 0;  ///< [m, m, rad]
};

/// Wraps an angle to (−π, π].
inline double wrapToPi(double a)
{
    if (a > -kPi && a <= kPi) return a;
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a <= 0) a += 2.0 * kPi;
    return a - kPi;
}

/// x ⊕ (dx, dy, dyaw): the increment given in the frame of x, with cos/sin of x's yaw.
inline Pose2 compose(const Pose2& x, double cos_yaw, double sin_yaw, double dx, double dy, double dyaw)
{
    return {x.x + cos_yaw * dx - sin_yaw * dy, x.y + sin_yaw * dx + cos_yaw * dy, wrapToPi(x.yaw + dyaw)};
}

/// x' ⊖ x: the pose x' in the frame of x.
inline Pose2 between(const Pose2& x, const Pose2& xn)
{
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    const double dx = xn.x - x.x, dy = xn.y - x.y;
    return {c * dx + s * dy, -s * dx + c * dy, wrapToPi(xn.yaw - x.yaw)};
}

/// Poses as a structure of arrays, with cos and sin of each yaw kept beside it
/// (set() maintains them; whoever writes yaw directly calls updateTrig()).
struct PoseArray
{
    std::vector<double> x, y, yaw, cos_yaw, sin_yaw;

    size_t size() const { return x.size(); }
    void resize(size_t n)
    {
        x.resize(n);
        y.resize(n);
        yaw.resize(n);
        cos_yaw.resize(n);
        sin_yaw.resize(n);
    }
    Pose2 pose(size_t i) const { return {x[i], y[i], yaw[i]}; }
    void set(size_t i, const Pose2& p)
    {
        x[i] = p.x;
        y[i] = p.y;
        yaw[i] = p.yaw;
        cos_yaw[i] = std::cos(p.yaw);
        sin_yaw[i] = std::sin(p.yaw);
    }
    void updateTrig()
    {
        for (size_t i = 0; i < size(); ++i)
        {
            cos_yaw[i] = std::cos(yaw[i]);
            sin_yaw[i] = std::sin(yaw[i]);
        }
    }
    /// out[i] = this[a[i]].
    template <class Index>
    void gather(const std::vector<Index>& a, PoseArray& out) const
    {
        out.resize(a.size());
        gather(a, out, 0, a.size());
    }
    /// out[i] = this[a[i]] for i in [begin, end) only (out already sized;
    /// disjoint ranges may run at once).
    template <class Index>
    void gather(const std::vector<Index>& a, PoseArray& out, size_t begin, size_t end) const
    {
        for (size_t i = begin; i < end; ++i)
        {
            const size_t j = a[i];
            out.x[i] = x[j];
            out.y[i] = y[j];
            out.yaw[i] = yaw[j];
            out.cos_yaw[i] = cos_yaw[j];
            out.sin_yaw[i] = sin_yaw[j];
        }
    }
};

}  // namespace amm::motion
