#include "amm/em/MStep.h"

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
}  // namespace

void MStepOptions::fromIni(config::IniReader& ini, const std::string& section)
{
    ini.claimSection(section);
    a_min = ini.getDouble(section, "a_min", a_min, config::Bounds::gt(0.0));
    prior_weight = ini.getDouble(section, "prior_weight", prior_weight, config::Bounds::ge(0.0));
    max_iterations = static_cast<int>(ini.getInt(section, "max_iterations", max_iterations, 1, 100000));
    tolerance = ini.getDouble(section, "tolerance", tolerance, config::Bounds::gt(0.0));
    determined_rel_se =
        ini.getDouble(section, "determined_rel_se", determined_rel_se, config::Bounds::gt(0.0));
}

void MStepOptions::toIni(config::IniWriter& out, const std::string& section) const
{
    out.set(section, "a_min", a_min);
    out.set(section, "prior_weight", prior_weight);
    out.set(section, "max_iterations", max_iterations);
    out.set(section, "tolerance", tolerance);
    out.set(section, "determined_rel_se", determined_rel_se);
}

void MStepOptions::validate(const std::string& where) const
{
    auto fail = [&](const char* key, double v, const char* what) {
        throw InputError(where + ": [em_mstep] " + key + " = " + config::formatDouble(v) + ": " + what);
    };
    if (!(a_min > 0) || !std::isfinite(a_min)) fail("a_min", a_min, "must be > 0");
    if (!(prior_weight >= 0) || !std::isfinite(prior_weight))
        fail("prior_weight", prior_weight, "must be >= 0");
    if (max_iterations < 1) fail("max_iterations", max_iterations, "must be >= 1");
    if (!(tolerance > 0) || !std::isfinite(tolerance)) fail("tolerance", tolerance, "must be > 0");
    if (!(determined_rel_se > 0) || !std::isfinite(determined_rel_se))
        fail("determined_rel_se", determined_rel_se, "must be > 0");
}

MStep::MStep(const MStepOptions& opt) : opt_(opt) { opt_.validate(); }

