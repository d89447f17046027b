// The backward smoother's kernel for a planar motion model: log p(x' | x_t^i, u)
// over the particles of one step, with the density prepared once for (u, θ)
// and the particles' cos/sin of yaw taken from the particle set.
#pragma once

#include <cstddef>

#include "amm/motion/Pose2.h"

namespace amm::motion
{
template <class Density>
class PlanarKernel
{
   public:
    template <class Control, class Noise>
    PlanarKernel(const PoseArray& ps, const Control& u, const Noise& n) : ps_(&ps), f_(u, n)
    {
    }
    /// log p(xn | x_t^i, u).
    double operator()(size_t i, const Pose2& xn) const { return f_(ps_->pose(i), ps_->cos_yaw[i], ps_->sin_yaw[i], xn); }

   private:
    const PoseArray* ps_;
    Density f_;
};

}  // namespace amm::motion
