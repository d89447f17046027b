// The odometry model's noise in MRPT's own parameterisations
// (CActionRobotMovement2D::TMotionModelOptions), so that what EM learns can be
// pasted into MRPT configurations, and MRPT's defaults can be run as baselines.
//
// Glossary (per odometry increment δ = (Δx, Δy, Δφ), d = |(Δx, Δy)|)
//   mmGaussian  σ_xy = minStdXY + a1·d + a2·|Δφ|,  σ_φ = minStdPHI + a3·d + a4·|Δφ|,
//               covariance diag(σ_xy², σ_xy², σ_φ²) of the increment
//               (CActionRobotMovement2D::computeFromOdometry_modelGaussian)
//   mmThrun     rot1 = atan2(Δy, Δx), trans = d, rot2 = wrap(Δφ − rot1);
//               σ_rot_k = alfa1·|rot_k| + alfa2·trans,
//               σ_trans = alfa3·trans + alfa4·(|rot1| + |rot2|),
//               plus additional_std_XY on x and y and additional_std_phi on φ
//               (drawSingleSample_modelThrun; Thrun et al. 2005, table 5.6)
//   ours        variances s_c = a_ct·d² + a_cr·Δφ² + a_c1, c ∈ {X, Y, P} (OdometryModel.h)
//
// MRPT's forms are linear in standard deviations, ours in variances, so the
// conversion is a fit: the six MRPT parameters that best reproduce our
// per-axis standard deviations over the increments of a dataset, in log
// space (a relative error; Levenberg–Marquardt on log-parameters, so they
// stay ≥ 0). The fit's relative error is reported with it.
#pragma once

#include <mrpt/obs/CActionRobotMovement2D.h>

#include <string>
#include <vector>

#include "amm/motion/OdometryModel.h"

namespace amm::config
{
class IniWriter;
}

namespace amm::motion
{
using MrptMotionOptions = mrpt::obs::CActionRobotMovement2D::TMotionModelOptions;

/// Per-axis standard deviations (robot frame x, y, φ) of one increment.
struct AxisStd
{
    double x = 0, y = 0, yaw = 0;
};
/// Our model at increment u.
AxisStd axisStd(const OdometryNoise& p, const OdometryControl& u);
/// MRPT's model `o` at increment u (linearised for mmThrun).
AxisStd axisStd(const MrptMotionOptions& o, const OdometryControl& u);

struct MrptFit
{
    MrptMotionOptions options;  ///< the fitted model (modelSelection set)
    /// Over the increments: RMS and maximum of |σ_MRPT/σ_ours − 1| over all axes.
    double rms_rel_error = 0, max_rel_error = 0;
    size_t increments = 0;
};

/// Fits MRPT's `model` (mmGaussian or mmThrun) to `p` over the increments `us`
/// (a few hundred are plenty). Throws std::invalid_argument if `us` is empty.
MrptFit fitMrpt(const OdometryNoise& p, const std::vector<OdometryControl>& us,
                mrpt::obs::CActionRobotMovement2D::TDrawSampleMotionModel model);

/// The same with only minStdXY and minStdPHI free and a1…a4 at MRPT's defaults:
/// what pf-localization's [DummyOdometryParams] can express.
MrptFit fitMrptDummyOdometry(const OdometryNoise& p, const std::vector<OdometryControl>& us);

/// Writes the fitted options as INI sections: `[section]` with MRPT's field
/// names (angles in radians, as in TMotionModelOptions), comment lines first.
std::string mrptFitIni(const MrptFit& fit, const std::string& section);

}  // namespace amm::motion
