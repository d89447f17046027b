#include "amm/em/Em.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "amm/config/IniReader.h"

namespace amm::em
{
void EmConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const EmConfig before = *this;
    try
    {
        ini.claimSection(s);
        auto getSize = [&](const char* key, size_t def) {
            return static_cast<size_t>(ini.getInt(s, key, static_cast<long long>(def)));
        };
        every = getSize("every", every);
        window = getSize("window", window);
        lag = getSize("lag", lag);
        iterations = getSize("iterations", iterations);
        overrelax = ini.getDouble(s, "overrelax", overrelax);
        resmooth_every = getSize("resmooth_every", resmooth_every);
        start_step = getSize("start_step", start_step);
        min_steps = getSize("min_steps", min_steps);
        min_observed_steps = getSize("min_observed_steps", min_observed_steps);
        memory = ini.getDouble(s, "memory", memory);
        batch_iterations = getSize("batch_iterations", batch_iterations);
        batch_tolerance = ini.getDouble(s, "batch_tolerance", batch_tolerance);
        batch_burn_in = getSize("batch_burn_in", batch_burn_in);
        batch_information_trajectories = getSize("batch_information_trajectories", batch_information_trajectories);
        step_size = ini.getDouble(s, "step_size", step_size);
        change_detection = ini.getBool(s, "change_detection", change_detection);
        change_inflation = ini.getDouble(s, "change_inflation", change_inflation);
        change_threshold = ini.getDouble(s, "change_threshold", change_threshold);
        change_levels = getSize("change_levels", change_levels);
        change_window = getSize("change_window", change_window);
        change_jump = ini.getBool(s, "change_jump", change_jump);
        learn_range_noise = ini.getBool(s, "learn_range_noise", learn_range_noise);
        range_std_min_m = ini.getDouble(s, "range_std_min_m", range_std_min_m);
        learn_bearing_noise = ini.getBool(s, "learn_bearing_noise", learn_bearing_noise);
        bearing_std_min_deg = ini.getDouble(s, "bearing_std_min_deg", bearing_std_min_deg);
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void EmConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    const config::FieldCheck check(where, s, ini);
    auto size = [&](const char* key, size_t v, long long lo, long long hi) {
        check.range(key, static_cast<long long>(v), lo, hi);
    };
    size("every", every, 1, 1'000'000);
    size("window", window, 1, 1'000'000);
    size("lag", lag, 1, 1'000'000);
    size("iterations", iterations, 1, 1000);
    check.range("overrelax", overrelax, config::Bounds::closed(1.0, 10.0));
    size("resmooth_every", resmooth_every, 0, 1'000'000);
    size("start_step", start_step, 1, 100'000'000);
    size("min_steps", min_steps, 1, 1'000'000);
    check.that(min_steps <= window, "min_steps", std::to_string(min_steps),
               "must be <= window (" + std::to_string(window) + ")");
    size("min_observed_steps", min_observed_steps, 0, 1'000'000);
    check.range("memory", memory, config::Bounds::closedOpen(0.0, 1.0));
    check.that(min_observed_steps <= window + lag, "min_observed_steps", std::to_string(min_observed_steps),
               "must be <= window + lag (" + std::to_string(window + lag) + ")");
    size("batch_iterations", batch_iterations, 1, 10'000);
    check.range("batch_tolerance", batch_tolerance, config::Bounds::gt(0));
    size("batch_burn_in", batch_burn_in, 0, 100'000'000);
    size("batch_information_trajectories", batch_information_trajectories, 0, 100'000);
    check.that(batch_information_trajectories != 1, "batch_information_trajectories", "1",
               "must be 0 (the kept pass's own trajectories) or >= 2 (a covariance over trajectories)");
    check.range("step_size", step_size, config::Bounds::closed(1.0, 3.0));
    check.range("change_inflation", change_inflation, config::Bounds::closed(1.1, 100.0));
    check.range("change_threshold", change_threshold, config::Bounds::gt(0));
    size("change_levels", change_levels, 1, 10);
    size("change_window", change_window, 1, 1'000'000);
    check.range("range_std_min_m", range_std_min_m, config::Bounds::gt(0));
    check.range("bearing_std_min_deg", bearing_std_min_deg, config::Bounds::gt(0));
    check.that(change_window >= min_steps, "change_window", std::to_string(change_window),
               "must be >= min_steps (" + std::to_string(min_steps) + ")");
    check.that(change_window <= window, "change_window", std::to_string(change_window),
               "must be <= window (" + std::to_string(window) + ")");
}

void EmConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "every", every);
    o.set(s, "window", window);
    o.set(s, "lag", lag);
    o.set(s, "iterations", iterations);
    o.set(s, "overrelax", overrelax);
    o.set(s, "resmooth_every", resmooth_every);
    o.set(s, "start_step", start_step);
    o.set(s, "min_steps", min_steps);
    o.set(s, "min_observed_steps", min_observed_steps);
    o.set(s, "memory", memory);
    o.set(s, "batch_iterations", batch_iterations);
    o.set(s, "batch_tolerance", batch_tolerance);
    o.set(s, "batch_burn_in", batch_burn_in);
    o.set(s, "batch_information_trajectories", batch_information_trajectories);
    o.set(s, "step_size", step_size);
    o.set(s, "change_detection", change_detection);
    o.set(s, "change_inflation", change_inflation);
    o.set(s, "change_threshold", change_threshold);
    o.set(s, "change_levels", change_levels);
    o.set(s, "change_window", change_window);
    o.set(s, "change_jump", change_jump);
    o.set(s, "learn_range_noise", learn_range_noise);
    o.set(s, "range_std_min_m", range_std_min_m);
    o.set(s, "learn_bearing_noise", learn_bearing_noise);
    o.set(s, "bearing_std_min_deg", bearing_std_min_deg);
}

motion::NoiseTable overRelax(const motion::NoiseTable& prev, const motion::NoiseTable& next, double omega,
                             double a_min)
{
    if (omega == 1.0) return next;
    motion::NoiseTable r = next;
    for (size_t c = 0; c < motion::kChannels; ++c)
    {
        for (size_t k = 0; k < 3; ++k)
        {
            const double a0 = prev.a[c][k], a1 = next.a[c][k];
            if (a0 > 0 && a1 > 0 && a0 != a1)
                r.a[c][k] = std::max(a_min, std::exp(std::log(a0) + omega * (std::log(a1) - std::log(a0))));
        }
        r.b[c] = prev.b[c] + omega * (next.b[c] - prev.b[c]);
    }
    return r;
}

}  // namespace amm::em
