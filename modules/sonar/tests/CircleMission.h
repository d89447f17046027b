// Simulated sonar missions shared by the sonar tests: a quiet vehicle whose
// velocity input is a DVL of σ_V = dvl_v, σ_W = dvl_w, no beacon ranges, one
// side-scan block per step.
//   circleMission  the thesis circle (v = 3, w = 0.1: a revolution every ~63
//                  steps, from the simulator's default start 200, 170)
//   surveyMission  a line plan ([controls] profile = survey), steps = the plan's
#pragma once

#include <cstdint>

#include "amm/filter/FilterConfig.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/SonarSimulator.h"

namespace amm::sonar::test
{
/// The vehicle moves almost exactly as commanded: a_V1 = 1e-3, a_W1 = 1e-5, a_G1 = 1e-8.
inline motion::VelocityNoise quietVehicle()
{
    motion::VelocityNoise n{};
    n.a[0] = {0.0, 0.0, 1e-3};
    n.a[1] = {0.0, 0.0, 1e-5};
    n.a[2] = {0.0, 0.0, 1e-8};
    return n;
}

inline sim::SimResult circleMission(uint64_t seed, int steps, double dvl_v, double dvl_w)
{
    sim::SimConfig s;
    s.steps = steps;
    s.true_motion = quietVehicle();
    auto r = sim::simulate(s, seed);
    SonarSimConfig sc;
    sc.dvl_std_v = dvl_v;
    sc.dvl_std_w = dvl_w;
    addSonar(r, sc, seed);
    return r;
}

/// `plan` flown from the simulator's default start; `cfg` (if given) receives
/// the configuration, whose controls.survey_path has the lines and pass starts.
inline sim::SimResult surveyMission(const sim::SurveyPlan& plan, uint64_t seed, double dvl_v, double dvl_w,
                                    sim::SimConfig* cfg = nullptr)
{
    sim::SimConfig s;
    s.true_motion = quietVehicle();
    s.controls.profile = sim::ControlProfile::Survey;
    s.controls.survey = plan;
    s.setSurvey();
    s.steps = s.controls.survey_path->steps(s.dt);
    auto r = sim::simulate(s, seed);
    SonarSimConfig sc;
    sc.dvl_std_v = dvl_v;
    sc.dvl_std_w = dvl_w;
    addSonar(r, sc, seed);
    if (cfg) *cfg = s;
    return r;
}

/// A filter of `particles` started at the mission's true start (0.5 m, 0.5°), without history.
inline filter::FilterConfig startAtTheTruth(const sim::SimResult& r, size_t particles)
{
    filter::FilterConfig fc;
    fc.particles = particles;
    fc.init = filter::FilterConfig::Init::Gaussian;
    fc.init_x_m = r.truth[0].x, fc.init_y_m = r.truth[0].y, fc.init_yaw_deg = 0;
    fc.init_std_xy_m = 0.5, fc.init_std_yaw_deg = 0.5;
    fc.keep_history = false;
    return fc;
}
}  // namespace amm::sonar::test
