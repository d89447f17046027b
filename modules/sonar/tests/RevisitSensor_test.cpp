#include "amm/sonar/RevisitSensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "amm/filter/ParticleFilter.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"
#include "CircleMission.h"

using namespace amm;
using namespace amm::sonar;

namespace
{
struct RepeatRun
{
    double rmse_second_pass = 0;
    size_t fits = 0;
    std::vector<double> fit_errors;  ///< |fit − truth| per fit [m]
};

/// One 90 m line flown twice in the same direction with a noisy DVL; the
/// filter weighs with the revisit fits only (no landmark map).
RepeatRun repeatLine(bool revisits, uint64_t seed)
{
    sim::SurveyPlan plan;
    plan.lines = 1, plan.passes = 2, plan.line_length_m = 90;
    sim::SimConfig s;
    const auto r = test::surveyMission(plan, seed, 0.2, 0.02, &s);
    const auto fc = test::startAtTheTruth(r, 500);
    filter::ParticleFilter<motion::VelocityModel> pf(fc, r.true_params[0], seed);
    pf.initialize();
    LandmarkConfig lc;
    lc.revisit_fits = true;
    RevisitConfig rc;
    RevisitSensor rv(lc, rc, std::make_shared<FeatureCache>(ProcessingParams{}));
    RepeatRun out;
    rv.setObserver([&](const RevisitSensor::Fit& f) {
        const auto& a = r.truth[f.earlier];
        const auto& b = r.truth[f.window];
        const motion::Pose2 t = relativePose(a, b);
        out.fit_errors.push_back(std::hypot(f.motion.dx_m - t.x, f.motion.dy_m - t.y));
    });
    const auto u = data::velocityControls(r.dataset);
    const size_t second = static_cast<size_t>(s.controls.survey_path->passStartSteps(s.dt).at(1));
    size_t n = 0;
    for (int k = 1; k <= s.steps; ++k)
    {
        rv.setObservation(r.dataset.steps[k - 1].t, u[k - 1], r.dataset.steps[k - 1].other);
        std::vector<filter::SensorModel*> models;
        if (revisits) models.push_back(&rv);
        const auto& e = pf.step(u[k - 1], models).estimate;
        if (static_cast<size_t>(k) >= second + 10)
        {
            out.rmse_second_pass += std::pow(std::hypot(e.x - r.truth[k].x, e.y - r.truth[k].y), 2);
            ++n;
        }
    }
    out.rmse_second_pass = std::sqrt(out.rmse_second_pass / static_cast<double>(n));
    out.fits = rv.fits();
    return out;
}
}  // namespace

TEST(RevisitSensor, FitsMeasureTheTrueRelativePoseAndPullTheFilterBackOntoTheFirstPass)
{
    for (uint64_t seed : {1, 2})
    {
        const RepeatRun with = repeatLine(true, seed), without = repeatLine(false, seed);
        ASSERT_GT(with.fits, 2u) << seed;
        auto e = with.fit_errors;
        std::sort(e.begin(), e.end());
        const double median = e[e.size() / 2];
        std::printf("seed %zu: %zu fits, median fit error %.2f m; second-pass RMSE %.2f m with, %.2f m without\n",
                    static_cast<size_t>(seed), with.fits, median, with.rmse_second_pass, without.rmse_second_pass);
        // The fit is window c's reference pose in window p's frame (a wrong
        // convention or sign is metres off).
        EXPECT_LT(median, 0.5) << seed;
        // Weighing with it keeps the second pass on the first one's track.
        EXPECT_LT(with.rmse_second_pass, 0.7 * without.rmse_second_pass) << seed;
    }
}
