#include "amm/sonar/SonarSimulator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/Simulator.h"
#include "amm/sonar/CObservationSideScan.h"

namespace amm::sonar
{
namespace
{
/// A deterministic hash of (a, i, j) for the seabed's value noise (not a
/// random stream: the same cell always gets the same value).
uint64_t hash3(uint64_t a, int64_t i, int64_t j)
{
    uint64_t z = a ^ (uint64_t(i) * 0x9E3779B97F4A7C15ULL) ^ (uint64_t(j) * 0xC2B2AE3D27D4EB4FULL);
    z += 0x9E3779B97F4A7C15ULL;  // splitmix64 finaliser
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
/// Sub-streams of the side-scan simulator (core/Random.h, Stream::SonarSimulation).
enum SonarSubStream : uint64_t
{
    kSeabedStream = 0,
    kPingStream = 1,
    kDvlStream = 2
};
}  // namespace

// ---------------------------------------------------------------- config
void SonarSimConfig::fromIni(config::IniReader& ini)
{
    const std::string s = kSection;
    ini.claimSection(s);
    pings_per_step = static_cast<int>(ini.getInt(s, "pings_per_step", pings_per_step, 8, 10000));
    slant_range_m = ini.getDouble(s, "slant_range_m", slant_range_m, config::Bounds::gt(0));
    samples_per_side = static_cast<int>(ini.getInt(s, "samples_per_side", samples_per_side, 16, 65536));
    altitude_m = ini.getDouble(s, "altitude_m", altitude_m, config::Bounds::gt(0));
    speckle_looks = ini.getDouble(s, "speckle_looks", speckle_looks, config::Bounds::ge(0));
    noise_floor = ini.getDouble(s, "noise_floor", noise_floor, config::Bounds::ge(0));
    sediment_contrast = ini.getDouble(s, "sediment_contrast", sediment_contrast, config::Bounds::closed(0, 0.9));
    sediment_scale_m = ini.getDouble(s, "sediment_scale_m", sediment_scale_m, config::Bounds::gt(0));
    feature_density = ini.getDouble(s, "feature_density", feature_density, config::Bounds::closed(0, 100));
    feature_radius_min_m = ini.getDouble(s, "feature_radius_min_m", feature_radius_min_m, config::Bounds::gt(0));
    feature_radius_max_m = ini.getDouble(s, "feature_radius_max_m", feature_radius_max_m, config::Bounds::gt(0));
    feature_height_ratio = ini.getDouble(s, "feature_height_ratio", feature_height_ratio, config::Bounds::ge(0));
    feature_gain = ini.getDouble(s, "feature_gain", feature_gain, config::Bounds::ge(1));
    patch_density = ini.getDouble(s, "patch_density", patch_density, config::Bounds::closed(0, 100));
    patch_radius_min_m = ini.getDouble(s, "patch_radius_min_m", patch_radius_min_m, config::Bounds::gt(0));
    patch_radius_max_m = ini.getDouble(s, "patch_radius_max_m", patch_radius_max_m, config::Bounds::gt(0));
    patch_gain_min = ini.getDouble(s, "patch_gain_min", patch_gain_min, config::Bounds::gt(0));
    patch_gain_max = ini.getDouble(s, "patch_gain_max", patch_gain_max, config::Bounds::gt(0));
    target_density = ini.getDouble(s, "target_density", target_density, config::Bounds::closed(0, 100));
    target_length_min_m = ini.getDouble(s, "target_length_min_m", target_length_min_m, config::Bounds::gt(0));
    target_length_max_m = ini.getDouble(s, "target_length_max_m", target_length_max_m, config::Bounds::gt(0));
    target_width_min_m = ini.getDouble(s, "target_width_min_m", target_width_min_m, config::Bounds::gt(0));
    target_width_max_m = ini.getDouble(s, "target_width_max_m", target_width_max_m, config::Bounds::gt(0));
    target_height_m = ini.getDouble(s, "target_height_m", target_height_m, config::Bounds::ge(0));
    target_gain = ini.getDouble(s, "target_gain", target_gain, config::Bounds::ge(1));
    noise_line_probability =
        ini.getDouble(s, "noise_line_probability", noise_line_probability, config::Bounds::closed(0, 1));
    noise_line_level = ini.getDouble(s, "noise_line_level", noise_line_level, config::Bounds::gt(0));
    intensity_scale = ini.getDouble(s, "intensity_scale", intensity_scale, config::Bounds::gt(0));
    dvl_std_v = ini.getDouble(s, "dvl_std_v", dvl_std_v, config::Bounds::ge(0));
    dvl_std_w = ini.getDouble(s, "dvl_std_w", dvl_std_w, config::Bounds::ge(0));
    dvl_changes = ini.getDoubleList(s, "dvl_changes", dvl_changes);
    try
    {
        validate(ini.name() + ": [" + s + "]");
    }
    catch (const InputError&)
    {
        throw;
    }
}

void SonarSimConfig::validate(const std::string& where) const
{
    auto fail = [&](const std::string& w) { throw InputError(where + " " + w); };
    if (!(altitude_m < slant_range_m)) fail("altitude_m = " + config::formatDouble(altitude_m) + ": must be < slant_range_m");
    if (!(feature_radius_min_m <= feature_radius_max_m))
        fail("feature_radius_min_m = " + config::formatDouble(feature_radius_min_m) + ": must be <= feature_radius_max_m");
    if (pings_per_step < 8) fail("pings_per_step: must be >= 8");
    if (!(patch_radius_min_m <= patch_radius_max_m))
        fail("patch_radius_min_m = " + config::formatDouble(patch_radius_min_m) + ": must be <= patch_radius_max_m");
    if (!(patch_gain_min <= patch_gain_max))
        fail("patch_gain_min = " + config::formatDouble(patch_gain_min) + ": must be <= patch_gain_max");
    if (!(target_length_min_m <= target_length_max_m))
        fail("target_length_min_m = " + config::formatDouble(target_length_min_m) + ": must be <= target_length_max_m");
    if (!(target_width_min_m <= target_width_max_m))
        fail("target_width_min_m = " + config::formatDouble(target_width_min_m) + ": must be <= target_width_max_m");
    if (dvl_changes.size() % 3 != 0)
        fail("dvl_changes: expected triples STEP STD_V STD_W");
    double last = 0;
    for (size_t i = 0; i < dvl_changes.size(); i += 3)
    {
        const double st = dvl_changes[i];
        if (!(st >= 1) || st != std::floor(st) || st <= last)
            fail("dvl_changes = … " + config::formatDouble(st) + " …: STEP must be an integer >= 1, increasing");
        if (!(dvl_changes[i + 1] >= 0) || !(dvl_changes[i + 2] >= 0)) fail("dvl_changes: STD_V, STD_W must be >= 0");
        last = st;
    }
}

void SonarSimConfig::toIni(config::IniWriter& out) const
{
    const std::string s = kSection;
    out.set(s, "pings_per_step", pings_per_step);
    out.set(s, "slant_range_m", slant_range_m);
    out.set(s, "samples_per_side", samples_per_side);
    out.set(s, "altitude_m", altitude_m);
    out.set(s, "speckle_looks", speckle_looks);
    out.set(s, "noise_floor", noise_floor);
    out.set(s, "sediment_contrast", sediment_contrast);
    out.set(s, "sediment_scale_m", sediment_scale_m);
    out.set(s, "feature_density", feature_density);
    out.set(s, "feature_radius_min_m", feature_radius_min_m);
    out.set(s, "feature_radius_max_m", feature_radius_max_m);
    out.set(s, "feature_height_ratio", feature_height_ratio);
    out.set(s, "feature_gain", feature_gain);
    out.set(s, "patch_density", patch_density);
    out.set(s, "patch_radius_min_m", patch_radius_min_m);
    out.set(s, "patch_radius_max_m", patch_radius_max_m);
    out.set(s, "patch_gain_min", patch_gain_min);
    out.set(s, "patch_gain_max", patch_gain_max);
    out.set(s, "target_density", target_density);
    out.set(s, "target_length_min_m", target_length_min_m);
    out.set(s, "target_length_max_m", target_length_max_m);
    out.set(s, "target_width_min_m", target_width_min_m);
    out.set(s, "target_width_max_m", target_width_max_m);
    out.set(s, "target_height_m", target_height_m);
    out.set(s, "target_gain", target_gain);
    out.set(s, "noise_line_probability", noise_line_probability);
    out.set(s, "noise_line_level", noise_line_level);
    out.set(s, "intensity_scale", intensity_scale);
    out.set(s, "dvl_std_v", dvl_std_v);
    out.set(s, "dvl_std_w", dvl_std_w);
    std::string ch;
    for (double x : dvl_changes) ch += (ch.empty() ? "" : " ") + config::formatDouble(x);
    out.set(s, "dvl_changes", ch);
}

std::pair<double, double> SonarSimConfig::dvlStd(int k) const
{
    std::pair<double, double> r{dvl_std_v, dvl_std_w};
    for (size_t i = 0; i + 2 < dvl_changes.size(); i += 3)
        if (k >= dvl_changes[i]) r = {dvl_changes[i + 1], dvl_changes[i + 2]};
    return r;
}

// ---------------------------------------------------------------- seabed
Seabed::Seabed(const SonarSimConfig& cfg, uint64_t seed, double xmin, double ymin, double xmax, double ymax)
    : cfg_(cfg), seed_(seed)
{
    Rng s = Rng::stream(seed, Stream::SonarSimulation, kSeabedStream);
    const double area = (xmax - xmin) * (ymax - ymin);
    // Poisson count by a normal approximation for large means, exact otherwise.
    auto poisson = [&](double density) {
        const double mean = density * area / 100.0;
        size_t n = 0;
        if (mean > 50)
            n = static_cast<size_t>(std::max(0.0, std::round(mean + std::sqrt(mean) * s.gaussian())));
        else
        {
            const double L = std::exp(-mean);
            double p = 1;
            while ((p *= s.uniform()) > L) ++n;
        }
        return n;
    };
    const size_t n = poisson(cfg.feature_density);
    for (size_t i = 0; i < n; ++i)
    {
        SeabedFeature f;
        f.x = xmin + s.uniform() * (xmax - xmin);
        f.y = ymin + s.uniform() * (ymax - ymin);
        const double r = cfg.feature_radius_min_m + s.uniform() * (cfg.feature_radius_max_m - cfg.feature_radius_min_m);
        const double aspect = 1 + 1.5 * s.uniform();
        f.a = r * std::sqrt(aspect);
        f.b = r / std::sqrt(aspect);
        const double th = kPi * s.uniform();
        f.cos_t = std::cos(th);
        f.sin_t = std::sin(th);
        f.height = cfg.feature_height_ratio * r;
        f.gain = cfg.feature_gain * (0.5 + 0.5 * s.uniform());
        features_.push_back(f);
    }
    // Patches and targets are drawn after the rocks, from the same stream, so
    // a seabed without them has the same rocks as before they existed.
    const size_t np = cfg.patch_density > 0 ? poisson(cfg.patch_density) : 0;
    for (size_t i = 0; i < np; ++i)
    {
        SeabedFeature f;
        f.kind = SeabedFeature::Kind::Patch;
        f.x = xmin + s.uniform() * (xmax - xmin);
        f.y = ymin + s.uniform() * (ymax - ymin);
        f.a = f.b = cfg.patch_radius_min_m + s.uniform() * (cfg.patch_radius_max_m - cfg.patch_radius_min_m);
        const double th = 2 * kPi * s.uniform();
        f.cos_t = std::cos(th);
        f.sin_t = std::sin(th);
        for (int m = 0; m < 3; ++m) f.lobe_amp[m] = 0.2 * s.uniform(), f.lobe_phase[m] = 2 * kPi * s.uniform();
        f.gain = std::exp(std::log(cfg.patch_gain_min) + s.uniform() * (std::log(cfg.patch_gain_max) - std::log(cfg.patch_gain_min)));
        features_.push_back(f);
    }
    const size_t nt = cfg.target_density > 0 ? poisson(cfg.target_density) : 0;
    for (size_t i = 0; i < nt; ++i)
    {
        SeabedFeature f;
        f.kind = SeabedFeature::Kind::Target;
        f.x = xmin + s.uniform() * (xmax - xmin);
        f.y = ymin + s.uniform() * (ymax - ymin);
        f.a = 0.5 * (cfg.target_length_min_m + s.uniform() * (cfg.target_length_max_m - cfg.target_length_min_m));
        f.b = 0.5 * (cfg.target_width_min_m + s.uniform() * (cfg.target_width_max_m - cfg.target_width_min_m));
        f.b = std::min(f.b, f.a);
        const double th = kPi * s.uniform();
        f.cos_t = std::cos(th);
        f.sin_t = std::sin(th);
        f.height = cfg.target_height_m;
        f.gain = cfg.target_gain;
        features_.push_back(f);
    }
    gx0_ = xmin - 5;
    gy0_ = ymin - 5;
    gnx_ = static_cast<int>(std::ceil((xmax - xmin + 10) / cell_)) + 1;
    gny_ = static_cast<int>(std::ceil((ymax - ymin + 10) / cell_)) + 1;
    grid_.assign(size_t(gnx_) * gny_, {});
    for (size_t i = 0; i < features_.size(); ++i) index(i);
}

void Seabed::addFeature(const SeabedFeature& f)
{
    features_.push_back(f);
    index(features_.size() - 1);
}

void Seabed::index(size_t i)
{
    const auto& f = features_[i];
    const double r = std::max(f.a, f.b) * (f.kind == SeabedFeature::Kind::Patch ? 1.6 : 1.0) *
                     (f.kind == SeabedFeature::Kind::Target ? std::sqrt(2.0) : 1.0);
    const int cx0 = std::clamp(int(std::floor((f.x - r - gx0_) / cell_)), 0, gnx_ - 1);
    const int cx1 = std::clamp(int(std::floor((f.x + r - gx0_) / cell_)), 0, gnx_ - 1);
    const int cy0 = std::clamp(int(std::floor((f.y - r - gy0_) / cell_)), 0, gny_ - 1);
    const int cy1 = std::clamp(int(std::floor((f.y + r - gy0_) / cell_)), 0, gny_ - 1);
    for (int cx = cx0; cx <= cx1; ++cx)
        for (int cy = cy0; cy <= cy1; ++cy) grid_[size_t(cx) * gny_ + cy].push_back(static_cast<int>(i));
}

double Seabed::valueNoise(double x, double y, double scale, uint64_t salt) const
{
    const double fx = x / scale, fy = y / scale;
    const double ix = std::floor(fx), iy = std::floor(fy);
    double tx = fx - ix, ty = fy - iy;
    tx = tx * tx * (3 - 2 * tx);
    ty = ty * ty * (3 - 2 * ty);
    const int64_t i = static_cast<int64_t>(ix), j = static_cast<int64_t>(iy);
    auto v = [&](int64_t a, int64_t b) { return (hash3(seed_ ^ salt, a, b) >> 11) * (2.0 / 9007199254740992.0) - 1.0; };
    const double v00 = v(i, j), v10 = v(i + 1, j), v01 = v(i, j + 1), v11 = v(i + 1, j + 1);
    return (1 - ty) * ((1 - tx) * v00 + tx * v10) + ty * ((1 - tx) * v01 + tx * v11);
}

void Seabed::sample(double x, double y, double& refl, double& height) const
{
    const double n = 0.7 * valueNoise(x, y, cfg_.sediment_scale_m, 0x11) +
                     0.3 * valueNoise(x, y, cfg_.sediment_scale_m / 4, 0x22);
    refl = 1 + cfg_.sediment_contrast * n;
    height = 0;
    const int cx = int(std::floor((x - gx0_) / cell_)), cy = int(std::floor((y - gy0_) / cell_));
    if (cx < 0 || cy < 0 || cx >= gnx_ || cy >= gny_) return;
    const auto& cell = grid_[size_t(cx) * gny_ + cy];
    // Flat patches change the sediment first; objects standing on it override.
    for (const int i : cell)
    {
        const auto& f = features_[i];
        if (f.kind != SeabedFeature::Kind::Patch) continue;
        const double dx = x - f.x, dy = y - f.y;
        const double r2 = dx * dx + dy * dy;
        if (r2 > std::pow(1.6 * f.a, 2)) continue;
        const double p = dx * f.cos_t + dy * f.sin_t, q = -dx * f.sin_t + dy * f.cos_t;
        const double phi = std::atan2(q, p);
        double rb = 1;
        for (int m = 0; m < 3; ++m) rb += f.lobe_amp[m] * std::cos((m + 2) * phi + f.lobe_phase[m]);
        if (r2 < std::pow(f.a * rb, 2)) refl *= f.gain;
    }
    const double sediment = refl;
    for (const int i : cell)
    {
        const auto& f = features_[i];
        if (f.kind == SeabedFeature::Kind::Patch) continue;
        const double dx = x - f.x, dy = y - f.y;
        const double p = (dx * f.cos_t + dy * f.sin_t) / f.a, q = (-dx * f.sin_t + dy * f.cos_t) / f.b;
        double h = 0;
        if (f.kind == SeabedFeature::Kind::Rock)
        {
            const double d2 = p * p + q * q;
            if (d2 < 1) h = f.height * std::sqrt(1 - d2);
        }
        else if (std::abs(p) < 1 && std::abs(q) < 1)
            h = f.height;
        if (h > height)
        {
            height = h;
            refl = f.gain * (0.8 + 0.2 * sediment);
        }
    }
}

// ---------------------------------------------------------------- pings
PingRenderer::PingRenderer(const SonarSimConfig& cfg, const Seabed& seabed, uint64_t seed)
    : cfg_(cfg), seabed_(seabed), s_(Rng::stream(seed, Stream::SonarSimulation, kPingStream))
{
}

double PingRenderer::gaussian() { return s_.gaussian(); }
double PingRenderer::uniform() { return s_.uniform(); }

std::vector<uint16_t> PingRenderer::side(const motion::Pose2& pose, double sign)
{
    const int N = cfg_.samples_per_side;
    const double R = cfg_.slant_range_m, h = cfg_.altitude_m, rs = R / N;
    // Unit vector across track: left (port, sign = +1) or right (starboard, −1).
    const double ux = -std::sin(pose.yaw) * sign, uy = std::cos(pose.yaw) * sign;
    const double gmax = std::sqrt(R * R - h * h);
    const int G = static_cast<int>(std::ceil(gmax / rs)) + 2;
    std::vector<double> ret(G), z(G), rf(G);
    for (int j = 0; j < G; ++j)
    {
        const double g = (j + 0.5) * rs;
        seabed_.sample(pose.x + ux * g, pose.y + uy * g, rf[j], z[j]);
    }
    double minTan = std::numeric_limits<double>::infinity();
    for (int j = 0; j < G; ++j)
    {
        const double g = (j + 0.5) * rs;
        const double tanDep = (h - z[j]) / g;  // depression of the ray to this point
        if (tanDep > minTan + 1e-12)
        {
            ret[j] = 0;  // acoustic shadow
            continue;
        }
        minTan = tanDep;
        const double slope = (z[std::min(j + 1, G - 1)] - z[std::max(j - 1, 0)]) / (2 * rs);
        const double graze = std::atan2(h - z[j], g) + std::atan(slope);
        const double sn = std::max(0.0, std::sin(graze));
        ret[j] = rf[j] * sn * sn / 0.5;  // flat seabed at 45° → reflectivity
    }
    std::vector<uint16_t> row(N);
    for (int i = 0; i < N; ++i)
    {
        const double s = (i + 0.5) * rs;
        double v;
        if (s < h)
            v = 0.05;  // water column: volume reverberation only
        else
        {
            const double g = std::sqrt(s * s - h * h);
            const double f = g / rs - 0.5;
            const int j = std::clamp(static_cast<int>(std::floor(f)), 0, G - 2);
            const double a = std::clamp(f - j, 0.0, 1.0);
            v = (1 - a) * ret[j] + a * ret[j + 1];
        }
        if (cfg_.speckle_looks > 0)
        {
            // Gamma(L, 1/L) as a sum of L exponentials (L rounded up) scaled to mean 1.
            const int L = std::max(1, static_cast<int>(std::ceil(cfg_.speckle_looks)));
            double e = 0;
            for (int l = 0; l < L; ++l)
            {
                double u = uniform();
                while (u <= 0) u = uniform();
                e -= std::log(u);
            }
            v *= e / L;
        }
        v += cfg_.noise_floor * std::abs(gaussian());
        row[i] = static_cast<uint16_t>(std::clamp(std::lround(v * cfg_.intensity_scale), 0L, 65535L));
    }
    return row;
}

SideScanPing PingRenderer::render(const motion::Pose2& pose, double t, double speed_mps)
{
    SideScanPing p;
    p.timestamp = mrpt::Clock::fromDouble(t);
    p.slant_range_m = cfg_.slant_range_m;
    p.altitude_m = cfg_.altitude_m;
    p.has_nav = true;
    p.speed_mps = speed_mps;
    p.heading_rad = motion::wrapToPi(kPi / 2 - pose.yaw);  // compass: clockwise from north (+y)
    p.depth_m = 20;
    p.port = side(pose, +1);
    p.stbd = side(pose, -1);
    if (uniform() < cfg_.noise_line_probability)
    {
        ++noise_lines_;
        const auto lvl = [&] {
            return static_cast<uint16_t>(std::clamp(
                std::lround(cfg_.noise_line_level * (0.8 + 0.4 * uniform()) * cfg_.intensity_scale), 0L, 65535L));
        };
        for (auto& v : p.port) v = lvl();
        for (auto& v : p.stbd) v = lvl();
    }
    return p;
}

// ---------------------------------------------------------------- mission
SonarSimStats addSonar(sim::SimResult& sim, const SonarSimConfig& cfg, uint64_t seed)
{
    cfg.validate("[sonar]");
    SonarSimStats st;
    const size_t T = sim.dataset.steps.size();
    if (sim.truth.size() != T + 1 || sim.true_velocities.size() != T)
        throw InputError("addSonar: simulation result with inconsistent sizes");
    if (!sim.true_bearing_std.empty())
        throw InputError("[simulation] sensor = range_bearing: a [sonar] mission sees sonar landmarks, not "
                         "range-bearing beacons (set sensor = ranges)");
    // Seabed region: the path's bounding box grown by the swath.
    const double swath = std::sqrt(cfg.slant_range_m * cfg.slant_range_m - cfg.altitude_m * cfg.altitude_m) + 5;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : sim.truth)
    {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    const Seabed seabed(cfg, seed, x0 - swath, y0 - swath, x1 + swath, y1 + swath);
    st.features = seabed.features().size();
    PingRenderer renderer(cfg, seabed, seed);
    Rng dvl = Rng::stream(seed, Stream::SonarSimulation, kDvlStream);
    const int K = cfg.pings_per_step;
    for (size_t k = 1; k <= T; ++k)
    {
        auto& step = sim.dataset.steps[k - 1];
        const auto& vel = sim.true_velocities[k - 1];
        auto& u = std::get<motion::VelocityControl>(step.u);
        const double dt = u.dt;
        const double t0 = step.t - dt;
        auto obs = std::make_shared<CObservationSideScan>();
        obs->sensorLabel = "SIDESCAN";
        for (int i = 0; i < K; ++i)
        {
            const double f = double(i + 1) / K;
            const motion::Pose2 pose =
                motion::VelocityModel::propagate(sim.truth[k - 1], motion::Velocities{vel.V, vel.W, 0}, f * dt);
            obs->pings.push_back(renderer.render(pose, t0 + f * dt, std::abs(vel.V)));
        }
        obs->updateTimestamp();
        step.other.push_back(obs);
        step.ranges.clear();
        step.bearings.clear();
        step.range_std_m = 0;
        // DVL reading as the control.
        const auto [sv, sw] = cfg.dvlStd(static_cast<int>(k));
        u.v = vel.V + sv * dvl.gaussian();
        u.w = vel.W + sw * dvl.gaussian();
        // The noise the filter faces.
        auto& p = sim.true_params[k - 1];
        motion::VelocityNoise q = p;
        q.a[0] = {0.0, 0.0, std::max(sv * sv, 1e-12)};
        q.a[1] = {0.0, 0.0, std::max(sw * sw, 1e-12)};
        q.b[0] = q.b[1] = 0.0;
        p = q;
        if (k - 1 < sim.true_drift.size()) sim.true_drift[k - 1] = sim::Drift{};
        ++st.blocks;
        st.pings += K;
    }
    st.noise_lines = renderer.noiseLines();
    return st;
}

}  // namespace amm::sonar
