// M-step of the EM calibration: maximum-likelihood noise coefficients (and
// optionally biases) given the smoothed trajectories' transition samples
// (docs/em.md#the-m-step and docs/em.md#identifiability; thesis eq. 3.38 corrected).
//
// Glossary
//   c             a channel of the motion model that is learned (NoiseTable::learn)
//   a_c, b_c      coefficients (a_cv, a_cw, a_c1) and bias of channel c
//   L_c(a, b)     expected complete-data log-likelihood (ChannelLikelihood.h):
//                 −½ Σ_j Σ_t [log 2π + log s_t(a) + E[e_jt²](b)/s_t(a)], s_t = r_tᵀa
//                 (written once for any three-channel motion model: MStepData.h)
//   η             log a, the optimisation coordinates, with bound η ≥ log a_min
//   μ             log max(a_prev, a_min): centre of the prior
//   λ             prior_weight: precision of the Gaussian prior on each η_k
//
// Per channel, maximise  F(η, b) = L_c(e^η, b) − ½ λ ‖η − μ‖²  subject to η ≥ log a_min,
// jointly in (η, b) when learning the bias (exact joint optimum, not alternation),
// by projected Newton (Bertsekas 1982): coordinates at the bound whose gradient
// points outward are held there; on the free ones the Hessian's eigenvalues are
// clamped to ≤ −δ (negative definite), the step is capped at |Δη| ≤ 5 and an
// Armijo backtracking line search on the projected path ensures ascent.
//
// Why η = log a with a bound, not log(a − a_min): the prior is then exactly the
// requested Gaussian in log a; a coefficient the data drive to zero reaches
// a_min in one projected step instead of crawling down log(a − a_min) by one unit
// per Newton step; and log a_min is finite, so the bound is exact.
//
// Why λ = 1 by default: the data's information about log s of a channel is n/2
// (600 for 3 trajectories × 400 steps), the prior's is λ — about two
// pseudo-samples. It shifts determined quantities by ~λ/(n/2)·|Δη| (< 0.5 %
// for n = 1200, far below the Monte Carlo spread √(2/n) ≈ 4 %), yet makes the
// problem strictly concave along the directions the data cannot see (constant
// controls), where it keeps the previous estimate's proportions: the optimum
// then satisfies (η_k − μ_k) ∝ a_k r_k.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "amm/em/Identifiability.h"
#include "amm/em/MStepData.h"
#include "amm/motion/NoiseTable.h"

namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::em
{
/// Options of the M-step, INI section [em_mstep].
struct MStepOptions
{
    static constexpr const char* kSection = "em_mstep";
    /// Lower bound of every variance coefficient a_ck (> 0; keeps s_t > 0).
    double a_min = 1e-6;
    /// Precision λ of the Gaussian prior on log a_ck centred on the previous
    /// estimate (≥ 0; see the header comment for the default). 0 = pure ML.
    double prior_weight = 1.0;
    /// Newton iterations per channel (≥ 1).
    int max_iterations = 50;
    /// Stop when the Newton decrement ½ gᵀ(−H)⁻¹g ≤ tolerance·n (n samples). The
    /// error left in η is ≈ √(2·tolerance) along directions the data determine
    /// (curvature ≈ n/2) and √(2·tolerance·n/λ) along those only the prior sees;
    /// 1e-20 puts both near 1e-9, which Newton reaches in a step or two more.
    double tolerance = 1e-20;
    /// A coefficient is "determined by the data" when its standard error is
    /// below this fraction of its value (0.3: ≥ 3.3 standard errors from zero).
    double determined_rel_se = 0.3;
    /// Observed information (standard errors): the covariance of the
    /// trajectories' scores keeps pairs of steps at most this far apart
    /// (ChannelLikelihood.h, banded covariance). kAutoBand (INI "auto", the
    /// default) chooses it from the scores; otherwise ≥ 0, large = unbanded.
    static constexpr int kAutoBand = -1;
    int information_band_steps = kAutoBand;

    /// Reads [section] and validates it.
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Throws InputError "<where>: [em_mstep] key = value: must be …".
    void validate(const std::string& where = "MStepOptions", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;
};

/// Result of one channel's maximisation.
struct ChannelReport
{
    int channel = 0;
    bool learned = false;       ///< false: parameters copied from the previous estimate
    bool bias_learned = false;
    bool converged = false;     ///< decrement ≤ tolerance within max_iterations
    int iterations = 0;         ///< Newton iterations taken
    double log_likelihood = 0;  ///< L_c at the optimum (data only)
    double objective = 0;       ///< L_c − prior at the optimum
    double decrement = 0;       ///< last Newton decrement ½ gᵀ(−H)⁻¹g
    std::array<double, 3> a{};
    double b = 0;
    Identifiability identifiability;
};

struct MStepResult
{
    motion::NoiseTable params;  ///< new estimate (learn flags copied from the previous)
    motion::NoiseNames names{"?", {{"?", "?", "?"}}, {{"?", "?", "?"}}, {{"?", "?"}}};
    std::array<ChannelReport, motion::kChannels> channels;
    double seconds = 0;  ///< wall time of the whole M-step
    bool converged() const;
    /// Sum of the learned channels' objectives.
    double objective() const;
    /// Human-readable report of all learned channels.
    std::string summary() const;
    /// The new estimate as the model's own noise type.
    template <class Noise>
    Noise as(const Noise& previous) const
    {
        Noise n = previous;
        static_cast<motion::NoiseTable&>(n) = params;
        return n;
    }
};

/// Standard errors of a NoiseTable from the observed information of the
/// trajectories it was smoothed with (MStep::observedUncertainty).
struct Uncertainty
{
    /// One report per learned channel, at θ itself (no M-step is run).
    std::array<std::optional<Identifiability>, motion::kChannels> channels;
    /// The same from the complete-data information per trajectory (−∂²L/J),
    /// which ignores what the smoothing leaves uncertain: a lower bound.
    std::array<std::optional<Identifiability>, motion::kChannels> complete_data;
    size_t trajectories = 0;  ///< smoothed trajectories the information comes from
    /// "observed (Louis)" or, with fewer than 2 trajectories, "complete-data".
    std::string method;
    /// Per channel, the band of the score covariance used (steps).
    std::array<size_t, motion::kChannels> band_steps{};
    /// The standard errors laid out as a NoiseTable (a and b of each channel;
    /// NaN for channels not learned, ∞ where not determined), so that they are
    /// looked up by name like the parameters (motion::parameter).
    motion::NoiseTable stdErrors() const;
};

class MStep
{
   public:
    explicit MStep(const MStepOptions& opt = {});
    const MStepOptions& options() const { return opt_; }

    /// New parameters from the transition statistics, warm-started at and
    /// regularised toward `previous`; channels with previous.learn[c] false are
    /// copied. The operating point of the report is `op` if given, otherwise
    /// the mean regressor. Throws std::invalid_argument if `in` is empty.
    MStepResult run(const MStepInput& in, const motion::NoiseTable& previous, const motion::NoiseNames& names,
                    std::optional<motion::Regressor> op = std::nullopt) const;

    /// The same from model-typed data (branch posteriors under `previous`).
    template <class Motion>
    MStepResult run(const MStepData<Motion>& data, const typename Motion::Noise& previous,
                    std::optional<motion::Regressor> op = std::nullopt) const
    {
        return run(data.input(previous), previous, previous.names(), op);
    }

    /// One channel (exposed for tests and for EM loops that learn one channel).
    /// Its report's information is the complete-data one per data set: −∂²L
    /// divided by the number of `trajectories` the rows come from.
    ChannelReport runChannel(const ChannelRows& rows, int c, const motion::NoiseTable& previous, bool learn_bias,
                             const motion::Regressor& op, const motion::NoiseNames& names,
                             size_t trajectories = 1) const;

    /// Standard errors of θ itself from the observed information (Louis'
    /// identity, ChannelLikelihood::louisInformation) of the trajectories in
    /// `in`, which must have been smoothed under θ (branch posteriors too).
    /// With fewer than 2 trajectories the complete-data information is used and
    /// `method` says so. The operating point is `op` or the mean regressor.
    Uncertainty observedUncertainty(const MStepInput& in, const motion::NoiseTable& theta,
                                    const motion::NoiseNames& names,
                                    std::optional<motion::Regressor> op = std::nullopt) const;

   private:
    MStepOptions opt_;
};

}  // namespace amm::em
