// A velocity command (v, w) held for Δt, as an MRPT action in rawlogs.
//
// Keeps MRPT's `C` prefix so it sits beside CActionRobotMovement2D in rawlogs.
// Serialization versions:
//   1 — timestamp, v [m/s], w [rad/s], dt [s]  (first released format)
#pragma once

#include <mrpt/obs/CAction.h>

namespace amm
{
class CActionVelocity : public mrpt::obs::CAction
{
    DEFINE_SERIALIZABLE(CActionVelocity, amm)

   public:
    CActionVelocity() = default;
    CActionVelocity(double v_mps, double w_radps, double dt_s) : v(v_mps), w(w_radps), dt(dt_s) {}

    double v = 0;   ///< commanded translational velocity [m/s]
    double w = 0;   ///< commanded rotational velocity [rad/s]
    double dt = 1;  ///< duration the command is held [s]

    void getDescriptionAsText(std::ostream& o) const override;
};

}  // namespace amm
