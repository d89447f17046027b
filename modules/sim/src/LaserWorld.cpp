#include "amm/sim/LaserWorld.h"

#include <limits>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/core/Math.h"
#include "amm/core/Random.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Rawlog.h"
#include "amm/io/Tum.h"
#include "amm/motion/MrptNoise.h"

namespace amm::sim
{
namespace
{
using Scan = mrpt::obs::CObservation2DRangeScan;

const char* recordedName(LaserWorldConfig::Recorded r)
{
    return r == LaserWorldConfig::Recorded::MrptDefault ? "mrpt_default" : "true_initial";
}

/// The odometry increment of one step toward waypoint (wx, wy) from the true pose.
motion::OdometryControl steer(const motion::Pose2& x, double wx, double wy, const LaserWorldConfig& c, double dt)
{
    const double e = motion::wrapToPi(std::atan2(wy - x.y, wx - x.x) - x.yaw);
    const double maxTurn = c.max_turn_rate_deg_s * kDegToRad * dt;
    const double dphi = std::clamp(e, -maxTurn, maxTurn);
    const double d = c.speed_mps * dt * std::max(0.0, std::cos(e));
    // Through CPose2D, as the rawlog's action stores it (its heading is
    // normalised there), so that loading simulation.rawlog gives exactly this
    // control; dt = 1 as data::loadRawlog gives CActionRobotMovement2D.
    const mrpt::poses::CPose2D p(d * std::cos(dphi / 2), d * std::sin(dphi / 2), dphi);
    return {p.x(), p.y(), p.phi(), 1.0};
}

void applyChange(const Change& c, motion::OdometryNoise& p, double& range_std)
{
    if (c.kind == Change::Kind::Set) p.setValue(*motion::OdometryNoise::names().indexOf(c.param), c.a);
    if (c.kind == Change::Kind::RangeStd) range_std = c.a;
}

/// The scan from true pose x: MRPT's ray tracing, then our range noise.
std::shared_ptr<Scan> scanFrom(const mrpt::maps::COccupancyGridMap2D& grid, const motion::Pose2& x,
                               const LaserWorldConfig& c, double range_std, double t, Rng& rng, LaserSimStats& st)
{
    auto scan = Scan::Create();
    scan->sensorLabel = c.sensor_label;
    scan->timestamp = mrpt::Clock::fromDouble(t);
    scan->aperture = static_cast<float>(c.aperture_deg * kDegToRad);
    scan->maxRange = static_cast<float>(c.max_range_m);
    scan->rightToLeft = true;
    scan->stdError = static_cast<float>(range_std);
    scan->sensorPose = mrpt::poses::CPose3D(c.sensor_x_m, c.sensor_y_m, c.sensor_z_m, c.sensor_yaw_deg * kDegToRad, 0, 0);
    grid.laserScanSimulator(*scan, mrpt::poses::CPose2D(x.x, x.y, x.yaw), static_cast<float>(c.occupancy_threshold),
                            static_cast<size_t>(c.rays), 0.0f, static_cast<unsigned>(c.decimation), 0.0f);
    for (size_t i = 0; i < scan->getScanSize(); ++i)
    {
        const bool traced = i % static_cast<size_t>(c.decimation) == 0;
        if (!traced || !scan->getScanRangeValidity(i))
        {
            scan->setScanRangeValidity(i, false);
            if (!traced) scan->setScanRange(i, 0.0f);
            continue;
        }
        const double r = scan->getScanRange(i) + rng.gaussian(0.0, range_std);
        scan->setScanRange(i, static_cast<float>(std::clamp(r, 0.0, c.max_range_m)));
        ++st.valid_rays;
    }
    st.rays += scan->getScanSize();
    ++st.scans;
    return scan;
}

/// The noise recorded in the rawlog's actions.
motion::MrptMotionOptions recordedOptions(const SimConfig& sim, const LaserWorldConfig& laser, const SimResult& r)
{
    if (laser.recorded_noise == LaserWorldConfig::Recorded::MrptDefault) return {};
    return motion::fitMrpt(sim.true_odometry, data::odometryControls(r.dataset),
                           mrpt::obs::CActionRobotMovement2D::mmGaussian)
        .options;
}
}  // namespace

void LaserWorldConfig::fromIni(config::IniReader& ini, const std::string& s)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const LaserWorldConfig before = *this;
    try
    {
        ini.claimSection(s);
        map_file = ini.getString(s, "map_file", map_file);
        waypoints = ini.getDoubleList(s, "waypoints", waypoints);
        speed_mps = ini.getDouble(s, "speed_mps", speed_mps);
        max_turn_rate_deg_s = ini.getDouble(s, "max_turn_rate_deg_s", max_turn_rate_deg_s);
        waypoint_radius_m = ini.getDouble(s, "waypoint_radius_m", waypoint_radius_m);
        sensor_label = ini.getString(s, "sensor_label", sensor_label);
        rays = ini.getInt32(s, "rays", rays);
        aperture_deg = ini.getDouble(s, "aperture_deg", aperture_deg);
        max_range_m = ini.getDouble(s, "max_range_m", max_range_m);
        range_std_m = ini.getDouble(s, "range_std_m", range_std_m);
        sensor_x_m = ini.getDouble(s, "sensor_x_m", sensor_x_m);
        sensor_y_m = ini.getDouble(s, "sensor_y_m", sensor_y_m);
        sensor_z_m = ini.getDouble(s, "sensor_z_m", sensor_z_m);
        sensor_yaw_deg = ini.getDouble(s, "sensor_yaw_deg", sensor_yaw_deg);
        decimation = ini.getInt32(s, "decimation", decimation);
        occupancy_threshold = ini.getDouble(s, "occupancy_threshold", occupancy_threshold);
        recorded_noise = ini.getEnum<Recorded>(s, "recorded_noise", recorded_noise,
                                               {{"mrpt_default", Recorded::MrptDefault}, {"true_initial", Recorded::TrueInitial}});
        validate(ini.name(), s, &ini);
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void LaserWorldConfig::toIni(config::IniWriter& o, const std::string& s) const
{
    o.set(s, "map_file", map_file);
    std::string w;
    for (double x : waypoints) w += (w.empty() ? "" : " ") + config::formatDouble(x);
    o.set(s, "waypoints", w);
    o.set(s, "speed_mps", speed_mps);
    o.set(s, "max_turn_rate_deg_s", max_turn_rate_deg_s);
    o.set(s, "waypoint_radius_m", waypoint_radius_m);
    o.set(s, "sensor_label", sensor_label);
    o.set(s, "rays", rays);
    o.set(s, "aperture_deg", aperture_deg);
    o.set(s, "max_range_m", max_range_m);
    o.set(s, "range_std_m", range_std_m);
    o.set(s, "sensor_x_m", sensor_x_m);
    o.set(s, "sensor_y_m", sensor_y_m);
    o.set(s, "sensor_z_m", sensor_z_m);
    o.set(s, "sensor_yaw_deg", sensor_yaw_deg);
    o.set(s, "decimation", decimation);
    o.set(s, "occupancy_threshold", occupancy_threshold);
    o.set(s, "recorded_noise", recordedName(recorded_noise));
}

void LaserWorldConfig::validate(const std::string& where, const std::string& s, const config::IniReader* ini) const
{
    using config::Bounds;
    const config::FieldCheck check(where, s, ini);
    check.that(!map_file.empty(), "map_file", "", "required (the grid the scans are drawn on)");
    check.that(waypoints.size() >= 4 && waypoints.size() % 2 == 0, "waypoints", std::to_string(waypoints.size()) + " numbers",
               "expected at least two points x1 y1 x2 y2 …");
    check.range("speed_mps", speed_mps, Bounds::gt(0));
    check.range("max_turn_rate_deg_s", max_turn_rate_deg_s, Bounds::gt(0));
    check.range("waypoint_radius_m", waypoint_radius_m, Bounds::gt(0));
    check.range("rays", static_cast<long long>(rays), 2, 100000);
    check.range("aperture_deg", aperture_deg, Bounds::openClosed(0, 360));
    check.range("max_range_m", max_range_m, Bounds::gt(0));
    check.range("range_std_m", range_std_m, Bounds::ge(0));
    check.range("sensor_x_m", sensor_x_m, Bounds::any());
    check.range("sensor_y_m", sensor_y_m, Bounds::any());
    check.range("sensor_z_m", sensor_z_m, Bounds::any());
    check.range("sensor_yaw_deg", sensor_yaw_deg, Bounds::closed(-360, 360));
    check.range("decimation", static_cast<long long>(decimation), 1, rays);
    check.range("occupancy_threshold", occupancy_threshold, Bounds{0.0, 1.0, true, true});
    for (double x : waypoints) check.range("waypoints", x, Bounds::any());
}

SimResult simulateLaser(const SimConfig& sim, const LaserWorldConfig& laser, std::shared_ptr<const maps::MetricMap> map,
                        uint64_t seed, LaserSimStats* stats)
{
    sim.validate();
    laser.validate();
    const std::string where = sim.source.empty() ? std::string("simulation config") : sim.source;
    if (!sim.odometryTruth())
        throw InputError(where + ": [laser] needs [true_motion] model = odometry (the laser world's robot is driven by its odometry)");
    if (sim.sensor != SimConfig::Sensor::Ranges)
        throw InputError(where + ": [simulation] sensor = range_bearing: the laser world observes laser scans, not landmarks");
    const auto* grid = map ? map->grid() : nullptr;
    if (!grid) throw InputError(where + ": [laser] map_file: the laser world needs an occupancy grid ([MetricMap] occupancyGrid_count = 1)");
    LaserSimStats st;
    SimResult r;
    r.seed = seed;
    r.dataset.source = "laser simulation of " + where;
    Rng motionRng = Rng::stream(seed, Stream::Simulation), rangeRng = Rng::stream(seed, Stream::LaserSimulation);
    const auto& wp = laser.waypoints;
    const size_t nw = wp.size() / 2;
    motion::Pose2 x{wp[0], wp[1], std::atan2(wp[3] - wp[1], wp[2] - wp[0])};
    size_t target = 1;
    r.truth.push_back(x);
    motion::OdometryNoise noise = sim.true_odometry;
    double rangeStd = laser.range_std_m;
    size_t next = 0;
    for (int k = 1; k <= sim.steps; ++k)
    {
        while (next < sim.changes.size() && sim.changes[next].step <= k) applyChange(sim.changes[next++], noise, rangeStd);
        const motion::OdometryControl u = steer(x, wp[2 * target], wp[2 * target + 1], laser, sim.dt);
        x = motion::OdometryModel::compose(x, motion::OdometryModel::sampleIncrement(u, noise, motionRng));
        if (std::hypot(wp[2 * target] - x.x, wp[2 * target + 1] - x.y) < laser.waypoint_radius_m)
        {
            target = (target + 1) % nw;
            if (target == 1) ++st.laps;
        }
        if (!(grid->getPos(static_cast<float>(x.x), static_cast<float>(x.y)) > 0.5f)) ++st.off_free;
        data::Step s;
        s.t = k * sim.dt;
        s.u = u;
        const auto scan = scanFrom(*grid, x, laser, rangeStd, s.t, rangeRng, st);
        s.observations.push_back({scan, static_cast<size_t>(2 * k - 1)});
        s.other.push_back(scan);
        r.dataset.steps.push_back(std::move(s));
        r.truth.push_back(x);
        r.true_odometry.push_back(noise);
        r.true_range_std.push_back(rangeStd);
    }
    // The actions, with the recorded noise (a fit over every increment for true_initial).
    const motion::MrptMotionOptions rec = recordedOptions(sim, laser, r);
    for (auto& s : r.dataset.steps)
    {
        const auto& u = std::get<motion::OdometryControl>(s.u);
        auto a = std::make_shared<mrpt::obs::CActionRobotMovement2D>();
        a->computeFromOdometry(mrpt::poses::CPose2D(u.dx, u.dy, u.dyaw), rec);
        a->timestamp = mrpt::Clock::fromDouble(s.t);
        s.odometry_action = a;
    }
    if (st.off_free)
        log::warn(where + ": the true path left the free cells at " + std::to_string(st.off_free) +
                  " steps (route too close to obstacles, or odometry noise too large)");
    if (stats) *stats = st;
    return r;
}

std::string laserTrueParamsCsvHeader()
{
    std::string h = "step";
    for (const auto& n : motion::OdometryNoise::names().all()) h += "," + n;
    return h + ",range_std";
}

std::string formatLaserTrueParamsCsv(const SimResult& r)
{
    std::string out = laserTrueParamsCsvHeader() + "\n";
    for (size_t i = 0; i < r.true_odometry.size(); ++i)
    {
        out += std::to_string(i + 1);
        for (size_t j = 0; j < 12; ++j) out += "," + config::formatDouble(r.true_odometry[i].value(j));
        out += "," + config::formatDouble(r.true_range_std[i]) + "\n";
    }
    return out;
}

void writeLaserOutputs(const SimConfig& sim, const SimResult& r, const maps::MetricMap& map, io::OutputDir& out)
{
    {
        io::RawlogWriter w(out.stage("simulation.rawlog"));
        for (const auto& s : r.dataset.steps)
        {
            mrpt::obs::CActionCollection acts;
            acts.insert(*s.odometry_action);
            w.write(acts);
            mrpt::obs::CSensoryFrame sf;
            for (const auto& o : s.other) sf.insert(o);
            w.write(sf);
        }
        w.close();
    }
    std::vector<io::TimedPose2> traj;
    for (size_t k = 0; k < r.truth.size(); ++k) traj.push_back({k * sim.dt, r.truth[k].x, r.truth[k].y, r.truth[k].yaw});
    out.write("ground_truth.tum", io::formatTum(traj));
    {
        mrpt::io::CFileGZOutputStream f(out.stage("map.gridmap.gz"));
        mrpt::serialization::archiveFrom(f) << *map.grid();
    }
    out.write("true_params.csv", formatLaserTrueParamsCsv(r));
}

}  // namespace amm::sim
