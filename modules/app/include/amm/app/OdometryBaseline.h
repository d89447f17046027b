// A baseline for the odometry model: particles moved by MRPT's own odometry
// sampler (CActionRobotMovement2D::fastDrawSingleSample) instead of the
// learned model, written as a motion model of the filter (sampling only; no
// density, so it cannot be smoothed or learned). Its noise is either MRPT's
// options applied to each increment (TMotionModelOptions{}: MRPT's default,
// mmGaussian, a1 = 0.01, …) or the noise each action of the rawlog was
// recorded with (what MRPT's pf-localization uses). MRPT's sampler draws
// from MRPT's global generator, seeded from the run's seed.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "amm/data/Dataset.h"
#include "amm/motion/MrptNoise.h"
#include "amm/motion/Proposal.h"

namespace amm::app
{
struct MrptOdometryControl
{
    motion::OdometryControl odometry;
    /// The rawlog's action of this step (with its recorded noise), or null.
    std::shared_ptr<const mrpt::obs::CActionRobotMovement2D> recorded;
};

struct MrptOdometryNoise
{
    motion::MrptMotionOptions options;  ///< applied to each increment unless use_recorded
    bool use_recorded = false;          ///< each step's own recorded noise instead

    /// MRPT's default odometry noise, or each action's recorded noise.
    static MrptOdometryNoise mrptDefault() { return {}; }
    static MrptOdometryNoise recordedInRawlog() { return {{}, true}; }
};

class MrptOdometryModel
{
   public:
    using Control = MrptOdometryControl;
    using Noise = MrptOdometryNoise;

    /// Moves every particle with a sample of MRPT's model (a bootstrap
    /// proposal: `q` and `logw` are left as they are, ratio[i] = 1). Throws
    /// InputError at a step without a recorded action when the noise is the
    /// recorded one. The whole set at once (not concurrent: MRPT's global generator).
    static void sample(motion::PoseArray& ps, const Control& u, const Noise& n, const motion::Proposal& q, Rng& rng,
                       double* logw, size_t begin = 0, size_t end = static_cast<size_t>(-1), double* ratio = nullptr);
    static std::array<double, motion::kChannels> proposalInflation(double, double) { return {{1.0, 1.0, 1.0}}; }
    /// Step k's control: its odometry increment and rawlog action.
    static Control controlOf(const data::Step& s, size_t k, const std::string& source);
    /// Seeds MRPT's global generator (its sampler draws from it).
    static void seed(uint64_t seed);
};

}  // namespace amm::app
