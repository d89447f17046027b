#!/usr/bin/python3
"""Issue 5: our learned odometry noise against MRPT's own apps, on MRPT's datasets.

Run through scripts/compare-mrpt.sh (it checks the binaries and installs
mrpt-apps if missing). For each dataset and seed s = 1..S this runs

  * amm-calibrate with the shipped config (ini/mrpt_*.ini, --seed s,
    --calibrated-rawlog), which reports three filter runs: the learned noise,
    MRPT's default noise (summary.json "noise"."mrpt_default") and the noise recorded in
    the rawlog ("noise"."mrpt_recorded"), and writes calibrated.rawlog (the rawlog
    with every action's noise recomputed with the mmGaussian fit of the
    learned noise);
  * MRPT's own app with its shipped config, adapted only to run headless with
    absolute dataset paths (and a seed where the app has one), once on the
    dataset's rawlog and once on that seed's calibrated.rawlog (only the
    rawlog path differs):
      uwb      ro-localization  config_files/ro-localization/UWB_localization_demo.ini
      RO-SLAM  pf-localization  config_files/pf-localization/ro-localization-demo.ini,
               as shipped and with the initial box moved around the true start
      kf-slam  kf-slam (EKF)    config_files/kf-slam/EKF-SLAM_test_2d.ini

and computes every method's xy and yaw RMSE against the same ground truth on
the same sensory frames (see EVALUATION below). Outputs (written to a temporary
sibling directory, renamed into place at the end): OUT/comparison.csv,
OUT/comparison.md, OUT/runs.csv, OUT/gt/, OUT/<dataset>/<run>/.
"""
import argparse
import csv
import difflib
import fcntl
import glob
import io
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import time

import numpy as np

DS = "/usr/share/mrpt/datasets"
CF = "/usr/share/mrpt/config_files"


TMP = None  # the temporary output directory of this run


class Failure(Exception):
    pass


def need_file(path, what):
    if not os.path.isfile(path):
        raise Failure(f"missing {what}: {path}")
    return path


# ---------------------------------------------------------------------------
# Ground truth: world-frame pose per sensory frame (SF) index of the rawlog.
# ---------------------------------------------------------------------------
def numeric_rows(path):
    rows = []
    for n, line in enumerate(open(path), 1):
        s = line.strip()
        if not s or s[0] in "%#":
            continue
        try:
            rows.append([float(v) for v in s.split()])
        except ValueError:
            raise Failure(f"{path}: line {n}: not numeric: {s[:60]!r}")
    if not rows:
        raise Failure(f"{path}: no data rows")
    return rows


