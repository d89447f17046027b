// EffectiveVariance, and the cross-check against the numpy prototype's
// effective-variance M-step (shared/reference/em_prototype.py).
#include "amm/em/EffectiveVariance.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "amm/em/MStep.h"
#include "amm/motion/OdometryModel.h"
#include "amm/motion/VelocityModel.h"

using namespace amm;
using motion::VelocityModel;
constexpr int V = VelocityModel::V, W = VelocityModel::W;

TEST(EffectiveVariance, IsTheModelVarianceAtTheOperatingPoint)
{
    motion::VelocityNoise p;
    p.a[0] = {0.5, 0.05, 0.05};
    const auto s = em::EffectiveVariance::all(p, {3.0, 0.1});
    EXPECT_DOUBLE_EQ(s[V], 4.5505);
    EXPECT_DOUBLE_EQ(s[V], p.variance(V, {3.0, 0.1}));
    EXPECT_DOUBLE_EQ(s[1], 9 * 0.05 + 0.01 * 0.05 + 0.05);
    EXPECT_DOUBLE_EQ(s[2], 1e-4);
    const std::string d = em::EffectiveVariance::describe(p, motion::VelocityNoise::names(), {3.0, 0.1});
    EXPECT_NE(d.find("s_V(v=3, w=0.1) = 4.55"), std::string::npos) << d;
    EXPECT_NE(d.find("s_G(v=3, w=0.1) = 1e-04"), std::string::npos) << d;

    // The odometry model's names and regressors (d, |Δφ|).
    const motion::OdometryNoise o;
    const std::string od = em::EffectiveVariance::describe(o, motion::OdometryNoise::names(), {0.2, 0.25});
    const auto so = em::EffectiveVariance::all(o, {0.2, 0.25});
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(so[c], 0.04 * o.a[c][0] + 0.0625 * o.a[c][1] + o.a[c][2]);
    EXPECT_NE(od.find("s_X(d=0.2, dphi=0.25) = "), std::string::npos) << od;
    EXPECT_NE(od.find("s_P(d=0.2, dphi=0.25) = "), std::string::npos) << od;
    EXPECT_EQ(od.find("s_V"), std::string::npos) << od;
}

namespace
{
struct Golden
{
    double sV = 0, sW = 0, backward = 0;
    std::vector<std::vector<motion::Pose2>> trajs;
};

Golden readGolden(const std::string& path)
{
    std::ifstream f(path);
    if (!f) throw std::runtime_error("cannot open " + path);
    Golden g;
    std::string line;
    g.trajs.emplace_back();
    while (std::getline(f, line))
    {
        if (line.rfind("# sV ", 0) == 0)
        {
            std::istringstream is(line.substr(2));
            std::string k1, k2, k3;
            is >> k1 >> g.sV >> k2 >> g.sW >> k3 >> g.backward;
            continue;
        }
        if (!line.empty() && line[0] == '#') continue;
        if (line.empty())
        {
            if (!g.trajs.back().empty()) g.trajs.emplace_back();
            continue;
        }
        std::istringstream is(line);
        motion::Pose2 p;
        is >> p.x >> p.y >> p.yaw;
        g.trajs.back().push_back(p);
    }
    if (g.trajs.back().empty()) g.trajs.pop_back();
    return g;
}
}  // namespace

TEST(EffectiveVariance, MatchesNumpyPrototypeAndConstantControlOptimum)
{
    const Golden g = readGolden(std::string(AMM_SOURCE_DIR) +
                                "/modules/em/tests/data/prototype_crosscheck.txt");
    ASSERT_EQ(g.trajs.size(), 3u);
    const motion::VelocityNoise start;  // the prototype's start: all a = 0.05, s_Γ = 1e-4
    em::MStepData<VelocityModel> d;
    for (const auto& tr : g.trajs)
    {
        ASSERT_EQ(tr.size(), 401u);
        d.addTrajectory(tr, std::vector<motion::VelocityControl>(400, {3.0, 0.1, 1.0}));
    }
    // The prototype's log|det J| is a forward difference: agreement to ~1e-7, not 1e-15.
    double p_forward = 0;
    for (const auto& s : d.samples()) p_forward += VelocityModel::forwardBranchProbability(s.transition, s.u, start);
    EXPECT_NEAR(1.0 - p_forward / d.size(), g.backward, 1e-6);
    const em::MStepInput in = d.input(start);
    const double sV = em::EffectiveVariance::empirical(in.rows[V]);
    const double sW = em::EffectiveVariance::empirical(in.rows[W]);
    EXPECT_NEAR(sV, g.sV, 1e-6 * g.sV);
    EXPECT_NEAR(sW, g.sW, 1e-6 * g.sW);

    // For constant controls the optimum of L over a is the 1-D optimum s = mean E[e²]:
    // exactly without prior, and within a small fraction of the MC spread with it.
    em::MStepOptions pure;
    pure.prior_weight = 0.0;
    const auto r0 = em::MStep(pure).run(d, start);
    EXPECT_NEAR(r0.params.variance(V, {3.0, 0.1}), sV, 1e-8 * sV);
    EXPECT_NEAR(r0.params.variance(W, {3.0, 0.1}), sW, 1e-8 * sW);
    const auto r1 = em::MStep().run(d, start);
    const double mc_se = std::sqrt(2.0 / d.size());
    EXPECT_NEAR(r1.params.variance(V, {3.0, 0.1}), sV, 0.1 * mc_se * sV);
    EXPECT_NEAR(r1.params.variance(W, {3.0, 0.1}), sW, 0.1 * mc_se * sW);
    EXPECT_NEAR(r1.channels[0].identifiability.op_variance, r1.params.variance(V, {3, 0.1}), 1e-12);
    // The empirical variance about a bias b is the mean of m2 − 2 b m1 + b².
    double m = 0;
    for (const auto& row : in.rows[V]) m += row.m2 - 2 * 0.5 * row.m1 + 0.25;
    EXPECT_NEAR(em::EffectiveVariance::empirical(in.rows[V], 0.5), m / in.size(), 1e-12 * m / in.size());
}
