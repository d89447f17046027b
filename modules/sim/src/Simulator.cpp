#include "amm/sim/Simulator.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationBearingRange.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <cmath>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Rawlog.h"
#include "amm/io/Tum.h"
#include "amm/motion/CActionVelocity.h"

namespace amm::sim
{
namespace
{
/// x at the rawlog's float precision. Through a volatile: GCC 12.2 (Debian 12)
/// at -O2/-O3 drops the rounding when two static_cast<double>(static_cast<float>(…))
/// initialise adjacent fields (its SLP vectorizer: no cvtsd2ss is emitted;
/// -fno-tree-slp-vectorize keeps it), and the loaded rawlog then differs from the dataset.
double asStored(double x)
{
    const volatile float f = static_cast<float>(x);
    return f;
}

void applyChange(const Change& c, motion::VelocityNoise& p, Drift& d, double& range_std, double& bearing_std)
{
    switch (c.kind)
    {
        case Change::Kind::Set: p.setValue(*motion::VelocityNoise::names().indexOf(c.param), c.a); break;
        case Change::Kind::RangeStd: range_std = c.a; break;
        case Change::Kind::BearingStd: bearing_std = c.a; break;
        case Change::Kind::DriftAdditive:
            d.add_V = c.a;
            d.add_W = c.b;
            break;
        case Change::Kind::DriftMultiplicative:
            d.mul_V = c.a;
            d.mul_W = c.b;
            break;
    }
}
}  // namespace

SimResult simulate(const SimConfig& cfg, uint64_t seed)
{
    cfg.validate();
    if (cfg.odometryTruth())
        throw InputError((cfg.source.empty() ? std::string("simulation config") : cfg.source) +
                         ": [true_motion] model = odometry: the thesis world is driven by velocity commands; an "
                         "odometry truth is for the laser world (a [laser] section)");

    SimResult r;
    r.seed = seed;
    r.dataset.source = cfg.source.empty() ? std::string("simulation") : "simulation of " + cfg.source;
    for (size_t i = 0; i < cfg.numLandmarks(); ++i)
        r.map.beacons.push_back({static_cast<int>(i + 1), cfg.landmarks[2 * i], cfg.landmarks[2 * i + 1], 0.0});

    Rng rng = Rng::stream(seed, Stream::Simulation);

    motion::Pose2 x;
    if (cfg.initial_pose == InitialPose::Uniform)
    {
        x.x = rng.uniform(0.0, cfg.world_size_x);
        x.y = rng.uniform(0.0, cfg.world_size_y);
        x.yaw = rng.uniform(-kPi, kPi);
    }
    else
        x = {cfg.initial_x, cfg.initial_y, cfg.initial_yaw_deg * kPi / 180};

    const size_t T = static_cast<size_t>(cfg.steps);
    r.truth.reserve(T + 1);
    r.truth.push_back(x);
    r.dataset.steps.reserve(T);
    r.true_params.reserve(T);
    r.true_drift.reserve(T);
    r.true_range_std.reserve(T);
    r.true_velocities.reserve(T);

    motion::VelocityNoise params = cfg.true_motion;
    Drift drift;
    double range_std = cfg.range_std, bearing_std = cfg.bearing_std_deg;
    const bool bearings = cfg.sensor == SimConfig::Sensor::RangeBearing;
    size_t next = 0;
    for (int k = 1; k <= cfg.steps; ++k)
    {
        while (next < cfg.changes.size() && cfg.changes[next].step <= k)
            applyChange(cfg.changes[next++], params, drift, range_std, bearing_std);

        const motion::VelocityControl u = cfg.controls.at(k, cfg.dt);
        // Drift moves the mean, the variance stays that of the commanded control:
        // E[V] = v·mul_V − add_V + b_V,  E[W] = w·mul_W − add_W + b_W.
        motion::VelocityNoise eff = params;
        eff.b[0] += u.v * (drift.mul_V - 1.0) - drift.add_V;
        eff.b[1] += u.w * (drift.mul_W - 1.0) - drift.add_W;
        const motion::Velocities vel = motion::VelocityModel::sampleVelocities(u, eff, rng);
        x = motion::VelocityModel::propagate(x, vel, u.dt);

        data::Step s;
        s.t = k * cfg.dt;
        s.u = u;
        // Stored at the rawlog's float precision, so loading simulation.rawlog
        // gives exactly this dataset.
        if (!bearings) s.range_std_m = static_cast<float>(range_std);
        for (const auto& b : r.map.beacons)
        {
            const double d = std::hypot(b.x - x.x, b.y - x.y) + rng.gaussian(0.0, range_std);
            if (!bearings)
            {
                s.ranges.push_back({b.id, asStored(d)});
                continue;
            }
            // The bearing in the robot's frame, in (−π, π], as MRPT stores it (float).
            const double yaw =
                motion::wrapToPi(std::atan2(b.y - x.y, b.x - x.x) - x.yaw + rng.gaussian(0.0, bearing_std * kPi / 180));
            s.bearings.push_back({b.id, asStored(d), asStored(yaw)});
        }

        r.truth.push_back(x);
        r.dataset.steps.push_back(std::move(s));
        r.true_params.push_back(params);
        r.true_drift.push_back(drift);
        r.true_range_std.push_back(range_std);
        if (bearings) r.true_bearing_std.push_back(bearing_std);
        r.true_velocities.push_back(vel);
    }
    return r;
}

std::string trueParamsCsvHeader(bool bearings)
{
    std::string h = "step";
    for (const auto& n : motion::VelocityNoise::names().all()) h += "," + n;
    return h + ",drift_add_V,drift_add_W,drift_mul_V,drift_mul_W,range_std" + (bearings ? ",bearing_std" : "");
}

std::string formatTrueParamsCsv(const SimResult& r)
{
    const bool bearings = !r.true_bearing_std.empty();
    std::string out = trueParamsCsvHeader(bearings) + "\n";
    for (size_t i = 0; i < r.true_params.size(); ++i)
    {
        out += std::to_string(i + 1);
        for (size_t j = 0; j < 12; ++j)
            out += "," + config::formatDouble(r.true_params[i].value(j));
        const Drift& d = r.true_drift[i];
        for (double x : {d.add_V, d.add_W, d.mul_V, d.mul_W, r.true_range_std[i]})
            out += "," + config::formatDouble(x);
        if (bearings) out += "," + config::formatDouble(r.true_bearing_std[i]);
        out += "\n";
    }
    return out;
}

void writeOutputs(const SimConfig& cfg, const SimResult& r, io::OutputDir& out)
{
    {
        io::RawlogWriter w(out.stage("simulation.rawlog"));
        for (size_t k = 0; k < r.dataset.steps.size(); ++k)
        {
            const data::Step& s = r.dataset.steps[k];
            const auto ts = mrpt::Clock::fromDouble(s.t);
            mrpt::obs::CActionCollection acts;
            const auto& u = std::get<motion::VelocityControl>(s.u);
            CActionVelocity a(u.v, u.w, u.dt);
            a.timestamp = ts;
            acts.insert(a);
            w.write(acts);

            mrpt::obs::CSensoryFrame sf;
            // Other observations (the side-scan blocks of a [sonar] run) first;
            // a step without ranges that has them gets no empty range observation.
            for (const auto& o : s.other) sf.insert(o);
            if (!s.bearings.empty())
            {
                auto obs = mrpt::obs::CObservationBearingRange::Create();
                obs->timestamp = ts;
                obs->sensorLabel = "LANDMARKS";
                obs->minSensorDistance = 0;
                obs->maxSensorDistance = static_cast<float>(cfg.max_range);
                obs->fieldOfView_yaw = static_cast<float>(2 * kPi);
                obs->fieldOfView_pitch = static_cast<float>(kPi);
                obs->sensor_std_range = static_cast<float>(r.true_range_std[k]);
                obs->sensor_std_yaw = static_cast<float>(r.true_bearing_std[k] * kPi / 180);
                obs->validCovariances = false;
                for (const auto& m : s.bearings)
                {
                    mrpt::obs::CObservationBearingRange::TMeasurement meas;
                    meas.landmarkID = m.landmark_id;
                    meas.range = static_cast<float>(m.range_m);
                    meas.yaw = static_cast<float>(m.yaw_rad);
                    meas.pitch = 0;
                    obs->sensedData.push_back(meas);
                }
                sf.insert(obs);
            }
            else if (!s.ranges.empty() || s.other.empty())
            {
                auto obs = mrpt::obs::CObservationBeaconRanges::Create();
                obs->timestamp = ts;
                obs->sensorLabel = "BEACON_RANGES";
                obs->minSensorDistance = 0;
                obs->maxSensorDistance = static_cast<float>(cfg.max_range);
                obs->stdError = static_cast<float>(s.range_std_m);
                for (const auto& m : s.ranges)
                {
                    mrpt::obs::CObservationBeaconRanges::TMeasurement meas;
                    meas.beaconID = m.beacon_id;
                    meas.sensedDistance = static_cast<float>(m.range_m);
                    meas.sensorLocationOnRobot = mrpt::poses::CPoint3D(0, 0, 0);
                    obs->sensedData.push_back(meas);
                }
                sf.insert(obs);
            }
            w.write(sf);
        }
        w.close();
    }

    std::vector<io::TimedPose2> traj;
    traj.reserve(r.truth.size());
    for (size_t k = 0; k < r.truth.size(); ++k)
        traj.push_back({k * cfg.dt, r.truth[k].x, r.truth[k].y, r.truth[k].yaw});
    out.write("ground_truth.tum", io::formatTum(traj));

    config::IniWriter map;
    r.map.toIni(map);
    out.write("map.ini", "# Beacons of the simulated world (MRPT beacon-map form, as in\n"
                         "# config_files/pf-localization/ro-localization-demo.ini).\n" +
                             map.str());

    out.write("true_params.csv", formatTrueParamsCsv(r));
}

}  // namespace amm::sim
