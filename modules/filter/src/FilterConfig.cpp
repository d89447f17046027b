#include "amm/filter/FilterConfig.h"

#include "amm/config/IniReader.h"

namespace amm::filter
{
void FilterConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const FilterConfig before = *this;
    try
    {
        ini.claimSection(s);
        particles = static_cast<size_t>(ini.getInt(s, "particles", static_cast<long long>(particles)));
        resample_beta = ini.getDouble(s, "resample_beta", resample_beta);
        resampling = ini.getEnum(s, "resampling", resampling,
                                 {{"systematic", Resampling::Systematic},
                                  {"stratified", Resampling::Stratified},
                                  {"residual", Resampling::Residual},
                                  {"multinomial", Resampling::Multinomial}});
        init = ini.getEnum(s, "init", init, {{"uniform", Init::Uniform}, {"gaussian", Init::Gaussian}});
        init_x_min_m = ini.getDouble(s, "init_x_min_m", init_x_min_m);
        init_x_max_m = ini.getDouble(s, "init_x_max_m", init_x_max_m);
        init_y_min_m = ini.getDouble(s, "init_y_min_m", init_y_min_m);
        init_y_max_m = ini.getDouble(s, "init_y_max_m", init_y_max_m);
        init_x_m = ini.getDouble(s, "init_x_m", init_x_m);
        init_y_m = ini.getDouble(s, "init_y_m", init_y_m);
        init_yaw_deg = ini.getDouble(s, "init_yaw_deg", init_yaw_deg);
        init_std_xy_m = ini.getDouble(s, "init_std_xy_m", init_std_xy_m);
        init_std_yaw_deg = ini.getDouble(s, "init_std_yaw_deg", init_std_yaw_deg);
        proposal_inflation_vw = ini.getDouble(s, "proposal_inflation_vw", proposal_inflation_vw);
        proposal_inflation_g = ini.getDouble(s, "proposal_inflation_g", proposal_inflation_g);
        proposal_mixture = ini.getDouble(s, "proposal_mixture", proposal_mixture);
        keep_history = ini.getBool(s, "keep_history", keep_history);
        threads = static_cast<size_t>(ini.getInt(s, "threads", static_cast<long long>(threads)));
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void FilterConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    using config::Bounds;
    const config::FieldCheck check(where, s, ini);
    check.range("particles", static_cast<long long>(particles), 1, 10'000'000);
    check.range("resample_beta", resample_beta, Bounds::openClosed(0, 1));
    for (const auto& [key, v] : {std::pair{"init_x_min_m", init_x_min_m}, {"init_x_max_m", init_x_max_m},
                                 {"init_y_min_m", init_y_min_m}, {"init_y_max_m", init_y_max_m},
                                 {"init_x_m", init_x_m}, {"init_y_m", init_y_m}, {"init_yaw_deg", init_yaw_deg}})
        check.range(key, v, Bounds::any());
    check.that(init_x_max_m > init_x_min_m, "init_x_max_m", config::formatDouble(init_x_max_m), "must be > init_x_min_m");
    check.that(init_y_max_m > init_y_min_m, "init_y_max_m", config::formatDouble(init_y_max_m), "must be > init_y_min_m");
    check.range("init_std_xy_m", init_std_xy_m, Bounds::ge(0));
    check.range("init_std_yaw_deg", init_std_yaw_deg, Bounds::ge(0));
    check.range("proposal_inflation_vw", proposal_inflation_vw, Bounds::closed(1, 100));
    check.range("proposal_inflation_g", proposal_inflation_g, Bounds::closed(1, 1e4));
    check.range("proposal_mixture", proposal_mixture, Bounds::closed(0, 1));
    check.range("threads", static_cast<long long>(threads), 1, 256);
}

void FilterConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "particles", particles);
    o.set(s, "resample_beta", resample_beta);
    o.set(s, "resampling", resamplingName(resampling));
    o.set(s, "init", init == Init::Uniform ? "uniform" : "gaussian");
    o.set(s, "init_x_min_m", init_x_min_m);
    o.set(s, "init_x_max_m", init_x_max_m);
    o.set(s, "init_y_min_m", init_y_min_m);
    o.set(s, "init_y_max_m", init_y_max_m);
    o.set(s, "init_x_m", init_x_m);
    o.set(s, "init_y_m", init_y_m);
    o.set(s, "init_yaw_deg", init_yaw_deg);
    o.set(s, "init_std_xy_m", init_std_xy_m);
    o.set(s, "init_std_yaw_deg", init_std_yaw_deg);
    o.set(s, "proposal_inflation_vw", proposal_inflation_vw);
    o.set(s, "proposal_inflation_g", proposal_inflation_g);
    o.set(s, "proposal_mixture", proposal_mixture);
    o.set(s, "keep_history", keep_history);
    o.set(s, "threads", threads);
}

}  // namespace amm::filter
