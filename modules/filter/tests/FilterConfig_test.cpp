// [filter]: INI round trip, strict reading, and validate()'s messages.
#include "amm/filter/FilterConfig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "amm/config/IniReader.h"
#include "amm/filter/ParticleFilter.h"
#include "amm/motion/VelocityModel.h"

using namespace amm;
using filter::FilterConfig;

namespace
{
std::string what(const std::function<void()>& f)
{
    try
    {
        f();
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "(no InputError)";
}
}  // namespace

TEST(FilterConfig, IniRoundTrip)
{
    FilterConfig c;
    c.particles = 1234;
    c.resample_beta = 0.25;
    c.resampling = filter::Resampling::Residual;
    c.init = FilterConfig::Init::Gaussian;
    c.init_x_min_m = -10;
    c.init_x_max_m = 10.5;
    c.init_y_min_m = -3;
    c.init_y_max_m = 1.0 / 3.0;
    c.init_x_m = 1;
    c.init_y_m = 2;
    c.init_yaw_deg = -45;
    c.init_std_xy_m = 0.5;
    c.init_std_yaw_deg = 7;
    c.proposal_inflation_vw = 4;
    c.proposal_inflation_g = 25;
    c.proposal_mixture = 0.3;
    c.keep_history = false;
    config::IniWriter w;
    c.toIni(w, "pf");
    auto ini = config::IniReader::fromText(w.str(), "mem.ini");
    FilterConfig d;
    d.fromIni(ini, "pf");
    ini.checkUnknown();
    EXPECT_EQ(d.particles, 1234u);
    EXPECT_EQ(d.resample_beta, 0.25);
    EXPECT_EQ(d.resampling, filter::Resampling::Residual);
    EXPECT_EQ(d.init, FilterConfig::Init::Gaussian);
    EXPECT_EQ(d.init_x_min_m, -10);
    EXPECT_EQ(d.init_x_max_m, 10.5);
    EXPECT_EQ(d.init_y_min_m, -3);
    EXPECT_EQ(d.init_y_max_m, 1.0 / 3.0);
    EXPECT_EQ(d.init_x_m, 1);
    EXPECT_EQ(d.init_y_m, 2);
    EXPECT_EQ(d.init_yaw_deg, -45);
    EXPECT_EQ(d.init_std_xy_m, 0.5);
    EXPECT_EQ(d.init_std_yaw_deg, 7);
    EXPECT_EQ(d.proposal_inflation_vw, 4);
    EXPECT_EQ(d.proposal_inflation_g, 25);
    EXPECT_EQ(d.proposal_mixture, 0.3);
    EXPECT_FALSE(d.keep_history);
    EXPECT_NO_THROW(FilterConfig{}.validate());
}

TEST(FilterConfig, ValidateNamesWhereSectionKeyValueAndBound)
{
    FilterConfig c;
    c.particles = 0;
    EXPECT_EQ(what([&] { c.validate("run.ini"); }),
              "run.ini: [filter] particles = 0: must be >= 1 and <= 10000000");
    c = FilterConfig{};
    c.resample_beta = 0;
    EXPECT_EQ(what([&] { c.validate("where", "pf"); }), "where: [pf] resample_beta = 0: must be in (0, 1]");
    c = FilterConfig{};
    c.init_x_max_m = c.init_x_min_m;
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] init_x_max_m = 0: must be > init_x_min_m");
    c = FilterConfig{};
    c.init_y_max_m = -1;
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] init_y_max_m = -1: must be > init_y_min_m");
    c = FilterConfig{};
    c.init_std_xy_m = -0.5;
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] init_std_xy_m = -0.5: must be >= 0");
    c = FilterConfig{};
    c.proposal_inflation_vw = 0.5;
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] proposal_inflation_vw = 0.5: must be in [1, 100]");
    c = FilterConfig{};
    c.proposal_inflation_g = 2e4;
    EXPECT_EQ(what([&] { c.validate(); }),
              "FilterConfig: [filter] proposal_inflation_g = 20000: must be in [1, 10000]");
    c = FilterConfig{};
    c.proposal_mixture = 1.5;
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] proposal_mixture = 1.5: must be in [0, 1]");
    c = FilterConfig{};
    c.init_x_m = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(what([&] { c.validate(); }), "FilterConfig: [filter] init_x_m = nan: expected a finite number");
    // The filter refuses an invalid configuration at construction.
    c = FilterConfig{};
    c.particles = 0;
    EXPECT_THROW(filter::ParticleFilter<motion::VelocityModel>(c, motion::VelocityNoise{}, 1), InputError);
}

TEST(FilterConfig, StrictReadingQuotesTheFile)
{
    auto beta = config::IniReader::fromText("[filter]\nresample_beta = 0.0\n", "ini/x.ini");
    FilterConfig c;
    EXPECT_EQ(what([&] { c.fromIni(beta); }), "ini/x.ini: [filter] resample_beta = 0.0: must be in (0, 1]");
    auto neg = config::IniReader::fromText("[filter]\nparticles = -5\n", "ini/x.ini");
    EXPECT_EQ(what([&] { c.fromIni(neg); }), "ini/x.ini: [filter] particles = -5: must be >= 1 and <= 10000000");
    auto junk = config::IniReader::fromText("[filter]\nparticles = 50x\n", "ini/x.ini");
    EXPECT_EQ(what([&] { c.fromIni(junk); }), "ini/x.ini: [filter] particles = 50x: expected an integer");
    auto scheme = config::IniReader::fromText("[filter]\nresampling = best\n", "ini/x.ini");
    EXPECT_EQ(what([&] { c.fromIni(scheme); }),
              "ini/x.ini: [filter] resampling = best: must be one of: systematic, stratified, residual, multinomial");
    // The range and bearing keys moved to [sensors] (sensors::RangeSensorConfig):
    // in [filter] they are unknown keys.
    auto moved = config::IniReader::fromText("[filter]\nparticles = 100\nrange_std_m = 2\n", "ini/old.ini");
    FilterConfig d;
    d.fromIni(moved);
    EXPECT_EQ(d.particles, 100u);
    const std::string m = what([&] { moved.checkUnknown(); });
    EXPECT_NE(m.find("range_std_m"), std::string::npos) << m;
    EXPECT_NE(m.find("ini/old.ini"), std::string::npos) << m;
}

TEST(FilterConfig, FailedFromIniLeavesTheConfigUnchanged)
{
    // A rejected value must not stay in the struct: the next fromIni of a
    // valid file that does not set the key would fail with
    // "[filter] particles = 0" (found while porting the tests).
    FilterConfig c;
    auto zero = config::IniReader::fromText("[filter]\nparticles = 0\n", "ini/x.ini");
    EXPECT_THROW(c.fromIni(zero), InputError);
    EXPECT_EQ(c.particles, FilterConfig{}.particles);
    auto other = config::IniReader::fromText("[filter]\nresample_beta = 0.7\n", "ini/y.ini");
    EXPECT_EQ(what([&] { c.fromIni(other); }), "(no InputError)");
}
