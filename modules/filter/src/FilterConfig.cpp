#include "amm/filter/FilterConfig.h"

#include "amm/config/IniReader.h"

namespace amm::filter
{
void FilterConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    using config::Bounds;
    ini.claimSection(s);
    particles = static_cast<size_t>(ini.getInt(s, "particles", particles, 1, 10'000'000));
    resample_beta = ini.getDouble(s, "resample_beta", resample_beta, Bounds::openClosed(0, 1));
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
    if (!(init_x_max_m > init_x_min_m))
        ini.fail(s, "init_x_max_m", config::formatDouble(init_x_max_m), "must be > init_x_min_m");
    if (!(init_y_max_m > init_y_min_m))
        ini.fail(s, "init_y_max_m", config::formatDouble(init_y_max_m), "must be > init_y_min_m");
    init_x_m = ini.getDouble(s, "init_x_m", init_x_m);
    init_y_m = ini.getDouble(s, "init_y_m", init_y_m);
    init_yaw_deg = ini.getDouble(s, "init_yaw_deg", init_yaw_deg);
    init_std_xy_m = ini.getDouble(s, "init_std_xy_m", init_std_xy_m, Bounds::ge(0));
    init_std_yaw_deg = ini.getDouble(s, "init_std_yaw_deg", init_std_yaw_deg, Bounds::ge(0));
    proposal_inflation_vw = ini.getDouble(s, "proposal_inflation_vw", proposal_inflation_vw, Bounds::closed(1, 100));
    proposal_inflation_g = ini.getDouble(s, "proposal_inflation_g", proposal_inflation_g, Bounds::closed(1, 1e4));
    proposal_mixture = ini.getDouble(s, "proposal_mixture", proposal_mixture, Bounds::closed(0, 1));
    range_std_m = ini.getDouble(s, "range_std_m", range_std_m, Bounds::gt(0));
    range_std_from_observation = ini.getBool(s, "range_std_from_observation", range_std_from_observation);
    range_outlier_probability =
        ini.getDouble(s, "range_outlier_probability", range_outlier_probability, Bounds{0.0, 1.0, false, true});
    range_outlier_span_m = ini.getDouble(s, "range_outlier_span_m", range_outlier_span_m, Bounds::gt(0));
    bearing_std_deg = ini.getDouble(s, "bearing_std_deg", bearing_std_deg, Bounds::gt(0));
    keep_history = ini.getBool(s, "keep_history", keep_history);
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
    o.set(s, "range_std_m", range_std_m);
    o.set(s, "range_std_from_observation", range_std_from_observation);
    o.set(s, "range_outlier_probability", range_outlier_probability);
    o.set(s, "range_outlier_span_m", range_outlier_span_m);
    o.set(s, "bearing_std_deg", bearing_std_deg);
    o.set(s, "keep_history", keep_history);
}

}  // namespace amm::filter
