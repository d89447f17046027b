// EffectiveVariance, and the cross-check against the numpy prototype's
// effective-variance M-step (shared/reference/em_prototype.py).
#include "amm/em/EffectiveVariance.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "amm/em/MStep.h"

using namespace amm;
using amm::motion::Channel;

TEST(EffectiveVariance, IsTheModelVarianceAtTheOperatingPoint)
{
    motion::MotionParams p;
    p.a[0] = {0.5, 0.05, 0.05};
    EXPECT_DOUBLE_EQ(em::EffectiveVariance::of(p, Channel::V, 3.0, 0.1), 4.5505);
    const auto s = em::EffectiveVariance::all(p, 3.0, 0.1);
    EXPECT_DOUBLE_EQ(s[1], 9 * 0.05 + 0.01 * 0.05 + 0.05);
    EXPECT_DOUBLE_EQ(s[2], 1e-4);
    EXPECT_NE(em::EffectiveVariance::describe(p, 3.0, 0.1).find("s_V(v=3, w=0.1) = 4.55"),
              std::string::npos);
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
    motion::MotionParams start;  // the prototype's start: all a = 0.05, s_Γ = 1e-4
    em::MStepData d;
    for (const auto& tr : g.trajs)
    {
        ASSERT_EQ(tr.size(), 401u);
        d.addTrajectory(tr, std::vector<motion::Control>(400, {3.0, 0.1, 1.0}), start);
    }
    // The prototype's log|det J| is a forward difference: agreement to ~1e-7, not 1e-15.
    EXPECT_NEAR(1.0 - d.meanForwardProbability(), g.backward, 1e-6);
    const double sV = em::EffectiveVariance::empirical(d, Channel::V);
    const double sW = em::EffectiveVariance::empirical(d, Channel::W);
    EXPECT_NEAR(sV, g.sV, 1e-6 * g.sV);
    EXPECT_NEAR(sW, g.sW, 1e-6 * g.sW);

    // For constant controls the optimum of L over a is the 1-D optimum s = mean E[e²]:
    // exactly without prior, and within a small fraction of the MC spread with it.
    em::MStepOptions pure;
    pure.prior_weight = 0.0;
    const auto r0 = em::MStep(pure).run(d, start);
    EXPECT_NEAR(r0.params.variance(Channel::V, 3.0, 0.1), sV, 1e-8 * sV);
    EXPECT_NEAR(r0.params.variance(Channel::W, 3.0, 0.1), sW, 1e-8 * sW);
    const auto r1 = em::MStep().run(d, start);
    const double mc_se = std::sqrt(2.0 / d.size());
    EXPECT_NEAR(r1.params.variance(Channel::V, 3.0, 0.1), sV, 0.1 * mc_se * sV);
    EXPECT_NEAR(r1.params.variance(Channel::W, 3.0, 0.1), sW, 0.1 * mc_se * sW);
    EXPECT_NEAR(r1.channels[0].identifiability.op_variance, r1.params.variance(Channel::V, 3, 0.1),
                1e-12);
}