def compose(a, b):
    """a ⊕ b for 2D poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def ini_value(path, section, key):
    """A key of an INI file (MRPT's CConfigFile is case-insensitive; so is this)."""
    sec = None
    for line in open(path):
        s = re.split(r"//|#|;", line, maxsplit=1)[0].strip()
        m = re.fullmatch(r"\[(.+)\]", s)
        if m:
            sec = m.group(1).strip().lower()
        elif sec == section.lower() and "=" in s:
            k, v = s.split("=", 1)
            if k.strip().lower() == key.lower():
                return v.strip()
    return None


def gt_uwb(d):
    # ro-localization: GT_Pose = [OdometryEstimation] start ⊕ row; row k is the pose at SF k+1.
    mini = d["mrpt_runs"][0]["shipped"]
    start = tuple(float(ini_value(mini, "OdometryEstimation", k) or "nan") for k in ("odometry_X", "odometry_Y"))
    start = start + (math.radians(float(ini_value(mini, "OdometryEstimation", "odometry_PHI") or "nan")),)
    ours = (float(ini_value(d["amm_ini"], "localize", "truth_origin_x_m") or 0),
            float(ini_value(d["amm_ini"], "localize", "truth_origin_y_m") or 0),
            math.radians(float(ini_value(d["amm_ini"], "localize", "truth_origin_yaw_deg") or 0)))
    off = int(ini_value(d["amm_ini"], "localize", "truth_frame_offset") or 0)
    if any(abs(a - b) > 1e-12 for a, b in zip(start, ours)) or off != 1:
        raise Failure(f"{d['amm_ini']}: [localize] truth_origin {ours} / truth_frame_offset {off} do not match "
                      f"{mini}'s [OdometryEstimation] {start} / offset 1")
    return {int(r[0]) + 1: compose(start, (r[1], r[2], r[3])) for r in numeric_rows(d["gt"])}


def gt_frame_x_y_phi(d):
    return {int(r[0]): (r[1], r[2], wrap(r[3])) for r in numeric_rows(d["gt"])}


def gt_x_y_z_yaw_pitch_roll(d):
    return {i: (r[0], r[1], wrap(r[3])) for i, r in enumerate(numeric_rows(d["gt"]))}


# ---------------------------------------------------------------------------
# MRPT's configs: shipped file + the minimal edits; the diff is kept.
# ---------------------------------------------------------------------------
def adapt(shipped, edits, dest):
    """edits: list of (regex matching a whole line, replacement line). Each must match once."""
    lines = open(shipped).read().splitlines()
    out = list(lines)
    for pat, rep in edits:
        hits = [i for i, l in enumerate(out) if re.fullmatch(pat, l)]
        if len(hits) != 1:
            raise Failure(f"{shipped}: expected exactly one line matching /{pat}/, found {len(hits)} "
                          f"(MRPT's shipped config changed?)")
        out[hits[0]] = rep
    open(dest, "w").write("\n".join(out) + "\n")
    diff = difflib.unified_diff(lines, out, shipped, "config.ini", lineterm="")
    open(os.path.join(os.path.dirname(dest), "config.diff"), "w").write("\n".join(diff) + "\n")


def key_line(key):
    return r"\s*#?\s*" + re.escape(key) + r"\s*=.*"


# Every config function takes the rawlog to run on: the dataset's own, or amm-calibrate's
# calibrated.rawlog (the same file with the learned noise in its actions); nothing else differs.
def ro_localization_config(run, seed, rawlog, dest):
    adapt(run["shipped"], [
        (key_line("rawlog_file"), f"rawlog_file={rawlog}"),
        (key_line("groundTruthFile"), f"groundTruthFile={DS}/uwb_ro-localization_demo_GT.txt"),
        (key_line("gridmap_file"), f"gridmap_file={DS}/uwb_ro-localization_demo_map.gridmap.gz"),
        # headless: no 3D scene files (they do not feed the filter)
        (key_line("3DSceneFrequency"), "3DSceneFrequency=1000000"),
        (key_line("random_seed"), f"random_seed={seed}"),
    ], dest)


def pf_localization_config(run, seed, rawlog, dest):
    edits = [
        (key_line("rawlog_file"), f"rawlog_file={rawlog}"),
        (key_line("SHOW_PROGRESS_3D_REAL_TIME"), "SHOW_PROGRESS_3D_REAL_TIME = false"),
        # no 3D scenes / particle dumps per step (-1: none; they do not feed the filter)
        (key_line("3DSceneFrequency"), "3DSceneFrequency=-1"),
    ]
    if run["variant"] == "init_near_start":
        # The shipped box x in [-10, 10], y in [-15, -5] excludes the true start (0, 0).
        edits += [(key_line(f"init_PDF_{m}_{a}"), f"init_PDF_{m}_{a}={v}")
                  for m, v in (("min", -1), ("max", 1)) for a in ("x", "y")]
    adapt(run["shipped"], edits, dest)


def kf_slam_config(run, seed, rawlog, dest):
    # kf-slam takes the rawlog on its command line (argv), not from the config
    adapt(run["shipped"], [
        # optional GT files: the app then reports its landmark-map error in the log
        (key_line("ground_truth_file"), f"ground_truth_file={DS}/kf-slam_demo_ground_truth.txt"),
        (key_line("ground_truth_file_robot"), f"ground_truth_file_robot={DS}/kf-slam_demo_ground_truth_robot_path.txt"),
        (key_line("SHOW_3D_LIVE"), "SHOW_3D_LIVE = false"),
        # the robot pose is only logged every SAVE_LOG_FREQUENCY steps
        (key_line("SAVE_LOG_FREQUENCY"), "SAVE_LOG_FREQUENCY=1"),
    ], dest)


# ---------------------------------------------------------------------------
# MRPT's outputs -> {SF index: (x, y, yaw)}
# ---------------------------------------------------------------------------
def est_ro_localization(rundir):
    f = need_file(os.path.join(rundir, "LOG_BEACONS_Pc_0.050000", "REP_000", "particle_matrix.txt"),
                  "ro-localization output")
    rows = numeric_rows(f)
    # row k = estimate after the PF step on (action k, SF k+1); columns 9..11 are its GT (world frame)
    return ({k + 1: (r[0], r[1], wrap(r[2])) for k, r in enumerate(rows)},
            {k + 1: (r[9], r[10], wrap(r[11])) for k, r in enumerate(rows)})


NUM = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?nan|[-+]?inf)"
PDF_RE = re.compile(r"PDF estimation: \(" + NUM + "," + NUM + "," + NUM + r"deg\)")


def est_pf_localization(rundir):
    text = open(os.path.join(rundir, "stdout.txt"), errors="replace").read()
    est = [tuple(float(v) for v in m.groups()) for m in PDF_RE.finditer(text)]
    if not est:
        raise Failure(f"{rundir}/stdout.txt: no 'PDF estimation: (x,y,phideg)' lines (pf-localization output format changed?)")
    # Line j belongs to the pair (action j, SF j+1); line 0 is the initial PDF (the app does not run
    # the PF on the first pair), so it is not an estimate.
    return {j + 1: (x, y, wrap(math.radians(p))) for j, (x, y, p) in enumerate(est) if j > 0}, None


def est_kf_slam(rundir):
    files = sorted(glob.glob(os.path.join(rundir, "LOG_EKF-SLAM", "robot_pose_*.txt")))
    if not files:
        raise Failure(f"{rundir}/LOG_EKF-SLAM: no robot_pose_*.txt (kf-slam output format changed?)")
    out = {}
    for f in files:
        k = int(re.search(r"robot_pose_(\d+)\.txt$", f).group(1))
        v = [float(t) for t in open(f).read().split()]
        out[k + 1] = (v[0], v[1], wrap(v[2]))  # robot_pose_k: after (action k, SF k+1)
    return out, None


def prune(rundir, patterns):
    for p in patterns:
        for f in glob.glob(os.path.join(rundir, p), recursive=True):
            shutil.rmtree(f) if os.path.isdir(f) else os.remove(f)


