// amm-calibrate's work: batch EM of the motion noise over a whole rawlog, the
// filter with the learned noise against the starting noise (and, for the
// odometry model, MRPT's own sampler with its default and recorded noise),
// and the hand-off to MRPT (learned_motion.ini with MRPT's parameterisations,
// optionally calibrated.rawlog).
#pragma once

#include <nlohmann/json.hpp>

#include "amm/app/RawlogRun.h"

namespace amm::io
{
class OutputDir;
}

namespace amm::app
{
struct CalibrateOptions
{
    /// Odometry model: also write calibrated.rawlog, the input with every
    /// CActionRobotMovement2D's noise recomputed with the fitted mmGaussian.
    bool calibrated_rawlog = false;
    /// trajectory.png (and error.png with truth) of the learned noise, em_trace.png.
    bool plots = true;
};

class Calibrate
{
   public:
    Calibrate(const RawlogRun& in, CalibrateOptions opt) : in_(in), opt_(opt) {}

    /// Runs EM and the comparison runs, stages learned_motion.ini,
    /// em_trace.csv, mstep_report.txt, steps.csv, trajectory.tum, config.ini,
    /// summary.json (and calibrated.rawlog) in `out`; returns the summary.
    /// Throws InputError for options the configuration cannot honour.
    nlohmann::json run(io::OutputDir& out) const;

   private:
    template <class Motion>
    nlohmann::json runModel(const typename Motion::Noise& initial, io::OutputDir& out) const;

    const RawlogRun& in_;
    CalibrateOptions opt_;
};

}  // namespace amm::app
