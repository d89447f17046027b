#include "amm/em/MStep.h"

#include <limits>
#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "amm/em/ChannelLikelihood.h"
#include "amm/config/IniReader.h"

namespace amm::em
{
namespace
{
constexpr double kMaxLogStep = 5.0;   // cap on |Δη| per Newton step (factor e⁵)
constexpr double kArmijo = 1e-4;      // sufficient-increase constant
constexpr int kMaxBacktracks = 60;
constexpr double kBoundMargin = 1e-12;  // η within this of the bound counts as on it

/// Objective with prior, in (η, b); derivatives when `derivs`.
struct Objective
{
    const ChannelLikelihood& L;
    Eigen::Vector3d mu;
    double lambda;
    bool learn_bias;
    double b_fixed;

    ChannelLikelihood::Eval eval(const Eigen::Vector3d& eta, double b) const
    {
        ChannelLikelihood::Eval ev = L.evaluateLog(eta, learn_bias ? b : b_fixed);
        const Eigen::Vector3d d = eta - mu;
        ev.value -= 0.5 * lambda * d.squaredNorm();
        ev.grad.head<3>() -= lambda * d;
        ev.hess.topLeftCorner<3, 3>() -= lambda * Eigen::Matrix3d::Identity();
        return ev;
    }
    double value(const Eigen::Vector3d& eta, double b) const
    {
        const double Lv = L.value(eta.array().exp().matrix(), learn_bias ? b : b_fixed);
        return Lv - 0.5 * lambda * (eta - mu).squaredNorm();
    }
};

/// State of one projected-Newton run.
struct NewtonRun
{
    Eigen::Vector3d eta;
    double b;
    ChannelLikelihood::Eval ev;
    int iterations = 0;
    bool converged = false;
    double decrement = 0;
};

/// The projected Newton direction d on the free set (coordinates not held at
/// the bound by an outward gradient) with the Hessian's eigenvalues clamped
/// to ≤ −δ; returns the Newton decrement ½ gᵀ(−H')⁻¹g.
double newtonDirection(const ChannelLikelihood::Eval& ev, const Eigen::Vector3d& eta, int dim, double eta_lo,
                       Eigen::Vector4d& d)
{
    std::vector<int> free;
    for (int k = 0; k < dim; ++k)
        if (k == 3 || !(eta(k) <= eta_lo + kBoundMargin && ev.grad(k) < 0)) free.push_back(k);
    const int m = static_cast<int>(free.size());
    d.setZero();
    if (m == 0) return 0.0;
    Eigen::MatrixXd H(m, m);
    Eigen::VectorXd g(m);
    for (int i = 0; i < m; ++i)
    {
        g(i) = ev.grad(free[i]);
        for (int j = 0; j < m; ++j) H(i, j) = ev.hess(free[i], free[j]);
    }
    // Negative-definite model: eigenvalues λ → −max(|λ|, δ).
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
    const Eigen::VectorXd lam = es.eigenvalues();
    const double delta = 1e-10 * std::max(lam.cwiseAbs().maxCoeff(), 1e-300);
    Eigen::VectorXd inv(m);
    for (int i = 0; i < m; ++i) inv(i) = 1.0 / std::max(std::abs(lam(i)), delta);
    const Eigen::MatrixXd& U = es.eigenvectors();
    const Eigen::VectorXd df = U * inv.asDiagonal() * (U.transpose() * g);  // = (−H')⁻¹ g
    for (int i = 0; i < m; ++i) d(free[i]) = df(i);
    return 0.5 * g.dot(df);
}

/// Armijo backtracking along the projected path η + α·d (clamped at the
/// bound); on success moves (η, b) and returns true.
bool lineSearch(const Objective& obj, const ChannelLikelihood::Eval& ev, const Eigen::Vector4d& d, double eta_lo,
                Eigen::Vector3d& eta, double& b)
{
    double alpha = 1.0;
    for (int bt = 0; bt < kMaxBacktracks; ++bt, alpha *= 0.5)
    {
        const Eigen::Vector3d eta_new = (eta + alpha * d.head<3>()).cwiseMax(eta_lo);
        const double b_new = obj.learn_bias ? b + alpha * d(3) : b;
        const double f_new = obj.value(eta_new, b_new);
        Eigen::Vector4d dx;
        dx << eta_new - eta, b_new - b;
        // Armijo, with slack for rounding of F near the optimum (else the last,
        // quadratically convergent steps would be refused for noise).
        const double slack = 1e-14 * (1.0 + std::abs(ev.value));
        if (std::isfinite(f_new) && f_new >= ev.value + kArmijo * ev.grad.dot(dx) - slack)
        {
            eta = eta_new;
            b = b_new;
            return true;
        }
    }
    return false;
}

/// Projected Newton from (η₀, b₀) until the decrement is ≤ tolerance·n.
NewtonRun projectedNewton(const Objective& obj, const Eigen::Vector3d& eta0, double b0, double eta_lo, double n,
                          const MStepOptions& opt, const std::string& channel)
{
    NewtonRun run{eta0, b0, obj.eval(eta0, b0)};
    if (!std::isfinite(run.ev.value))
        throw std::runtime_error("MStep: channel " + channel + ": log-likelihood not finite at the start");
    const int dim = obj.learn_bias ? 4 : 3;
    for (int it = 0; it < opt.max_iterations; ++it)
    {
        Eigen::Vector4d d;
        run.decrement = newtonDirection(run.ev, run.eta, dim, eta_lo, d);
        if (run.decrement <= opt.tolerance * n)
        {
            run.converged = true;
            break;
        }
        const double step_max = d.head<3>().cwiseAbs().maxCoeff();
        if (step_max > kMaxLogStep) d *= kMaxLogStep / step_max;
        run.iterations = it + 1;
        if (!lineSearch(obj, run.ev, d, eta_lo, run.eta, run.b)) break;  // no ascent at machine precision
        run.ev = obj.eval(run.eta, run.b);
    }
    return run;
}

/// A coefficient at (or near) the floor is sticky in η = log a: its gradient
/// there is a·∂L/∂a ≈ 0, so the decrement test passes although the data call
/// for a larger value (e.g. after EM drove it down on uninformative data).
/// Every coefficient that carries < 0.1 % of the mean squared error is lifted
/// to a third of it; returns false if none was.
bool liftFloored(const ChannelLikelihood& L, const NewtonRun& best, double b, double eta_lo, Eigen::Vector3d& lifted)
{
    bool floored = false;
    lifted = best.eta;
    const double mse = L.meanSquaredError(b);
    const Eigen::Vector3d rbar = L.meanRegressor();
    for (int k = 0; k < 3; ++k)
        if (rbar(k) > 0 && mse > 0 && std::exp(best.eta(k)) * rbar(k) < 1e-3 * mse)
        {
            lifted(k) = std::max(eta_lo, std::log(mse / (3.0 * rbar(k))));
            floored = floored || lifted(k) > best.eta(k) + kBoundMargin;
        }
    return floored;
}
}  // namespace

void MStepOptions::fromIni(config::IniReader& ini, const std::string& section)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const MStepOptions before = *this;
    try
    {
        ini.claimSection(section);
        a_min = ini.getDouble(section, "a_min", a_min);
        prior_weight = ini.getDouble(section, "prior_weight", prior_weight);
        max_iterations = ini.getInt32(section, "max_iterations", max_iterations);
        tolerance = ini.getDouble(section, "tolerance", tolerance);
        determined_rel_se = ini.getDouble(section, "determined_rel_se", determined_rel_se);
        const std::string band = ini.getString(section, "information_band_steps", "");
        if (band == "auto")
            information_band_steps = kAutoBand;
        else if (!band.empty() && band.find_first_not_of("0123456789") != std::string::npos)
            ini.fail(section, "information_band_steps", band, "must be auto or an integer >= 0");
        else
            information_band_steps = ini.getInt32(section, "information_band_steps", information_band_steps);
        validate(ini.name(), section, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void MStepOptions::toIni(config::IniWriter& out, const std::string& section) const
{
    out.set(section, "a_min", a_min);
    out.set(section, "prior_weight", prior_weight);
    out.set(section, "max_iterations", max_iterations);
    out.set(section, "tolerance", tolerance);
    out.set(section, "determined_rel_se", determined_rel_se);
    if (information_band_steps == kAutoBand)
        out.set(section, "information_band_steps", std::string("auto"));
    else
        out.set(section, "information_band_steps", information_band_steps);
}

void MStepOptions::validate(const std::string& where, const std::string& section, const config::IniReader* ini) const
{
    using config::Bounds;
    const config::FieldCheck check(where, section, ini);
    check.range("a_min", a_min, Bounds::gt(0));
    check.range("prior_weight", prior_weight, Bounds::ge(0));
    check.range("max_iterations", max_iterations, 1, 100000);
    check.range("tolerance", tolerance, Bounds::gt(0));
    check.range("determined_rel_se", determined_rel_se, Bounds::gt(0));
    if (information_band_steps != kAutoBand)
        check.range("information_band_steps", information_band_steps, 0, 1000000000);
}

MStep::MStep(const MStepOptions& opt) : opt_(opt) { opt_.validate(); }

ChannelReport MStep::runChannel(const ChannelRows& rows, int c, const motion::NoiseTable& previous, bool learn_bias,
                                const motion::Regressor& op, const motion::NoiseNames& names,
                                size_t trajectories) const
{
    const ChannelLikelihood L(rows);
    const double n = std::max(L.weight(), 1.0);
    const double eta_lo = std::log(opt_.a_min);
    const std::string name = names.channel[c];

    Eigen::Vector3d mu;
    for (int k = 0; k < 3; ++k) mu(k) = std::log(std::max(previous.a[c][k], opt_.a_min));
    const Objective obj{L, mu, opt_.prior_weight, learn_bias, previous.b[c]};
    // Exact coordinate step in b first: the warm start is then on the b*(a) ridge.
    const double b0 = learn_bias ? L.optimalBias(mu.array().exp().matrix()) : previous.b[c];
    NewtonRun best = projectedNewton(obj, mu, b0, eta_lo, n, opt_, name);
    Eigen::Vector3d lifted;
    if (liftFloored(L, best, learn_bias ? best.b : previous.b[c], eta_lo, lifted))
    {
        NewtonRun again = projectedNewton(obj, lifted, best.b, eta_lo, n, opt_, name);
        if (again.ev.value > best.ev.value) best = again;
    }

    ChannelReport rep;
    rep.channel = c;
    rep.learned = true;
    rep.bias_learned = learn_bias;
    rep.iterations = best.iterations;
    rep.converged = best.converged;
    rep.decrement = best.decrement;
    std::array<bool, 3> at_floor{};
    for (int k = 0; k < 3; ++k)
    {
        at_floor[k] = best.eta(k) <= eta_lo + kBoundMargin;
        rep.a[k] = at_floor[k] ? opt_.a_min : std::max(std::exp(best.eta(k)), opt_.a_min);
    }
    rep.b = learn_bias ? best.b : previous.b[c];
    const ChannelLikelihood::Eval at_opt = L.evaluate(Eigen::Vector3d(rep.a[0], rep.a[1], rep.a[2]), rep.b);
    rep.log_likelihood = at_opt.value;
    rep.objective = obj.value(best.eta, best.b);
    if (!std::isfinite(rep.log_likelihood))
        throw std::runtime_error("MStep: channel " + name + ": log-likelihood not finite at the optimum");
    const int dim = learn_bias ? 4 : 3;
    const double per_set = static_cast<double>(std::max<size_t>(trajectories, 1));
    const Eigen::MatrixXd fisher = -at_opt.hess.topLeftCorner(dim, dim) / per_set;
    rep.identifiability = Identifiability::analyse(c, names, fisher, rep.a, rep.b, learn_bias, L.size(), op,
                                                   opt_.determined_rel_se, at_floor);
    return rep;
}

MStepResult MStep::run(const MStepInput& in, const motion::NoiseTable& previous, const motion::NoiseNames& names,
                       std::optional<motion::Regressor> op) const
{
    if (in.empty()) throw std::invalid_argument("MStep::run: no transition samples");
    const auto t0 = std::chrono::steady_clock::now();
    const motion::Regressor opr = op ? *op : in.mean_regressor;
    MStepResult res;
    res.params = previous;
    res.names = names;
    for (int c = 0; c < motion::kChannels; ++c)
    {
        ChannelReport& rep = res.channels[c];
        rep.channel = c;
        if (!previous.learn[c])
        {
            rep.a = previous.a[c];
            rep.b = previous.b[c];
            continue;
        }
        rep = runChannel(in.rows[c], c, previous, previous.learn_bias, opr, names, in.groups);
        res.params.a[c] = rep.a;
        res.params.b[c] = rep.b;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

Uncertainty MStep::observedUncertainty(const MStepInput& in, const motion::NoiseTable& theta,
                                       const motion::NoiseNames& names, std::optional<motion::Regressor> op) const
{
    if (in.empty()) throw std::invalid_argument("MStep::observedUncertainty: no transition samples");
    const motion::Regressor opr = op ? *op : in.mean_regressor;
    Uncertainty u;
    u.trajectories = in.groups;
    const bool louis = in.groups >= 2 && in.group.size() == in.size();
    u.method = louis ? "observed (Louis)" : "complete-data";
    const int dim = theta.learn_bias ? 4 : 3;
    const size_t band = opt_.information_band_steps == MStepOptions::kAutoBand
                            ? ChannelLikelihood::kAutoBand
                            : static_cast<size_t>(opt_.information_band_steps);
    for (int c = 0; c < motion::kChannels; ++c)
    {
        if (!theta.learn[c]) continue;
        const ChannelLikelihood L(in.rows[c]);
        const Eigen::Vector3d a(theta.a[c][0], theta.a[c][1], theta.a[c][2]);
        const double b = theta.b[c];
        const ChannelLikelihood::Eval ev = L.evaluate(a, b);
        if (!std::isfinite(ev.value))
            throw std::invalid_argument("MStep::observedUncertainty: channel " + std::string(names.channel[c]) +
                                        ": a variance is not positive under θ");
        const Eigen::Matrix4d complete = -ev.hess / static_cast<double>(std::max<size_t>(in.groups, 1));
        const Eigen::Matrix4d info = louis ? L.louisInformation(a, b, in.group, in.groups, band, &u.band_steps[c]) : complete;
        std::array<bool, 3> at_floor{};
        for (int k = 0; k < 3; ++k) at_floor[k] = theta.a[c][k] <= opt_.a_min * (1.0 + 1e-9);
        const auto report = [&](const Eigen::Matrix4d& I) {
            return Identifiability::analyse(c, names, I.topLeftCorner(dim, dim), theta.a[c], b, theta.learn_bias,
                                            L.size(), opr, opt_.determined_rel_se, at_floor);
        };
        u.channels[c] = report(info);
        u.complete_data[c] = report(complete);
    }
    return u;
}

motion::NoiseTable Uncertainty::stdErrors() const
{
    motion::NoiseTable se;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int c = 0; c < motion::kChannels; ++c)
    {
        se.a[c] = channels[c] ? channels[c]->a_std_error : std::array<double, 3>{nan, nan, nan};
        se.b[c] = channels[c] ? channels[c]->b_std_error : nan;
    }
    return se;
}

bool MStepResult::converged() const
{
    for (const auto& c : channels)
        if (c.learned && !c.converged) return false;
    return true;
}

double MStepResult::objective() const
{
    double s = 0;
    for (const auto& c : channels)
        if (c.learned) s += c.objective;
    return s;
}

std::string MStepResult::summary() const
{
    std::ostringstream o;
    for (const auto& c : channels)
    {
        if (!c.learned) continue;
        o << "channel " << names.channel[c.channel] << ": " << c.iterations << " Newton iterations, "
          << (c.converged ? "converged" : "NOT converged") << ", log-likelihood "
          << config::formatDouble(c.log_likelihood) << "\n"
          << c.identifiability.summary() << "\n";
    }
    o << "M-step time " << config::formatDouble(seconds) << " s";
    return o.str();
}

}  // namespace amm::em