# ---------------------------------------------------------------------------
# Datasets
# ---------------------------------------------------------------------------
def datasets(root):
    return {
        "uwb": dict(
            rawlog=f"{DS}/uwb_ro-localization_demo.rawlog",
            actions=343,  # CActionRobotMovement2D in the rawlog (one per ActionCollection)
            # mmGaussian options stored in every action (checked with /work/notes/mrpt_runs/opts.cpp)
            recorded=dict(a1=0.01, a2=0.0572958, a3=0.0174533, a4=0.05, minStdXY=0.02, minStdPHI=0.00349066),
            amm_ini=f"{root}/ini/mrpt_uwb.ini",
            gt=f"{DS}/uwb_ro-localization_demo_GT.txt",
            gt_reader=gt_uwb,
            # every SF MRPT's app and ours estimate and the GT covers: SF 1..342
            first_sf=1,
            amm_gt="shipped",  # the shipped GT file covers exactly these SFs
            mrpt_runs=[dict(method="mrpt_ro-localization", app="ro-localization", variant="shipped",
                            shipped=f"{CF}/ro-localization/UWB_localization_demo.ini",
                            config=ro_localization_config, argv=lambda cfg, rawlog: ["ro-localization", cfg],
                            estimates=est_ro_localization, prune=["**/*.3Dscene"],
                            seeded="random_seed=s")]),
        "RO-SLAM": dict(
            rawlog=f"{DS}/RO-SLAM_demo.rawlog",
            actions=100,
            recorded=dict(a1=0, a2=0, a3=0, a4=0, minStdXY=0.001, minStdPHI=3.49066e-5),
            amm_ini=f"{root}/ini/mrpt_ro_slam_demo.ini",
            gt=f"{root}/datasets/mrpt/RO-SLAM_demo_ground_truth_robot_path.txt",
            gt_reader=gt_frame_x_y_phi,
            # pf-localization never estimates SF 0 and 1 (its first output is the initial PDF)
            first_sf=2,
            amm_gt="frame",  # the same file, rows of SF >= first_sf
            mrpt_runs=[dict(method=f"mrpt_pf-localization_{v}", app="pf-localization", variant=v,
                            shipped=f"{CF}/pf-localization/ro-localization-demo.ini",
                            config=pf_localization_config, argv=lambda cfg, rawlog: ["pf-localization", cfg],
                            estimates=est_pf_localization,
                            prune=["*_0*/particles", "*_0*/3D", "**/*.3Dscene"],
                            seeded="none (no seed key; std::random_device)")
                       for v in ("as_shipped", "init_near_start")]),
        "kf-slam": dict(
            rawlog=f"{DS}/kf-slam_demo.rawlog",
            actions=250,
            recorded=dict(a1=0, a2=0, a3=0, a4=0, minStdXY=0.04, minStdPHI=1.74533e-4),
            amm_ini=f"{root}/ini/mrpt_kf_slam_demo.ini",
            gt=f"{DS}/kf-slam_demo_ground_truth_robot_path.txt",
            gt_reader=gt_x_y_z_yaw_pitch_roll,
            first_sf=1,  # kf-slam's first pose is at SF 1
            amm_gt="frame",
            mrpt_runs=[dict(method="mrpt_kf-slam_ekf", app="kf-slam", variant="shipped",
                            shipped=f"{CF}/kf-slam/EKF-SLAM_test_2d.ini",
                            config=kf_slam_config,
                            argv=lambda cfg, rawlog: ["kf-slam", cfg, rawlog],
                            estimates=est_kf_slam,
                            prune=["LOG_EKF-SLAM/full_cov_*", "LOG_EKF-SLAM/slam_state_*",
                                   "LOG_EKF-SLAM/*.3Dscene"],
                            seeded="none (deterministic EKF)")]),
    }


# True odometry noise of the simulated datasets (std per moving step; simul-beacons / simul-landmarks).
TRUTH = {"RO-SLAM": {"X": 0.001, "Y": 0.001, "P": 0.0},
         "kf-slam": {"X": 0.04, "Y": 0.04, "P": math.radians(0.01)}}


# ---------------------------------------------------------------------------
def rmse(est, gt, sfs, what):
    missing = [k for k in sfs if k not in est]
    if missing:
        raise Failure(f"{what}: no estimate for SF {missing[:5]}{'...' if len(missing) > 5 else ''} "
                      f"({len(missing)} of {len(sfs)} evaluated frames)")
    exy = [math.hypot(est[k][0] - gt[k][0], est[k][1] - gt[k][1]) for k in sfs]
    eyaw = [wrap(est[k][2] - gt[k][2]) for k in sfs]
    return math.sqrt(sum(e * e for e in exy) / len(sfs)), math.sqrt(sum(e * e for e in eyaw) / len(sfs))


def run(argv, cwd, log_prefix, timeout):
    env = dict(os.environ)
    env.pop("DISPLAY", None)  # headless: MRPT's GUI classes warn and go on
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(log_prefix + "stdout.txt", "w") as so, open(log_prefix + "stderr.txt", "w") as se:
        try:
            p = subprocess.run(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=so, stderr=se, env=env,
                               timeout=timeout)
        except FileNotFoundError:
            raise Failure(f"cannot run {argv[0]}: not found")
        except subprocess.TimeoutExpired:
            raise Failure(f"{' '.join(argv)} (in {cwd}) did not finish within {timeout} s")
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if p.returncode != 0:
        tail = open(log_prefix + "stderr.txt", errors="replace").read().strip().splitlines()[-5:]
        raise Failure(f"{' '.join(argv)} (in {cwd}) exited with {p.returncode}; log: {log_prefix}stderr.txt\n  "
                      + "\n  ".join(tail))
    return wall, cpu


