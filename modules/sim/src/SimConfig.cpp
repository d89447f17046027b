#include "amm/sim/SimConfig.h"

#include <tuple>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Math.h"

namespace amm::sim
{
namespace
{
constexpr const char* kSimulation = "simulation";
constexpr const char* kTrueMotion = "true_motion";
constexpr const char* kChanges = "changes";
constexpr const char* kControls = "controls";
constexpr long long kMaxSteps = 100000000;

std::vector<std::string> tokens(const std::string& s)
{
    std::istringstream is(s);
    std::vector<std::string> out;
    std::string t;
    while (is >> t) out.push_back(t);
    return out;
}

const char* profileName(ControlProfile p)
{
    switch (p)
    {
        case ControlProfile::Constant: return "constant";
        case ControlProfile::Piecewise: return "piecewise";
        case ControlProfile::Sinusoidal: return "sinusoidal";
        case ControlProfile::Survey: return "survey";
    }
    return "?";
}

/// Bounds a true motion parameter must satisfy (as motion::readNoiseTable).
config::Bounds paramBounds(const std::string& name)
{
    if (name.rfind("b_", 0) == 0) return config::Bounds::any();
    return name.back() == '1' ? config::Bounds::gt(0.0) : config::Bounds::ge(0.0);
}

/// Parses `change_N = STEP ACTION ARGS…` (grammar in ini/thesis.ini); `set`
/// names a parameter of `names`, the drifts need a velocity truth.
Change parseChange(config::IniReader& ini, const std::string& key, int steps, const motion::NoiseNames& names)
{
    const std::string raw = ini.getString(kChanges, key, "");
    auto bad = [&](const std::string& what) { ini.fail(kChanges, key, raw, what); };
    Change c;
    c.key = key;
    {
        long long n = 0;
        const bool prefixed = key.rfind("change_", 0) == 0 && key.size() > 7;
        const std::string num = prefixed ? key.substr(7) : std::string();
        if (!prefixed || !config::parseInt(num, n) || n < 1 || num[0] == '+')
            bad("unknown key (keys of [changes] are change_1, change_2, …)");
        c.index = static_cast<int>(std::min<long long>(n, std::numeric_limits<int>::max()));
    }
    const auto t = tokens(raw);
    const std::string grammar =
        "expected 'STEP set PARAM VALUE', 'STEP range_std VALUE', 'STEP bearing_std VALUE', "
        "'STEP drift_additive A B' or 'STEP drift_multiplicative A B'";
    if (t.size() < 2) bad(grammar);
    long long step = 0;
    if (!config::parseInt(t[0], step)) bad("STEP '" + t[0] + "' is not an integer; " + grammar);
    if (step < 1 || step > steps)
        bad("STEP " + t[0] + " out of range: must be in [1, " + std::to_string(steps) +
            "] ([simulation] steps)");
    c.step = static_cast<int>(step);
    auto number = [&](size_t i, const std::string& what, const config::Bounds& b) {
        double x = 0;
        if (!config::parseDouble(t[i], x)) bad(what + " '" + t[i] + "' is not a finite number");
        if (!b.contains(x)) bad(what + " " + t[i] + ": " + b.describe());
        return x;
    };
    const std::string& action = t[1];
    if (action == "set")
    {
        if (t.size() != 4) bad("expected 'STEP set PARAM VALUE'");
        c.kind = Change::Kind::Set;
        c.param = t[2];
        const auto all = names.all();
        if (std::find(all.begin(), all.end(), c.param) == all.end())
        {
            std::string list;
            for (const auto& n : all) list += (list.empty() ? "" : ", ") + n;
            bad("unknown parameter '" + c.param + "' (one of: " + list + ")");
        }
        c.a = number(3, c.param, paramBounds(c.param));
    }
    else if (action == "range_std")
    {
        if (t.size() != 3) bad("expected 'STEP range_std VALUE'");
        c.kind = Change::Kind::RangeStd;
        c.a = number(2, "range_std", config::Bounds::gt(0.0));
    }
    else if (action == "bearing_std")
    {
        if (t.size() != 3) bad("expected 'STEP bearing_std VALUE' (degrees)");
        c.kind = Change::Kind::BearingStd;
        c.a = number(2, "bearing_std", config::Bounds::gt(0.0));
    }
    else if (action == "drift_additive" || action == "drift_multiplicative")
    {
        if (std::string(names.model) != "velocity")
            bad(action + " drifts the velocity model's V and W ([true_motion] model = " + names.model +
                "; use 'STEP set b_X VALUE' for an odometry bias)");
        if (t.size() != 4) bad("expected 'STEP " + action + " A B'");
        c.kind = action == "drift_additive" ? Change::Kind::DriftAdditive
                                            : Change::Kind::DriftMultiplicative;
        c.a = number(2, "A", config::Bounds::any());
        c.b = number(3, "B", config::Bounds::any());
    }
    else
        bad("unknown action '" + action + "'; " + grammar);
    return c;
}
}  // namespace

std::string Change::text() const
{
    std::string s = std::to_string(step) + " ";
    switch (kind)
    {
        case Kind::Set: return s + "set " + param + " " + config::formatDouble(a);
        case Kind::RangeStd: return s + "range_std " + config::formatDouble(a);
        case Kind::BearingStd: return s + "bearing_std " + config::formatDouble(a);
        case Kind::DriftAdditive:
            return s + "drift_additive " + config::formatDouble(a) + " " + config::formatDouble(b);
        case Kind::DriftMultiplicative:
            return s + "drift_multiplicative " + config::formatDouble(a) + " " + config::formatDouble(b);
    }
    return s;
}

motion::VelocityControl ControlsConfig::at(int k, double dt) const
{
    motion::VelocityControl u;
    u.dt = dt;
    switch (profile)
    {
        case ControlProfile::Constant:
            u.v = v;
            u.w = w;
            break;
        case ControlProfile::Piecewise:
        {
            // The last segment starting at or before k (segments[0].step == 1).
            const Segment* s = segments.empty() ? nullptr : &segments.front();
            for (const auto& seg : segments)
                if (seg.step <= k) s = &seg;
            u.v = s ? s->v : v;
            u.w = s ? s->w : w;
            break;
        }
        case ControlProfile::Sinusoidal:
            u.v = v + amp_v * std::sin(2 * kPi * k / period_v);
            u.w = w + amp_w * std::sin(2 * kPi * k / period_w);
            break;
        case ControlProfile::Survey:
            if (!survey_path) throw std::logic_error("ControlsConfig: profile = survey without a plan (setSurvey)");
            return survey_path->control(k, dt);
    }
    return u;
}

motion::VelocityNoise SimConfig::defaultTrueMotion()
{
    motion::VelocityNoise p;
    p.a = {{{0.05, 0.05, 0.05}, {0.05, 0.05, 0.05}, {0.0, 0.0, 1e-4}}};
    p.b = {{0.0, 0.0, 0.0}};
    return p;
}

motion::OdometryNoise SimConfig::defaultTrueOdometry()
{
    motion::OdometryNoise p;
    const double deg = kPi / 180;
    p.a = {{{0.05 * 0.05, 0.0, 0.01 * 0.01},
            {0.02 * 0.02, 0.0, 0.01 * 0.01},
            {(2 * deg) * (2 * deg), 0.05 * 0.05, (0.5 * deg) * (0.5 * deg)}}};
    p.b = {{0.0, 0.0, 0.0}};
    return p;
}

const motion::NoiseNames& SimConfig::trueNames() const
{
    return odometryTruth() ? motion::OdometryNoise::names() : motion::VelocityNoise::names();
}

void SimConfig::fromIni(config::IniReader& ini)
{
    source = ini.name();
    readSimulation(ini);
    ini.claimSection(kTrueMotion);
    true_model = ini.getEnum<TrueModel>(kTrueMotion, "model", true_model,
                                        {{"velocity", TrueModel::Velocity}, {"odometry", TrueModel::Odometry}});
    if (odometryTruth())
        true_odometry.fromIni(ini, kTrueMotion);
    else
        true_motion.fromIni(ini, kTrueMotion);
    readChanges(ini);
    for (const auto& c : changes)
        if (c.kind == Change::Kind::BearingStd && sensor != Sensor::RangeBearing)
            ini.fail(kChanges, c.key, ini.raw(kChanges, c.key), "a bearing change needs [simulation] sensor = range_bearing");
    readControls(ini);
}

void SimConfig::readSimulation(config::IniReader& ini)
{
    ini.claimSection(kSimulation);
    // Bounded before the narrowing to int (4444444444444444 wrapped to a negative count).
    steps = static_cast<int>(ini.getInt(kSimulation, "steps", steps, 1, kMaxSteps));
    dt = ini.getDouble(kSimulation, "dt", dt, config::Bounds::gt(0.0));
    world_size_x = ini.getDouble(kSimulation, "world_size_x", world_size_x, config::Bounds::gt(0.0));
    world_size_y = ini.getDouble(kSimulation, "world_size_y", world_size_y, config::Bounds::gt(0.0));
    landmarks = ini.getDoubleList(kSimulation, "landmarks", landmarks);
    if (landmarks.empty() || landmarks.size() % 2 != 0)
        ini.fail(kSimulation, "landmarks", ini.raw(kSimulation, "landmarks"),
                 "expected a non-empty list of pairs x1 y1 x2 y2 …");
    initial_pose = ini.getEnum<InitialPose>(kSimulation, "initial_pose", initial_pose,
                                            {{"fixed", InitialPose::Fixed}, {"uniform", InitialPose::Uniform}});
    initial_x = ini.getDouble(kSimulation, "initial_x", initial_x, config::Bounds::closed(0, world_size_x));
    initial_y = ini.getDouble(kSimulation, "initial_y", initial_y, config::Bounds::closed(0, world_size_y));
    initial_yaw_deg =
        ini.getDouble(kSimulation, "initial_yaw_deg", initial_yaw_deg, config::Bounds::closed(-360, 360));
    // A defaulted initial pose must lie inside a world smaller than the default
    // one, or the effective config.ini would not load again (fuzz/fuzz_ini.cpp).
    if (initial_pose == InitialPose::Fixed)
        for (auto [k, w, v] : {std::tuple{"x", world_size_x, initial_x}, std::tuple{"y", world_size_y, initial_y}})
            if (v > w)
                ini.fail(kSimulation, std::string("world_size_") + k, ini.raw(kSimulation, std::string("world_size_") + k),
                         "must be >= initial_" + std::string(k) + " = " + config::formatDouble(v) +
                             " (the default initial pose; set initial_" + k + ")");
    if (initial_pose == InitialPose::Uniform)
        for (const char* k : {"initial_x", "initial_y", "initial_yaw_deg"})
            if (ini.has(kSimulation, k))
                ini.fail(kSimulation, k, ini.raw(kSimulation, k),
                         "only used with initial_pose = fixed (initial_pose = uniform draws the pose)");
    range_std = ini.getDouble(kSimulation, "range_std", range_std, config::Bounds::gt(0.0));
    max_range = ini.getDouble(kSimulation, "max_range", max_range, config::Bounds::gt(0.0));
    sensor = ini.getEnum<Sensor>(kSimulation, "sensor", sensor,
                                 {{"ranges", Sensor::Ranges}, {"range_bearing", Sensor::RangeBearing}});
    bearing_std_deg = ini.getDouble(kSimulation, "bearing_std_deg", bearing_std_deg, config::Bounds::gt(0.0));
    if (sensor == Sensor::Ranges && ini.has(kSimulation, "bearing_std_deg"))
        ini.fail(kSimulation, "bearing_std_deg", ini.raw(kSimulation, "bearing_std_deg"),
                 "only used with sensor = range_bearing");
    seed = static_cast<uint64_t>(ini.getInt(kSimulation, "seed", static_cast<long long>(seed), 0));
}

void SimConfig::readChanges(config::IniReader& ini)
{
    ini.claimSection(kChanges);
    changes.clear();
    for (const auto& key : ini.keys(kChanges)) changes.push_back(parseChange(ini, key, steps, trueNames()));
    std::stable_sort(changes.begin(), changes.end(), [](const Change& l, const Change& r) {
        return l.step != r.step ? l.step < r.step : l.index < r.index;
    });
}

void SimConfig::readControls(config::IniReader& ini)
{
    ini.claimSection(kControls);
    auto& c = controls;
    c.profile = ini.getEnum<ControlProfile>(kControls, "profile", c.profile,
                                            {{"constant", ControlProfile::Constant},
                                             {"piecewise", ControlProfile::Piecewise},
                                             {"sinusoidal", ControlProfile::Sinusoidal},
                                             {"survey", ControlProfile::Survey}});
    auto onlyFor = [&](const char* key, ControlProfile p) {
        if (c.profile != p && ini.has(kControls, key))
            ini.fail(kControls, key, ini.raw(kControls, key),
                     std::string("only used with profile = ") + profileName(p) + " (profile is " +
                         profileName(c.profile) + ")");
    };
    for (const char* k : {"amp_v", "amp_w", "period_v", "period_w"}) onlyFor(k, ControlProfile::Sinusoidal);
    onlyFor("segments", ControlProfile::Piecewise);
    for (const char* k : {"survey_lines", "survey_line_length_m", "survey_spacing_m", "survey_turn_radius_m",
                          "survey_passes", "survey_pass_offset_m", "survey_tie_lines"})
        onlyFor(k, ControlProfile::Survey);
    if (c.profile == ControlProfile::Piecewise)
        for (const char* k : {"v", "w"})
            if (ini.has(kControls, k))
                ini.fail(kControls, k, ini.raw(kControls, k),
                         "not used with profile = piecewise (give (v, w) in segments)");
    if (c.profile == ControlProfile::Survey && ini.has(kControls, "w"))
        ini.fail(kControls, "w", ini.raw(kControls, "w"), "not used with profile = survey (the line plan turns)");
    c.v = ini.getDouble(kControls, "v", c.v);
    c.w = ini.getDouble(kControls, "w", c.w);
    c.amp_v = ini.getDouble(kControls, "amp_v", c.amp_v);
    c.amp_w = ini.getDouble(kControls, "amp_w", c.amp_w);
    c.period_v = ini.getDouble(kControls, "period_v", c.period_v, config::Bounds::gt(0.0));
    c.period_w = ini.getDouble(kControls, "period_w", c.period_w, config::Bounds::gt(0.0));
    if (c.profile == ControlProfile::Piecewise)
    {
        const std::string raw = ini.raw(kControls, "segments");
        if (!ini.has(kControls, "segments"))
            throw InputError(ini.name() + ": [controls] segments: missing (profile = piecewise needs "
                                              "segments = STEP v w STEP v w …)");
        const auto list = ini.getDoubleList(kControls, "segments", {});
        if (list.empty() || list.size() % 3 != 0)
            ini.fail(kControls, "segments", raw, "expected triples STEP v w STEP v w …");
        c.segments.clear();
        for (size_t i = 0; i < list.size(); i += 3)
        {
            const double s = list[i];
            const int prev = c.segments.empty() ? 0 : c.segments.back().step;
            if (s != std::floor(s) || s <= prev || s > steps)
                ini.fail(kControls, "segments", raw,
                         "segment " + std::to_string(i / 3 + 1) + ": STEP " + config::formatDouble(s) +
                             " must be an integer in [" + std::to_string(prev + 1) + ", " +
                             std::to_string(steps) + "], increasing");
            if (c.segments.empty() && s != 1)
                ini.fail(kControls, "segments", raw, "the first segment must start at STEP 1");
            c.segments.push_back({static_cast<int>(s), list[i + 1], list[i + 2]});
        }
    }
    if (c.profile == ControlProfile::Survey) readSurvey(ini);
}

void SimConfig::readSurvey(config::IniReader& ini)
{
    auto& p = controls.survey;
    using config::Bounds;
    p.v = ini.getDouble(kControls, "v", controls.v, Bounds::gt(0.0));
    p.lines = ini.getInt32(kControls, "survey_lines", p.lines, 1, 1000);
    p.line_length_m = ini.getDouble(kControls, "survey_line_length_m", p.line_length_m, Bounds::gt(0.0));
    p.spacing_m = ini.getDouble(kControls, "survey_spacing_m", p.spacing_m, Bounds::gt(0.0));
    p.turn_radius_m = ini.getDouble(kControls, "survey_turn_radius_m", p.turn_radius_m, Bounds::ge(0.0));
    p.passes = ini.getInt32(kControls, "survey_passes", p.passes, 1, 100);
    p.pass_offset_m = ini.getDouble(kControls, "survey_pass_offset_m", p.pass_offset_m);
    p.tie_lines = ini.getInt32(kControls, "survey_tie_lines", p.tie_lines, 0, 100);
    controls.v = p.v;
    // One step may turn at most 90°, so each step's heading change is unambiguous.
    const double min_r = p.v * dt * 2 / kPi;
    if (p.radius() < min_r)
        ini.fail(kControls, ini.has(kControls, "survey_turn_radius_m") ? "survey_turn_radius_m" : "survey_spacing_m",
                 ini.raw(kControls, ini.has(kControls, "survey_turn_radius_m") ? "survey_turn_radius_m" : "survey_spacing_m"),
                 "the turn radius must be >= 2·v·dt/π = " + config::formatDouble(min_r) + " m");
    setSurvey();
    const int need = controls.survey_path->steps(dt);
    if (steps < need)
        ini.fail(kSimulation, "steps", ini.raw(kSimulation, "steps"),
                 "the survey plan of [controls] takes " + std::to_string(need) + " steps of dt = " +
                     config::formatDouble(dt) + " s; give steps >= " + std::to_string(need));
}

void SimConfig::setSurvey()
{
    const motion::Pose2 start{initial_x, initial_y, initial_yaw_deg * kPi / 180};
    controls.survey_path = std::make_shared<const SurveyPath>(controls.survey, start);
}

void SimConfig::validate() const
{
    const std::string where = (source.empty() ? std::string("simulation config") : source) + ": ";
    auto bad = [&](const std::string& what) { throw InputError(where + what); };
    if (steps < 1 || steps > kMaxSteps)
        bad("[simulation] steps = " + std::to_string(steps) + ": must be >= 1 and <= " + std::to_string(kMaxSteps));
    if (!(dt > 0) || !std::isfinite(dt)) bad("[simulation] dt = " + config::formatDouble(dt) + ": must be > 0");
    if (landmarks.empty() || landmarks.size() % 2 != 0)
        bad("[simulation] landmarks: expected a non-empty list of pairs x1 y1 x2 y2 …");
    for (double x : landmarks)
        if (!std::isfinite(x)) bad("[simulation] landmarks: expected finite numbers");
    if (!(range_std > 0) || !std::isfinite(range_std))
        bad("[simulation] range_std = " + config::formatDouble(range_std) + ": must be > 0");
    if (!(bearing_std_deg > 0) || !std::isfinite(bearing_std_deg))
        bad("[simulation] bearing_std_deg = " + config::formatDouble(bearing_std_deg) + ": must be > 0");
    const auto names = trueNames().all();
    const motion::NoiseTable& truth = odometryTruth() ? static_cast<const motion::NoiseTable&>(true_odometry) : true_motion;
    for (size_t i = 0; i < names.size(); ++i)
    {
        const double x = truth.value(i);
        if (!std::isfinite(x) || !paramBounds(names[i]).contains(x))
            bad("[true_motion] " + names[i] + " = " + config::formatDouble(x) + ": " + paramBounds(names[i]).describe());
    }
    for (const auto& c : changes)
    {
        const std::string what = "[changes] " + c.key + " = " + c.text() + ": ";
        if (c.step < 1 || c.step > steps) bad(what + "STEP must be in [1, " + std::to_string(steps) + "]");
        if (!std::isfinite(c.a) || !std::isfinite(c.b)) bad(what + "values must be finite numbers");
        if (c.kind == Change::Kind::Set &&
            (std::find(names.begin(), names.end(), c.param) == names.end() || !paramBounds(c.param).contains(c.a)))
            bad(what + "unknown parameter or value out of bounds");
        if (c.kind == Change::Kind::RangeStd && !(c.a > 0)) bad(what + "range_std must be > 0");
        if (c.kind == Change::Kind::BearingStd && !(c.a > 0)) bad(what + "bearing_std must be > 0");
        if (c.kind == Change::Kind::BearingStd && sensor != Sensor::RangeBearing)
            bad(what + "a bearing change needs [simulation] sensor = range_bearing");
        if (odometryTruth() && (c.kind == Change::Kind::DriftAdditive || c.kind == Change::Kind::DriftMultiplicative))
            bad(what + "drifts are velocity-model changes ([true_motion] model = odometry)");
    }
    if (controls.profile == ControlProfile::Piecewise && (controls.segments.empty() || controls.segments[0].step != 1))
        bad("[controls] segments: the first segment must start at STEP 1");
    if (controls.profile == ControlProfile::Sinusoidal && (!(controls.period_v > 0) || !(controls.period_w > 0)))
        bad("[controls] period_v, period_w: must be > 0");
    if (controls.profile == ControlProfile::Survey)
    {
        if (!controls.survey_path) bad("[controls] profile = survey: no plan (call setSurvey())");
        if (steps < controls.survey_path->steps(dt))
            bad("[simulation] steps = " + std::to_string(steps) + ": the survey plan takes " +
                std::to_string(controls.survey_path->steps(dt)) + " steps");
    }
}

void SimConfig::toIni(config::IniWriter& out) const
{
    out.set(kSimulation, "steps", steps);
    out.set(kSimulation, "dt", dt);
    out.set(kSimulation, "world_size_x", world_size_x);
    out.set(kSimulation, "world_size_y", world_size_y);
    std::string lm;
    for (double x : landmarks) lm += (lm.empty() ? "" : " ") + config::formatDouble(x);
    out.set(kSimulation, "landmarks", lm);
    out.set(kSimulation, "initial_pose", initial_pose == InitialPose::Fixed ? "fixed" : "uniform");
    if (initial_pose == InitialPose::Fixed)
    {
        out.set(kSimulation, "initial_x", initial_x);
        out.set(kSimulation, "initial_y", initial_y);
        out.set(kSimulation, "initial_yaw_deg", initial_yaw_deg);
    }
    out.set(kSimulation, "range_std", range_std);
    out.set(kSimulation, "max_range", max_range);
    if (sensor == Sensor::RangeBearing)
    {
        out.set(kSimulation, "sensor", "range_bearing");
        out.set(kSimulation, "bearing_std_deg", bearing_std_deg);
    }
    out.set(kSimulation, "seed", static_cast<long long>(seed));

    out.set(kTrueMotion, "model", odometryTruth() ? "odometry" : "velocity");
    if (odometryTruth())
        true_odometry.toIni(out, kTrueMotion);
    else
        true_motion.toIni(out, kTrueMotion);

    for (const auto& ch : changes) out.set(kChanges, ch.key, ch.text());

    out.set(kControls, "profile", profileName(controls.profile));
    switch (controls.profile)
    {
        case ControlProfile::Constant:
            out.set(kControls, "v", controls.v);
            out.set(kControls, "w", controls.w);
            break;
        case ControlProfile::Piecewise:
        {
            std::string s;
            for (const auto& seg : controls.segments)
                s += (s.empty() ? "" : "  ") + std::to_string(seg.step) + " " + config::formatDouble(seg.v) +
                     " " + config::formatDouble(seg.w);
            out.set(kControls, "segments", s);
            break;
        }
        case ControlProfile::Sinusoidal:
            out.set(kControls, "v", controls.v);
            out.set(kControls, "w", controls.w);
            out.set(kControls, "amp_v", controls.amp_v);
            out.set(kControls, "period_v", controls.period_v);
            out.set(kControls, "amp_w", controls.amp_w);
            out.set(kControls, "period_w", controls.period_w);
            break;
        case ControlProfile::Survey:
        {
            const auto& p = controls.survey;
            out.set(kControls, "v", p.v);
            out.set(kControls, "survey_lines", p.lines);
            out.set(kControls, "survey_line_length_m", p.line_length_m);
            out.set(kControls, "survey_spacing_m", p.spacing_m);
            out.set(kControls, "survey_turn_radius_m", p.turn_radius_m);
            out.set(kControls, "survey_passes", p.passes);
            out.set(kControls, "survey_pass_offset_m", p.pass_offset_m);
            out.set(kControls, "survey_tie_lines", p.tie_lines);
            break;
        }
    }
}

}  // namespace amm::sim