ChannelReport MStep::runChannel(const MStepData& data, motion::Channel c,
                                const motion::MotionParams& previous, bool learn_bias, double op_v,
                                double op_w) const
{
    const int ci = static_cast<int>(c);
    const ChannelLikelihood L(data, c);
    const double n = static_cast<double>(std::max<size_t>(L.size(), 1));
    const double eta_lo = std::log(opt_.a_min);

    Eigen::Vector3d eta, mu;
    for (int k = 0; k < 3; ++k) mu(k) = std::log(std::max(previous.a[ci][k], opt_.a_min));
    eta = mu;
    double b = previous.b[ci];
    const Objective obj{L, mu, opt_.prior_weight, learn_bias, previous.b[ci]};
    // Exact coordinate step in b first: the warm start is then on the b*(a) ridge.
    if (learn_bias) b = L.optimalBias(eta.array().exp().matrix());

    ChannelReport rep;
    rep.channel = c;
    rep.learned = true;
    rep.bias_learned = learn_bias;
    const int dim = learn_bias ? 4 : 3;

    // Projected Newton from (eta, b); returns the final objective.
    struct Run
    {
        Eigen::Vector3d eta;
        double b;
        ChannelLikelihood::Eval ev;
        int iterations = 0;
        bool converged = false;
        double decrement = 0;
    };
    auto optimise = [&](Eigen::Vector3d eta0, double b0) {
        Run run{eta0, b0, obj.eval(eta0, b0)};
        Eigen::Vector3d& eta = run.eta;
        double& b = run.b;
        ChannelLikelihood::Eval& ev = run.ev;
        if (!std::isfinite(ev.value))
            throw std::runtime_error(std::string("MStep: channel ") + motion::channelName(previous.model, c) +
                                     ": log-likelihood not finite at the start");
        for (int it = 0; it < opt_.max_iterations; ++it)
        {
            // Free set: coordinates not held at the bound by an outward gradient.
            std::vector<int> free;
            for (int k = 0; k < dim; ++k)
                if (k == 3 || !(eta(k) <= eta_lo + kBoundMargin && ev.grad(k) < 0)) free.push_back(k);
            const int m = static_cast<int>(free.size());
            Eigen::VectorXd d = Eigen::VectorXd::Zero(4);
            double decrement = 0;
            if (m > 0)
            {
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
                decrement = 0.5 * g.dot(df);
                for (int i = 0; i < m; ++i) d(free[i]) = df(i);
            }
            run.decrement = decrement;
            if (decrement <= opt_.tolerance * n)
            {
                run.converged = true;
                break;
            }
            const double step_max = d.head<3>().cwiseAbs().maxCoeff();
            if (step_max > kMaxLogStep) d *= kMaxLogStep / step_max;

            double alpha = 1.0;
            bool accepted = false;
            Eigen::Vector3d eta_new;
            double b_new = b;
            for (int bt = 0; bt < kMaxBacktracks; ++bt, alpha *= 0.5)
            {
                eta_new = (eta + alpha * d.head<3>()).cwiseMax(eta_lo);
                b_new = learn_bias ? b + alpha * d(3) : b;
                const double f_new = obj.value(eta_new, b_new);
                Eigen::Vector4d dx;
                dx << eta_new - eta, b_new - b;
                // Armijo, with slack for rounding of F near the optimum (else the last,
                // quadratically convergent steps would be refused for noise).
                const double slack = 1e-14 * (1.0 + std::abs(ev.value));
                if (std::isfinite(f_new) && f_new >= ev.value + kArmijo * ev.grad.dot(dx) - slack)
                {
                    accepted = true;
                    break;
                }
            }
            run.iterations = it + 1;
            if (!accepted) break;  // no ascent possible at machine precision: stop here
            eta = eta_new;
            b = b_new;
            ev = obj.eval(eta, b);
        }
        return run;
    };
    Run best = optimise(eta, b);
    // A coefficient at (or near) the floor is sticky in η = log a: its
    // gradient there is a·∂L/∂a ≈ 0, so the decrement test passes although the
    // data call for a larger value (e.g. after EM drove it down on
    // uninformative data). Start once more with every coefficient that carries
    // < 0.1 % of the mean squared error lifted to a third of it, and keep the
    // better objective.
    bool floored = false;
    Eigen::Vector3d lifted = best.eta;
    {
        const double mse = L.meanSquaredError(learn_bias ? best.b : previous.b[ci]);
        const Eigen::Vector3d rbar = L.meanRegressor();
        for (int k = 0; k < 3; ++k)
            if (rbar(k) > 0 && mse > 0 && std::exp(best.eta(k)) * rbar(k) < 1e-3 * mse)
            {
                lifted(k) = std::max(eta_lo, std::log(mse / (3.0 * rbar(k))));
                floored = floored || lifted(k) > best.eta(k) + kBoundMargin;
            }
    }
    if (floored)
    {
        Run again = optimise(lifted, best.b);
        if (again.ev.value > best.ev.value) best = again;
    }
    rep.iterations = best.iterations;
    rep.converged = best.converged;
    rep.decrement = best.decrement;
    eta = best.eta;
    b = best.b;

    std::array<bool, 3> at_floor{};
    for (int k = 0; k < 3; ++k)
    {
        rep.a[k] = std::max(std::exp(eta(k)), opt_.a_min);
        at_floor[k] = eta(k) <= eta_lo + kBoundMargin;
        if (at_floor[k]) rep.a[k] = opt_.a_min;
    }
    rep.b = learn_bias ? b : previous.b[ci];
    const Eigen::Vector3d a_vec(rep.a[0], rep.a[1], rep.a[2]);
    const ChannelLikelihood::Eval at_opt = L.evaluate(a_vec, rep.b);
    rep.log_likelihood = at_opt.value;
    rep.objective = obj.value(eta, b);
    if (!std::isfinite(rep.log_likelihood))
        throw std::runtime_error(std::string("MStep: channel ") + motion::channelName(previous.model, c) +
                                 ": log-likelihood not finite at the optimum");
    const Eigen::MatrixXd fisher = -at_opt.hess.topLeftCorner(dim, dim);
    rep.identifiability = Identifiability::analyse(c, fisher, rep.a, rep.b, learn_bias, L.size(),
                                                   op_v, op_w, opt_.determined_rel_se, at_floor);
    rep.identifiability.model = previous.model;
    return rep;
}

MStepResult MStep::run(const MStepData& data, const motion::MotionParams& previous,
                       std::optional<motion::Control> op) const
{
    if (data.empty()) throw std::invalid_argument("MStep::run: no transition samples");
    const auto t0 = std::chrono::steady_clock::now();
    const motion::Control opc = op ? *op : data.meanControl();
    MStepResult res;
    res.params = previous;
    for (int ci = 0; ci < motion::kNumChannels; ++ci)
    {
        const auto c = static_cast<motion::Channel>(ci);
        ChannelReport& rep = res.channels[ci];
        rep.channel = c;
        if (c == motion::Channel::G && !previous.learnsThirdChannel())
        {
            rep.a = previous.a[ci];
            rep.b = previous.b[ci];
            continue;
        }
        rep = runChannel(data, c, previous, previous.learn_bias, opc.v, opc.w);
        res.params.a[ci] = rep.a;
        res.params.b[ci] = rep.b;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

bool MStepResult::converged() const
{
    for (const auto& c : channels)
        if (c.learned && !c.converged) return false;
    return true;
}

std::string MStepResult::summary() const
{
    std::ostringstream o;
    for (const auto& c : channels)
    {
        if (!c.learned) continue;
 o << "channel " << motion::channelName(params.model, c.channel) << ": " << c.iterations
          << " Newton iterations, " << (c.converged ? "converged" : "NOT converged")
          << ", log-likelihood " << config::formatDouble(c.log_likelihood) << "\n"
          << c.identifiability.summary() << "\n";
    }
    o << "M-step time " << config::formatDouble(seconds) << " s";
    return o.str();
}

}  // namespace amm::em