def steps_csv_check(path, gt, sfs, summary, what):
    """Our learned run: recompute the RMSE from steps.csv the same way as MRPT's, check the truth."""
    est, truth = {}, {}
    for r in csv.DictReader(open(path)):
        sf = int(r["step"]) - 1  # steps.csv numbers dataset steps from 1; dataset step k = SF k
        est[sf] = (float(r["est_x"]), float(r["est_y"]), float(r["est_yaw"]))
        if r["true_x"]:
            truth[sf] = (float(r["true_x"]), float(r["true_y"]), float(r["true_yaw"]))
    if sorted(truth) != list(sfs):
        raise Failure(f"{what}: amm-calibrate compared with truth at {len(truth)} frames, expected SF {sfs[0]}..{sfs[-1]}")
    bad = [k for k in sfs if math.hypot(truth[k][0] - gt[k][0], truth[k][1] - gt[k][1]) > 1e-6
           or abs(wrap(truth[k][2] - gt[k][2])) > 1e-6]
    if bad:
        raise Failure(f"{what}: amm-calibrate's truth differs from the comparison's at SF {bad[:5]} (frame alignment?)")
    xy, yaw = rmse(est, gt, sfs, what)
    if abs(xy - summary["rmse_xy"]) > 1e-6 * max(1.0, xy) or abs(yaw - summary["rmse_yaw"]) > 1e-6 * max(1.0, yaw):
        raise Failure(f"{what}: RMSE from steps.csv ({xy}, {yaw}) differs from summary.json "
                      f"({summary['rmse_xy']}, {summary['rmse_yaw']})")


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return f"{v:.6g}"


def med_range(vals, digits=4):
    v = [x for x in vals if x is not None and not math.isnan(x)]
    if not v:
        return "–"
    f = lambda x: f"{x:.{digits}g}"
    return f"{f(float(np.median(v)))} [{f(min(v))}–{f(max(v))}]" if len(v) > 1 else f(v[0])


METHOD_TEXT = {
    "amm_learned": "ours, learned noise (amm-calibrate `rmse_*`)",
    "amm_mrpt_default": "ours, MRPT's default noise (`noise.mrpt_default`: mmGaussian defaults, sampled by MRPT)",
    "amm_rawlog_noise": "ours, the rawlog's recorded noise (`noise.mrpt_recorded`)",
    "mrpt_ro-localization": "MRPT ro-localization, UWB_localization_demo.ini",
    "mrpt_pf-localization_as_shipped": "MRPT pf-localization, ro-localization-demo.ini as shipped (init box excludes the start)",
    "mrpt_pf-localization_init_near_start": "MRPT pf-localization, same config, init box x,y ∈ [−1, 1] around the start",
    "mrpt_kf-slam_ekf": "MRPT kf-slam (EKF-SLAM), EKF-SLAM_test_2d.ini",
}
# MRPT's apps run twice per seed: on the dataset's rawlog and on amm-calibrate's calibrated.rawlog.
for _m in list(METHOD_TEXT):
    if _m.startswith("mrpt_"):
        METHOD_TEXT[_m + "_calibrated"] = METHOD_TEXT[_m] + ": learned noise (calibrated.rawlog)"
        METHOD_TEXT[_m] += ": rawlog's noise"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", required=True, help="repository root")
    ap.add_argument("--build", required=True, help="build dir holding bin/amm-calibrate")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--datasets", default="uwb,RO-SLAM,kf-slam")
    ap.add_argument("--timeout", type=int, default=3600, help="per run, seconds")
    ap.add_argument("--diverged-m", type=float, default=2.0,
                    help="a run counts as diverged when its rmse_xy exceeds this [m]")
    a = ap.parse_args()
    if a.seeds < 1:
        raise Failure("--seeds must be >= 1")
    root, out = os.path.abspath(a.root), os.path.abspath(a.out)
    calib = os.path.join(os.path.abspath(a.build), "bin", "amm-calibrate")
    if not os.access(calib, os.X_OK):
        raise Failure(f"missing {calib}")
    all_ds = datasets(root)
    names = [n.strip() for n in a.datasets.split(",") if n.strip()]
    for n in names:
        if n not in all_ds:
            raise Failure(f"unknown dataset {n!r} (known: {', '.join(all_ds)})")
    # Every input up front, so a missing one is named before anything runs.
    for n in names:
        d = all_ds[n]
        need_file(d["rawlog"], f"{n} rawlog (Debian package mrpt-common)")
        need_file(d["amm_ini"], f"{n} config of ours")
        need_file(d["gt"], f"{n} ground truth")
        for r in d["mrpt_runs"]:
            need_file(r["shipped"], f"MRPT's shipped {r['app']} config (Debian package mrpt-common)")
            if not shutil.which(r["app"]):
                raise Failure(f"missing MRPT app {r['app']} (Debian package mrpt-apps)")

    parent = os.path.dirname(out)
    os.makedirs(parent, exist_ok=True)
    lock = open(os.path.join(parent, "." + os.path.basename(out) + ".lock"), "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise Failure(f"another compare-mrpt run is writing {out}")
    for stale in glob.glob(os.path.join(parent, "." + os.path.basename(out) + ".tmp-*")):
        shutil.rmtree(stale, ignore_errors=True)  # left by an earlier failed run (we hold the lock)
    global TMP
    tmp = TMP = os.path.join(parent, "." + os.path.basename(out) + f".tmp-{os.getpid()}")
    os.makedirs(os.path.join(tmp, "gt"))

    t_start = time.monotonic()
    rows, runs, noise, notes, fits = [], [], {}, {}, {}
    seeds = range(1, a.seeds + 1)
    for n in names:
        d = all_ds[n]
        gt = d["gt_reader"](d)
        sfs = [k for k in sorted(gt) if k >= d["first_sf"]]
        # Our runs are compared with the truth at exactly these frames: amm-calibrate gets the
        # same ground-truth file restricted to them (the truth only scores the run; EM never sees it).
        if d["amm_gt"] == "shipped":
            amm_gt = d["gt"]
        else:
            amm_gt = os.path.join(tmp, "gt", f"{n}_truth_SF{sfs[0]}-{sfs[-1]}_frame_x_y_yaw.txt")
            with open(amm_gt, "w") as f:
                f.write(f"% {n}: ground truth from {d['gt']} at SF {sfs[0]}..{sfs[-1]} "
                        f"(the frames every method estimates); columns: SF x y yaw[rad]\n")
                for k in sfs:
                    f.write(f"{k} {gt[k][0]:.9f} {gt[k][1]:.9f} {gt[k][2]:.9f}\n")
        with open(os.path.join(tmp, "gt", f"{n}_evaluated_SF_x_y_yaw_world.txt"), "w") as f:
            f.write(f"% {n}: world-frame truth at the {len(sfs)} evaluated sensory frames; from {d['gt']}\n")
            for k in sfs:
                f.write(f"{k} {gt[k][0]:.9f} {gt[k][1]:.9f} {gt[k][2]:.9f}\n")
        notes[n] = dict(sfs=sfs, gt=d["gt"], amm_gt=amm_gt)
        noise[n] = {c: [] for c in "XYP"}
        fits[n] = []
        for s in seeds:
            # ours
            od = os.path.join(tmp, n, f"amm_seed{s}")
            os.makedirs(od)
            argv = [calib, d["amm_ini"], "--rawlog", d["rawlog"], "--ground-truth", amm_gt, "--out", od,
                    "--seed", str(s), "--calibrated-rawlog"]
            print(f"compare-mrpt: {n} seed {s}: amm-calibrate", flush=True)
            wall, cpu = run(argv, root, os.path.join(od, "run_"), a.timeout)
            sj = json.load(open(need_file(os.path.join(od, "summary.json"), "amm-calibrate summary")))
            if "mrpt_recorded" not in sj.get("noise", {}) or sj.get("model") != "odometry":
                raise Failure(f"{od}/summary.json has no noise.mrpt_recorded / odometry model: {calib} predates "
                              f"commit d61704e (issue 5); rebuild it")
            if sj["steps_with_truth"] != len(sfs):
                raise Failure(f"{od}: scored {sj['steps_with_truth']} frames, expected {len(sfs)}")
            steps_csv_check(os.path.join(od, "steps.csv"), gt, sfs, sj, f"{n} amm seed {s}")
            calibrated = need_file(os.path.join(od, "calibrated.rawlog"), "amm-calibrate --calibrated-rawlog output")
            if sj.get("mrpt", {}).get("calibrated_rawlog_actions") != d["actions"]:
                raise Failure(f"{od}/summary.json: mrpt.calibrated_rawlog_actions = "
                              f"{sj.get('mrpt', {}).get('calibrated_rawlog_actions')}, expected {d['actions']} "
                              f"(every CActionRobotMovement2D of {d['rawlog']})")
            fits[n].append(sj["mrpt"]["mmGaussian"])
            runs.append(dict(dataset=n, run=f"amm_seed{s}", seed=s, wall_s=wall, cpu_s=cpu,
                             filter_pass_wall_s=sj["wall_seconds"], frames=len(sfs)))
            rows.append(dict(dataset=n, method="amm_learned", seed=s, rmse_xy=sj["rmse_xy"], rmse_yaw=sj["rmse_yaw"],
                             wall_s=wall))
            rows.append(dict(dataset=n, method="amm_mrpt_default", seed=s, rmse_xy=sj["noise"]["mrpt_default"]["rmse_xy"],
                             rmse_yaw=sj["noise"]["mrpt_default"]["rmse_yaw"], wall_s=None))
            rows.append(dict(dataset=n, method="amm_rawlog_noise", seed=s, rmse_xy=sj["noise"]["mrpt_recorded"]["rmse_xy"],
                             rmse_yaw=sj["noise"]["mrpt_recorded"]["rmse_yaw"], wall_s=None))
            for c in "XYP":
                noise[n][c].append(sj["effective_variance"][c]["learned_mean_over_moving_steps"])
            # MRPT's
            # MRPT's, on the rawlog (its recorded noise) and on calibrated.rawlog (the learned noise)
            for r in d["mrpt_runs"]:
                for noise_src in ("rawlog", "learned"):
                    method = r["method"] + ("_calibrated" if noise_src == "learned" else "")
                    rd = os.path.join(tmp, n, f"{method}_seed{s}")
                    os.makedirs(rd)
                    # relative to the run directory (the app's cwd), so config.ini stays valid after OUT moves
                    rawlog = d["rawlog"] if noise_src == "rawlog" else os.path.relpath(calibrated, rd)
                    cfg = os.path.join(rd, "config.ini")
                    r["config"](r, s, rawlog, cfg)
                    print(f"compare-mrpt: {n} seed {s}: {r['app']} ({r['variant']}, "
                          f"{'calibrated.rawlog' if noise_src == 'learned' else 'rawlog'})", flush=True)
                    wall, cpu = run(r["argv"](cfg, rawlog), rd, os.path.join(rd, ""), a.timeout)
                    est, their_gt = r["estimates"](rd)
                    if their_gt:  # the app's own GT columns must be ours (checks origin and frame offset)
                        bad = [k for k in sfs if k in their_gt and math.hypot(their_gt[k][0] - gt[k][0],
                                                                              their_gt[k][1] - gt[k][1]) > 1e-4]
                        if bad:
                            raise Failure(f"{rd}: the app's ground truth differs from ours at SF {bad[:5]}")
                    with open(os.path.join(rd, "estimate_SF_x_y_yaw.txt"), "w") as f:
                        f.write(f"% {r['app']} estimate per sensory frame (world frame, rad), parsed from its output; "
                                f"rawlog {rawlog}\n")
                        for k in sorted(est):
                            f.write(f"{k} {est[k][0]:.9g} {est[k][1]:.9g} {est[k][2]:.9g}\n")
                    prune(rd, r["prune"])
                    xy, yaw = rmse(est, gt, sfs, f"{n} {method} seed {s}")
                    runs.append(dict(dataset=n, run=f"{method}_seed{s}", seed=s, wall_s=wall, cpu_s=cpu,
                                     filter_pass_wall_s=None, frames=len(sfs)))
                    rows.append(dict(dataset=n, method=method, seed=s, rmse_xy=xy, rmse_yaw=yaw, wall_s=wall))

    # comparison.csv, runs.csv
    with open(os.path.join(tmp, "comparison.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["dataset", "method", "seed", "rmse_xy", "rmse_yaw", "wall_s"])
        for r in rows:
            w.writerow([r["dataset"], r["method"], r["seed"], fmt(r["rmse_xy"]), fmt(r["rmse_yaw"]), fmt(r["wall_s"])])
    with open(os.path.join(tmp, "runs.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["dataset", "run", "seed", "wall_s", "cpu_s", "filter_pass_wall_s", "frames_scored"])
        for r in runs:
            w.writerow([r["dataset"], r["run"], r["seed"], fmt(r["wall_s"]), fmt(r["cpu_s"]),
                        fmt(r["filter_pass_wall_s"]), r["frames"]])

    open(os.path.join(tmp, "comparison.md"), "w").write(
        report(a, root, calib, names, all_ds, rows, runs, noise, notes, fits, time.monotonic() - t_start))

    # atomic replace
    old = None
    if os.path.exists(out):
        old = os.path.join(parent, "." + os.path.basename(out) + f".old-{os.getpid()}")
        os.rename(out, old)
    os.rename(tmp, out)
    if old:
        shutil.rmtree(old, ignore_errors=True)
    print(f"compare-mrpt: wrote {out}/comparison.md, comparison.csv, runs.csv")


def report(a, root, calib, names, all_ds, rows, runs, noise, notes, fits, total_wall):
    def sh(*cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, cwd=root).stdout.strip()
        except OSError:
            return "?"

    def describe(src):
        head = sh("git", "-C", src, "rev-parse", "--short", "HEAD") or "?"
        dirty = sh("git", "-C", src, "status", "--porcelain", "--untracked-files=no")
        return f"{src} at {head}{' (working tree modified)' if dirty else ''}"

    # Where the binary was built from: the build dir's CMake source directory.
    src = None
    cache = os.path.join(os.path.dirname(os.path.dirname(calib)), "CMakeCache.txt")
    if os.path.isfile(cache):
        m = re.search(r"^CMAKE_HOME_DIRECTORY:INTERNAL=(.*)$", open(cache).read(), re.M)
        src = m.group(1).strip() if m else None
    built = time.strftime("%Y-%m-%d %H:%M", time.localtime(os.path.getmtime(calib)))
    mrpt = sh("dpkg-query", "-W", "-f=${Version}", "mrpt-apps")
    o = io.StringIO()
    p = lambda *x: print(*x, file=o)
    p("# Learned odometry noise vs MRPT's own localisation apps (issue 5)\n")
    p(f"Generated by `scripts/compare-mrpt.sh --seeds {a.seeds}` on {time.strftime('%Y-%m-%d %H:%M %Z')}. "
      f"`{calib}` (linked {built}) built from {describe(src) if src else 'an unknown source tree'}; configs "
      f"from {describe(root)}; mrpt-apps {mrpt}; {os.cpu_count()} CPUs, shared (load average at the end "
      f"{os.getloadavg()[0]:.1f}). The whole run took {total_wall:.0f} s wall.\n")
    p("Each cell: median [min–max] over the seeds. RMSE of the xy error [m] and of the wrapped yaw error [rad] of "
      "each method's pose estimate at every sensory frame (SF) of the evaluated range, against the same world-frame "
      "ground truth (`gt/*_evaluated_SF_x_y_yaw_world.txt`), computed the same way for all methods. "
      f"diverged: runs with rmse_xy > {a.diverged_m:g} m. Each MRPT app runs twice per seed, with the same adapted "
      "config: on the dataset's rawlog (the noise recorded in its actions) and on the seed's "
      "`amm_seed<s>/calibrated.rawlog` (the same rawlog, every action's noise recomputed by amm-calibrate with "
      "the mmGaussian fit of the learned noise; see below).\n")
    p(f"| dataset | method | runs | rmse_xy [m] | rmse_yaw [rad] | diverged (> {a.diverged_m:g} m) | wall [s] |")
    p("|---|---|---|---|---|---|---|")
    for n in names:
        methods = list(dict.fromkeys(r["method"] for r in rows if r["dataset"] == n))
        for m in methods:
            rr = [r for r in rows if r["dataset"] == n and r["method"] == m]
            walls = [r["wall_s"] for r in rr if r["wall_s"] is not None]
            p(f"| {n} | {METHOD_TEXT.get(m, m)} | {len(rr)} | {med_range([r['rmse_xy'] for r in rr])} | "
              f"{med_range([r['rmse_yaw'] for r in rr])} | "
              f"{sum(r['rmse_xy'] > a.diverged_m for r in rr)} of {len(rr)} | "
              f"{med_range(walls, 3) if walls else '(in the amm-calibrate call)'} |")
    p("\nWall time of ours = the whole `amm-calibrate` call (batch EM, then the learned, default-noise and "
      "rawlog-noise filter passes). One filter pass with the learned noise (summary.json `wall_seconds`), median "
      "per dataset: " + ", ".join(
          f"{n} {np.median([r['filter_pass_wall_s'] for r in runs if r['dataset'] == n and r['filter_pass_wall_s'] is not None]):.3g} s"
          for n in names) + ". CPU time (user+sys) of every run is in `runs.csv`; the machine is shared, so wall "
      "times vary with its load.\n")

    p("## Learned odometry noise\n")
    p("Mean over the seeds of summary.json `effective_variance.<X|Y|P>.learned_mean_over_moving_steps`: the "
      "per-step noise variance of ours along (X) and across (Y) the motion [m²] and of the heading (P) [rad²], "
      "averaged over the moving steps; min–max over seeds in brackets. True values: the simulators' noise "
      "(RO-SLAM, simul-beacons: x, y std 0.001 m per step, heading exact; kf-slam, simul-landmarks: x, y std "
      "0.04 m, heading std 0.01°). uwb is a real robot (no true value).\n")
    p("| dataset | channel | learned variance | learned std | true std | learned/true variance |")
    p("|---|---|---|---|---|---|")
    for n in names:
        for c in "XYP":
            v = noise[n][c]
            m = float(np.mean(v))
            t = TRUTH.get(n, {}).get(c)
            unit = "rad" if c == "P" else "m"
            tt = "–" if t is None else ("0 (exact)" if t == 0 else f"{t:.4g} {unit}")
            ratio = "–" if not t else f"{m / t ** 2:.3g}"
            rng = f" [{min(v):.3g}–{max(v):.3g}]" if len(v) > 1 else ""
            p(f"| {n} | {c} | {m:.4g}{rng} | {math.sqrt(m):.4g} {unit} | {tt} | {ratio} |")

    p("\n## MRPT's apps with the learned noise (calibrated.rawlog)\n")
    p("`amm-calibrate --calibrated-rawlog` fits MRPT's mmGaussian parameterisation to the learned noise "
      "(summary.json `mrpt.mmGaussian`, per-axis std fit error `rms_rel_error`) and writes the input rawlog with "
      "every CActionRobotMovement2D recomputed with it (`computeFromOdometry`; the odometry increments are "
      "unchanged). MRPT's apps read each action's stored noise, so only the rawlog path differs between the two "
      "runs of an app (`config.diff` of `<method>_calibrated_seed<s>` vs `<method>_seed<s>`). The fitted "
      "options (median [min–max] over the seeds; std in m and rad, a2 in m/rad, a3 in rad/m) and the options "
      "recorded in the dataset's actions:\n")
    keys = ("a1", "a2", "a3", "a4", "minStdXY", "minStdPHI")
    p("| dataset | options | " + " | ".join(keys) + " | fit rms_rel_error |")
    p("|---|---|" + "---|" * (len(keys) + 1))
    for n in names:
        rec = all_ds[n]["recorded"]
        p(f"| {n} | recorded in the rawlog | " + " | ".join(f"{rec[k]:.4g}" for k in keys) + " | – |")
        p(f"| {n} | learned (calibrated.rawlog) | " + " | ".join(med_range([f[k] for f in fits[n]], 3) for k in keys)
          + f" | {med_range([f['rms_rel_error'] for f in fits[n]], 2)} |")
    p("\nPer seed, rmse_xy [m] of each MRPT app with the rawlog's noise → with the learned noise "
      "(calibrated.rawlog of that seed). The two runs of a seed are not a paired experiment: ro-localization is "
      "not reproducible even with a fixed `random_seed`, pf-localization is unseeded, and only kf-slam (a "
      "deterministic EKF) repeats exactly; there the rawlog-noise run is identical for every seed and the "
      "learned-noise run differs only through the seed's learned noise.\n")
    for n in names:
        for r in all_ds[n]["mrpt_runs"]:
            pairs = []
            for s in range(1, a.seeds + 1):
                v = {m: next(x["rmse_xy"] for x in rows if x["dataset"] == n and x["method"] == m and x["seed"] == s)
                     for m in (r["method"], r["method"] + "_calibrated")}
                pairs.append(f"{s}: {v[r['method']]:.3g} → {v[r['method'] + '_calibrated']:.3g}")
            p(f"- {n}, {r['method']}: " + "; ".join(pairs) + ".")

    p("\n## How each method was run\n")
    p("- **Ours**: `amm-calibrate <ini> --rawlog <rawlog> --ground-truth <truth> --out <dataset>/amm_seed<s> "
      "--seed <s> --calibrated-rawlog` with the shipped `ini/mrpt_*.ini` (unchanged). The truth file only scores the runs (EM never "
      "reads it); so that all methods are scored on the same frames it is the dataset's ground truth restricted to "
      "the evaluated frames (`gt/`). The learned run's RMSE is also recomputed here from its `steps.csv` and checked "
      "against summary.json, and its truth against the comparison's, at every frame. `calibrated.rawlog` must hold "
      "as many recomputed actions (summary.json `mrpt.calibrated_rawlog_actions`) as the dataset has.")
    for n in names:
        for r in all_ds[n]["mrpt_runs"]:
            p(f"- **{r['method']}** ({n}): `{' '.join(r['argv']('config.ini', all_ds[n]['rawlog']))}` in its run directory; `config.ini` "
              f"is `{r['shipped']}` with the edits in `config.diff` (absolute dataset paths, no GUI / 3D scene "
              f"output{', the initial box' if r['variant'] == 'init_near_start' else ''}"
              f"{', a robot pose log per step' if r['app'] == 'kf-slam' else ''}). Seed: {r['seeded']}. "
              f"**{r['method']}_calibrated**: the same, with the rawlog path replaced by "
              f"`../amm_seed<s>/calibrated.rawlog`.")
    p("")
    for n in names:
        sfs = notes[n]["sfs"]
        p(f"- {n}: {len(sfs)} evaluated frames, SF {sfs[0]}..{sfs[-1]}; truth `{notes[n]['gt']}`.")
    def init_of(n):
        ini = all_ds[n]["amm_ini"]
        g = lambda k: ini_value(ini, "filter", k)
        return (f"{g('init') or 'default'} (x {g('init_x_m')} m, y {g('init_y_m')} m, yaw {g('init_yaw_deg')}°; "
                f"std {g('init_std_xy_m')} m, {g('init_std_yaw_deg')}°; {os.path.relpath(ini, root)})")

    init = {n: init_of(n) for n in names}
    p(f"""
Notes:
- uwb: the ground truth rows are relative to the start; world = (2, 4, 0) ⊕ row (ro-localization's
  `[OdometryEstimation]`, also `[localize] truth_origin_*` of ini/mrpt_uwb.ini), row k = pose at SF k+1.
  ro-localization's own GT columns in particle_matrix.txt are checked to equal it. ro-localization
  starts with particles uniform in ±0.5 m around the start and any heading; ours starts
  {init.get("uwb", "")}.
- ro-localization reads `random_seed` (set to s here), but its runs are not reproducible: two runs
  with the same seed differed from the first frame on (checked with the shipped 15000 particles;
  cause not investigated). Its spread over seeds is therefore run-to-run variation.
- RO-SLAM: pf-localization has no seed key (it seeds from std::random_device), so its runs are
  unseeded repetitions. It does not run the PF on the first (action, SF 1) pair: its first printed
  estimate is the initial PDF, so SF 0 and 1 are left out for every method. The shipped init box
  (x ∈ [−10, 10], y ∈ [−15, −5]) does not contain the true start (0, 0), so "as shipped" cannot
  converge to the truth. The "init near start" variant changes only the box, to x, y ∈ [−1, 1]
  (heading still uniform over ±180°). Ours starts {init.get("RO-SLAM", "")}.
- kf-slam: pf-localization cannot use kf-slam_demo's range-bearing observations: MRPT's
  CLandmarksMap/CBeaconMap likelihood ignores CObservationBearingRange and returns a constant. So
  MRPT's method here is its EKF-SLAM app (kf-slam), which estimates the landmark map at the same
  time and so does not know it in advance; ours localises in the known landmark map. The EKF is
  deterministic: on the dataset's rawlog the repeated runs only measure time; on calibrated.rawlog
  they differ through each seed's learned noise. robot_pose_k is the pose at SF k+1.
- The MRPT apps use the noise recorded in the actions of the rawlog they are given (as does our
  `noise.mrpt_recorded` run with the dataset's rawlog), not MRPT's default noise and no INI key; the
  `_calibrated` runs are therefore MRPT's apps with the learned noise.
""")
    return o.getvalue()


if __name__ == "__main__":
    try:
        main()
    except (Failure, OSError, KeyError, ValueError) as e:
        print(f"compare-mrpt: error: {e}", file=sys.stderr)
        if TMP and os.path.isdir(TMP):
            print(f"compare-mrpt: partial outputs left in {TMP} (removed by the next run); "
                  f"the previous outputs, if any, are unchanged", file=sys.stderr)
        sys.exit(1)
