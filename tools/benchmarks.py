#!/usr/bin/env python3
"""Measures vvl and its peers on this machine and writes BENCHMARKS.md.

    python3 tools/benchmarks.py [--out BENCHMARKS.md] [--png docs/images/work-precision.png] [--quick]

One command for every figure of docs/development.md#benchmarks, each ratio measured in
this one run with both sides on this machine:

1. real-time factor of the reference scene (contact load, friction, the quiet step)
   as the process wall time of the README's main command, start-up included, with and
   without the recording; the split by phase; the same for the table load;
   peak memory (max RSS) of a run and recording megabytes per simulated second;
2. `cargo bench --bench realtime` (phases, friction's cost, the quiet step's saving);
3. work-precision of the hydraulics alone (the table scene, 1 s): vvl's SDIRK2,
   ESDIRK3 and BDF against scipy's Radau on the same right-hand side (through libvvl.so),
   errors against a tight Radau reference; a PNG and a table;
4. the cam-tappet rig: vvl (rapier) at several steps and lobe vertex counts against
   MuJoCo on the same polygon, the cheapest setting of each that holds 5 um / 1 %;
5. the studies' throughput on 1 and 2 threads and a tolerance study's wall time per
   sample (issue figures: >= 1.8x on 2 cores; 1 000 samples within 5 minutes);
6. instruction counts of three fixed runs under callgrind (tools/instructions.py, when
   valgrind is installed): a speed figure that does not move with the host.

The peers are pinned (tools/requirements-bench.txt) and installed by this tool in its
own venv, ~/.cache/vvl-bench-py (VVL_BENCH_VENV to move it). vvl is built with
`cargo build --release` into CARGO_TARGET_DIR (default ./target). `--quick` runs
fewer repetitions and a smaller tolerance study, for a check of the tool itself.
"""
import argparse
import datetime
import itertools
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VENV = os.environ.get("VVL_BENCH_VENV", os.path.expanduser("~/.cache/vvl-bench-py"))
REQUIREMENTS = os.path.join(HERE, "requirements-bench.txt")
SCENE = os.path.join(ROOT, "scenes", "reference.json")


def ensure_venv():
    """Re-runs this script under the benchmark venv, creating it when needed."""
    py = os.path.join(VENV, "bin", "python")
    if os.path.realpath(sys.prefix) == os.path.realpath(VENV):
        return
    stamp = os.path.join(VENV, ".requirements")
    want = open(REQUIREMENTS).read()
    if not os.path.exists(py) or not os.path.exists(stamp) or open(stamp).read() != want:
        print(f"benchmarks: installing the pinned peers into {VENV}", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", VENV], check=True)
        subprocess.run([py, "-m", "pip", "install", "-q", "-r", REQUIREMENTS], check=True)
        with open(stamp, "w") as f:
            f.write(want)
    os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])


def target_dir():
    return os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))


def sh(cmd, **kw):
    return subprocess.run(cmd, cwd=ROOT, check=True, text=True, capture_output=True, **kw)


def timed(cmd):
    """Wall time (s), stdout, stderr and peak resident memory (MB, from wait4's rusage)
    of one child."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=ROOT, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        out.seek(0)
        err.seek(0)
        so, se = out.read(), err.read()
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({code}): {se.strip()[-2000:]}")
    return wall, so, se, usage.ru_maxrss / 1024.0


def best_wall(cmd, n):
    """The fastest of `n` runs (wall, stdout, stderr) and the largest peak memory of
    them (MB)."""
    best = (math.inf, "", "")
    rss = 0.0
    for _ in range(n):
        wall, so, se, mb = timed(cmd)
        rss = max(rss, mb)
        if wall < best[0]:
            best = (wall, so, se)
    return best + (rss,)


def phases(text):
    """The 'wall by phase' line of a run's text summary, as {phase: seconds}."""
    m = re.search(r"wall by phase: (.*)", text)
    if not m:
        return {}
    return {k.strip(): float(v) for k, v in re.findall(r"([a-z +\-]+?) ([0-9.]+) s", m.group(1))}


def simulation_wall(text):
    """The simulation's own wall time (s) from a run's text summary (its integrator line:
    without the start-up and the writing of the outputs), or None."""
    m = re.search(r"integrator .* wall ([0-9.]+) s", text)
    return float(m.group(1)) if m else None


def environment(vvl):
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    import mujoco
    import numpy
    import scipy
    rev = sh(["git", "rev-parse", "--short", "HEAD"]).stdout.strip()
    dirty = sh(["git", "status", "--porcelain", "--untracked-files=no"]).stdout.strip()
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{cpu}, {os.cpu_count()} cores, {mem:.0f} GiB, {platform.system()} {platform.release()}",
        "rustc": sh(["rustc", "--version"]).stdout.strip(),
        "vvl": f"{sh([vvl, '--version']).stdout.strip()} at {rev}{' (with local changes)' if dirty else ''}",
        "peers": f"MuJoCo {mujoco.__version__}, scipy {scipy.__version__}, numpy {numpy.__version__}, Python {platform.python_version()}",
    }


def realtime(vvl, reps, tmp):
    """Section 1: process wall time of the README's main command."""
    t_end = json.load(open(SCENE))["sim"]["t_end_s"]
    base = [vvl, "run", SCENE, "--out", os.path.join(tmp, "s.json"), "--csv", os.path.join(tmp, "r.csv")]
    rrd = os.path.join(tmp, "r.rrd")
    rows = []
    for name, extra in [
        ("contact load, without the recording", []),
        ("contact load, with the recording", ["--rrd", rrd]),
        ("table load, without the recording", ["--set", 'load.model="table"']),
        ("table load, with the recording", ["--set", 'load.model="table"', "--rrd", rrd]),
    ]:
        wall, out, err, rss = best_wall(base + extra, reps)
        size = os.path.getsize(rrd) / 1e6 if "--rrd" in extra else None
        sim = simulation_wall(out + err)
        rows.append({"name": name, "wall_s": wall, "rtf": t_end / wall, "phases": phases(out + err),
                     "sim_s": sim, "rss_mb": rss,
                     "rrd_mb_per_s": size / t_end if size is not None else None})
    # The start-up of each load model: the same command with 1 ms simulated.
    startup = {}
    for load in ["contact", "table"]:
        cmd = base + ["--set", f'load.model="{load}"', "--set", "sim.t_end_s=0.001"]
        startup[load] = best_wall(cmd, reps)[0]
    return t_end, rows, startup


def realtime_bench():
    """Section 2: the in-process bench, verbatim."""
    r = sh(["cargo", "bench", "--bench", "realtime"])
    return r.stdout.strip()


def read_swing(path):
    import csv
    with open(path) as f:
        return [(float(r["t_s"]), float(r["swing_deg"])) for r in csv.DictReader(f)]


def max_err(a, b):
    return max(abs(x[1] - y[1]) for x, y in zip(a, b))


def jacobian_columns(lib):
    """Right-hand sides per difference Jacobian of vvl's integrator on the table scene:
    one per state component but the quadratures (infinite scale), read through
    libvvl.so."""
    import ctypes
    so = ctypes.CDLL(lib)
    so.vvl_standalone_new.restype = ctypes.c_void_p
    so.vvl_standalone_new.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
    so.vvl_standalone_dim.restype = ctypes.c_size_t
    so.vvl_standalone_dim.argtypes = [ctypes.c_void_p]
    so.vvl_standalone_scale.restype = ctypes.c_double
    so.vvl_standalone_scale.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
    so.vvl_standalone_free.argtypes = [ctypes.c_void_p]
    m = so.vvl_standalone_new(SCENE.encode(), b"")
    n = so.vvl_standalone_dim(m)
    cols = sum(1 for i in range(n) if math.isfinite(so.vvl_standalone_scale(m, i)))
    so.vvl_standalone_free(m)
    return cols


def work_precision(vvl, tmp, quick):
    """Section 3: vvl's integrators against scipy Radau on the table scene's hydraulics."""
    lib = os.path.join(target_dir(), "release", "libvvl.so")
    t_end = 1.0

    def radau(rtol, out, timeout=None):
        r = subprocess.run([sys.executable, os.path.join(HERE, "radau_reference.py"), lib, SCENE, out,
                            "--rtol", str(rtol), "--set", f"sim.t_end_s={t_end}"],
                           capture_output=True, text=True, check=True, timeout=timeout)
        return json.loads(r.stdout.strip().splitlines()[-1])

    columns = jacobian_columns(lib)
    ref_csv = os.path.join(tmp, "ref.csv")
    ref_rtol = 1e-9 if not quick else 1e-7
    ref = radau(ref_rtol, ref_csv)
    ref["rtol"] = ref_rtol
    ref_swing = read_swing(ref_csv)
    rows = []
    # Radau at rtol 1e-3 does not finish in minutes here (its Newton fails and it
    # shrinks the step over and over), so its sweep starts at 1e-4.
    radau_rtols = [1e-4, 1e-5, 1e-6, 1e-7] if not quick else [1e-4]
    radau_best = {}

    def radau_point(rtol):
        """One Radau run at `rtol` into radau_best (the faster one kept; a failure kept
        and not retried)."""
        if "failed" in radau_best.get(rtol, {}):
            return
        out = os.path.join(tmp, f"radau{rtol}.csv")
        try:
            r = radau(rtol, out, timeout=180)
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
            radau_best[rtol] = {"failed": str(e)[:200]}
            return
        if rtol not in radau_best or r["wall_s"] < radau_best[rtol]["wall_s"]:
            radau_best[rtol] = {"wall_s": r["wall_s"], "rhs": r["nfev"], "lu": r.get("nlu"),
                                "error_deg": max_err(read_swing(out), ref_swing)}
    # Radau's, vvl's and diffsol's runs, three of each setting, alternate tolerance by
    # tolerance: the host's speed drifts over minutes here, and the best of three taken
    # minutes apart measured the drift as much as the solvers (Radau's single runs
    # before the others once put Radau/vvl at 123x in one run and 72x in the next).
    rtols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7] if not quick else [1e-3, 1e-4]
    vvl_methods = ["sdirk2", "esdirk3", "bdf"]
    vvl_settings = [(m, r) for m in vvl_methods for r in rtols]
    exe = diffsol_build()
    ds_methods = ["bdf", "esdirk34", "tr_bdf2"] if exe else []
    ds_settings = [(m, r) for m in ds_methods for r in rtols]
    vvl_best = {k: math.inf for k in vvl_settings}
    ds_best = {k: None for k in ds_settings}
    summary = os.path.join(tmp, "wp.json")
    stats = {}
    for _, rtol in itertools.product(range(3), rtols):
        if rtol in radau_rtols:
            radau_point(rtol)
        for method in vvl_methods:
            out = os.path.join(tmp, f"vvl{method}{rtol}.csv")
            cmd = [vvl, "run", SCENE, "--out", summary, "--csv", out, "--set", f"sim.t_end_s={t_end}",
                   "--set", f"sim.rtol={rtol}", "--set", f'sim.method="{method}"', "--set", 'load.model="table"']
            process, so, se, _ = timed(cmd)
            # The solve alone, as for the peers.
            sim = simulation_wall(so + se)
            vvl_best[(method, rtol)] = min(vvl_best[(method, rtol)], sim if sim is not None else process)
            stats[(method, rtol)] = json.load(open(summary))["integrator"]
        for method in ds_methods:
            if ds_best[(method, rtol)] is not None and "failed" in ds_best[(method, rtol)]:
                continue
            j = diffsol_run(exe, tmp, t_end, method, rtol)
            best = ds_best[(method, rtol)]
            if "failed" in j or best is None or j["wall_s"] < best["wall_s"]:
                ds_best[(method, rtol)] = j
    for rtol in radau_rtols:
        rows.append({"solver": "scipy Radau", "rtol": rtol, **radau_best[rtol]})
    for method, rtol in vvl_settings:
        st = stats[(method, rtol)]
        out = os.path.join(tmp, f"vvl{method}{rtol}.csv")
        rows.append({"solver": f"vvl {method.upper()}", "rtol": rtol, "wall_s": vvl_best[(method, rtol)],
                     "rhs": st["rhs_evals"] + st["jacobian_evals"] * columns,
                     "steps": st["steps"], "rejected": st["rejected"],
                     "newton": st["newton_iterations"], "lu": st["lu_decompositions"],
                     "error_deg": max_err(read_swing(out), ref_swing)})
    diffsol = []
    for method, rtol in ds_settings:
        best = ds_best[(method, rtol)]
        row = {"solver": f"diffsol {method}", "rtol": rtol}
        if "failed" in best:
            row["failed"] = best["failed"]
        else:
            out = os.path.join(tmp, f"diffsol{method}{rtol}.csv")
            row.update(wall_s=best["wall_s"], rhs=best["rhs"], steps=best.get("steps"),
                       rejected=best.get("rejected"), newton=best.get("newton_iterations"),
                       lu=best.get("lu_decompositions"), error_deg=max_err(read_swing(out), ref_swing))
        diffsol.append(row)
    rows += diffsol
    return {"reference": ref, "t_end": t_end, "rows": rows, "diffsol": bool(diffsol)}


def diffsol_build():
    """Builds tools/diffsol-bench (diffsol's BDF, ESDIRK34 and TR-BDF2 on the same
    right-hand side); its executable, or None when the bench crate is absent."""
    manifest = os.path.join(HERE, "diffsol-bench", "Cargo.toml")
    if not os.path.exists(manifest):
        return None
    env = dict(os.environ, CARGO_TARGET_DIR=os.path.join(target_dir(), "diffsol-bench"))
    subprocess.run(["cargo", "build", "--release", "--manifest-path", manifest], cwd=ROOT, env=env,
                   check=True, capture_output=True)
    return os.path.join(env["CARGO_TARGET_DIR"], "release", "diffsol-bench")


def diffsol_run(exe, tmp, t_end, method, rtol):
    """One diffsol-bench run: its JSON line, or {"failed": why}; the swing into
    tmp/diffsol<method><rtol>.csv."""
    lib = os.path.join(target_dir(), "release", "libvvl.so")
    out = os.path.join(tmp, f"diffsol{method}{rtol}.csv")
    r = subprocess.run([exe, lib, SCENE, out, "--method", method, "--rtol", str(rtol),
                        "--t-end", str(t_end)], capture_output=True, text=True)
    if r.returncode != 0:
        return {"failed": r.stderr.strip()[-200:]}
    return json.loads(r.stdout.strip().splitlines()[-1])


def solver_points(rows, pred):
    """The (error, wall) points of the work-precision rows whose solver `pred` accepts."""
    return [(r["error_deg"], r["wall_s"]) for r in rows if pred(r["solver"]) and "wall_s" in r]


def interp_wall(points, err):
    """A solver's wall time at error `err`, log-log between its measured points."""
    pts = sorted(points)
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= err <= e1 and e0 > 0:
            f = (math.log(err) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return None


def fitted_wall(points):
    """A least-squares line log(wall) = a + b·log(error) through a solver's measured
    points: its wall time at an error as a function, with the error range it was fitted
    over (None for fewer than three points). One tolerance's largest error scatters by
    about a factor 2 on this circuit (docs/performance-log.md), so a ratio of two such lines
    says more than a ratio of two interpolated points."""
    pts = [(e, t) for e, t in points if e > 0 and t > 0]
    if len(pts) < 3:
        return None
    xs = [math.log(e) for e, _ in pts]
    ys = [math.log(t) for _, t in pts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    lo, hi = min(e for e, _ in pts), max(e for e, _ in pts)
    return (lambda e: math.exp(my + b * (math.log(e) - mx))), (lo, hi)


def fitted_comparison(rows):
    """The work-precision comparison on fitted lines (`fitted_wall`): at round errors
    inside both solvers' measured ranges, the fastest vvl method's and the fastest
    diffsol method's wall time from their lines, and Radau's; Markdown lines."""
    fits = {s: fitted_wall(solver_points(rows, lambda x, s=s: x == s))
            for s in sorted({r["solver"] for r in rows})}
    fits = {s: f for s, f in fits.items() if f is not None}
    vvl_fits = {s: f for s, f in fits.items() if s.startswith("vvl")}
    ds_fits = {s: f for s, f in fits.items() if s.startswith("diffsol")}

    def inside(f, e):
        return f[1][0] <= e <= f[1][1]
    errors = [e for e in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5]
              if any(inside(f, e) for f in vvl_fits.values())]
    if not errors:
        return []
    L = ["On fitted lines (each solver's wall time at the error from a least-squares line "
         "log(wall) against log(error) through all its points above; one tolerance's error "
         "scatters by about a factor 2 here, so these ratios are steadier than the interpolated "
         "ones; only errors inside the solvers' measured ranges):\n",
         "| error (deg) | fastest vvl method | its wall (s) | fastest diffsol method | its wall (s) | diffsol / vvl | Radau / vvl |",
         "|---|---|---|---|---|---|---|"]
    for e in errors:
        v = min(((f[0](e), s) for s, f in vvl_fits.items() if inside(f, e)), default=None)
        d = min(((f[0](e), s) for s, f in ds_fits.items() if inside(f, e)), default=None)
        rf = fits.get("scipy Radau")
        radau = f"{rf[0](e) / v[0]:.1f}x" if rf and inside(rf, e) else "-"
        ds = f"{d[1]} | {d[0]:.3f} | {d[0] / v[0]:.2f}x" if d else "- | - | -"
        L.append(f"| {e:g} | {v[1]} | {v[0]:.3f} | {ds} | {radau} |")
    L.append("")
    return L


def plot_work_precision(wp, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    solvers = sorted({r["solver"] for r in wp["rows"]})
    for s in solvers:
        pts = sorted((r["wall_s"], r["error_deg"]) for r in wp["rows"] if r["solver"] == s and "wall_s" in r)
        if pts:
            ax.loglog([p[0] for p in pts], [max(p[1], 1e-12) for p in pts], "o-", label=s)
    ax.set_xlabel("wall time (s) for 1 s simulated")
    ax.set_ylabel("max swing error vs Radau 1e-9 (deg)")
    ax.set_title("Work-precision: the table scene's hydraulics")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png)


def camrig(tmp, quick):
    """Section 4: vvl's rig (cargo bench --bench camrig --json) against MuJoCo."""
    r = sh(["cargo", "bench", "--bench", "camrig", "--", "--json"])
    rows = [json.loads(l) for l in r.stdout.splitlines() if l.startswith("{")]
    exe = None
    m = re.search(r"Running benches/camrig.rs \((.*?)\)", r.stderr)
    if m:
        exe = m.group(1)
    steps = [1e-4, 5e-5, 2.5e-5, 1e-5, 5e-6] if not quick else [1e-4, 1e-5]
    for n in ([901, 1801, 3607, 7201] if not quick else [901]):
        rig = os.path.join(tmp, f"rig{n}.json")
        subprocess.run([exe, "--dump-rig", str(n), rig], check=True, capture_output=True)
        cmd = [sys.executable, os.path.join(HERE, "camrig_mujoco.py"), rig]
        for s in steps:
            cmd += ["--step", repr(s)]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        rows += [json.loads(l) for l in out.splitlines() if l.startswith("{")]
    return rows


def studies(vvl, tmp, quick):
    """Section 5: sweep throughput on 1 and 2 threads; tolerance study per sample."""
    sweep = [vvl, "sweep", SCENE, "--set", "sim.t_end_s=2.4", "--vary",
             "hydraulics.supply_pressure_mpa_g=0.15..0.3:8", "--quiet"]
    # 1 and 2 threads alternating, the best of each: the host's speed drifts within
    # minutes, and a ratio of two runs minutes apart measured the drift (2.46x once).
    walls = {1: math.inf, 2: math.inf}
    for _ in range(1 if quick else 3):
        for threads in [1, 2]:
            out = os.path.join(tmp, f"sweep{threads}.csv")
            if os.path.exists(out):
                os.remove(out)
            wall = best_wall(sweep + ["--threads", str(threads), "--out", out], 1)[0]
            walls[threads] = min(walls[threads], wall)
    tolerance = {}
    for schedule, samples in [("scene", 4 if quick else 20), ("every-switch", 6 if quick else 60)]:
        out = os.path.join(tmp, f"tol-{schedule}.json")
        cmd = [vvl, "tolerance", SCENE, "--samples", str(samples), "--schedule", schedule, "--out", out]
        wall, _, err, _ = timed(cmd)
        report = json.load(open(out))
        failing = next((f["fraction"] for f in report["failures"] if f["name"] == "verdict"), None)
        plan = re.search(r"the every-switch schedule: (.*)", err)
        tolerance[schedule] = {"samples": samples, "wall": wall, "failing": failing,
                               "plan": plan.group(1).strip() if plan else None}
    return {"sweep_runs": 8, "sweep_wall": walls, "tolerance": tolerance}


def instruction_counts():
    """Section 6: tools/instructions.py's Markdown table, or None without valgrind."""
    if shutil.which("valgrind") is None:
        return None
    r = subprocess.run([sys.executable, os.path.join(HERE, "instructions.py"), "--time", "3"], cwd=ROOT,
                       check=True, capture_output=True, text=True)
    return r.stdout.strip()


def fmt(x, d=3):
    return "-" if x is None else f"{x:.{d}f}"


def write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    ensure_venv()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "BENCHMARKS.md"))
    ap.add_argument("--png", default=os.path.join(ROOT, "docs", "images", "work-precision.png"),
                    help="the work-precision diagram (linked from --out)")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions and samples (checks the tool)")
    a = ap.parse_args()
    reps = 1 if a.quick else 3
    print("benchmarks: building", file=sys.stderr)
    sh(["cargo", "build", "--release"])
    vvl = os.path.join(target_dir(), "release", "vvl")
    env = environment(vvl)
    with tempfile.TemporaryDirectory() as tmp:
        print("benchmarks: real-time factor", file=sys.stderr)
        t_end, rt, startup = realtime(vvl, reps, tmp)
        print("benchmarks: cargo bench --bench realtime", file=sys.stderr)
        bench = realtime_bench()
        print("benchmarks: work-precision (scipy Radau, diffsol)", file=sys.stderr)
        wp = work_precision(vvl, tmp, a.quick)
        png = a.png
        plot_work_precision(wp, png)
        print("benchmarks: cam rig (vvl, MuJoCo)", file=sys.stderr)
        rig = camrig(tmp, a.quick)
        print("benchmarks: studies", file=sys.stderr)
        st = studies(vvl, tmp, a.quick)
    print("benchmarks: instruction counts (callgrind)", file=sys.stderr)
    counts = instruction_counts()

    L = []
    L.append("# Benchmarks\n")
    L.append(f"Written by `python3 tools/benchmarks.py{' --quick' if a.quick else ''}` on {env['date']}. "
             "Every ratio below is measured in that one run, both sides on this machine; rerun the "
             "tool to measure yours. What each figure means and the goals: "
             "[docs/development.md](docs/development.md#benchmarks).\n")
    L.append(f"- machine: {env['machine']}\n- vvl: {env['vvl']}\n- {env['rustc']}\n- peers: {env['peers']}\n")

    L.append("## Real-time factor of the reference scene\n")
    L.append(f"`vvl run scenes/reference.json --out summary.json --csv run.csv [--rrd run.rrd]`: {t_end} s "
             f"simulated (the whole schedule), process wall time best of {reps}, start-up included, one core.\n")
    L.append("| run | wall (s) | real-time factor | simulation alone (s) | its real-time factor | peak memory (MB) | recording (MB per simulated s) |")
    L.append("|---|---|---|---|---|---|---|")
    for r in rt:
        sim = r.get("sim_s")
        L.append(f"| {r['name']} | {r['wall_s']:.3f} | {r['rtf']:.2f} | {fmt(sim)} | "
                 f"{fmt(t_end / sim if sim else None, 1)} | {r['rss_mb']:.0f} | {fmt(r['rrd_mb_per_s'], 2)} |")
    L.append("")
    p = rt[0]["phases"]
    if p:
        total = sum(p.values())
        L.append("Wall time by phase of the contact run (from its text summary):\n")
        L.append("| phase | s | share |")
        L.append("|---|---|---|")
        for k, v in p.items():
            L.append(f"| {k} | {v:.3f} | {100 * v / total:.0f} % |")
        L.append("")
    L.append(f"Start-up (the same command with `--set sim.t_end_s=0.001`, best of {reps}): "
             f"{startup['contact']:.3f} s with the contact load, {startup['table']:.3f} s with the table "
             "load (the scene, the profile check and, for the table, its lock cycles in rapier).\n")
    L.append("\"Simulation alone\" is the text summary's integrator wall time of that best run: from the "
             "first step to the last, without the start-up and the writing of the outputs (for the table "
             "load: the hydraulics alone).\n")
    L.append("Goals: >= 10x real time with the contact load without the recording, >= 8x with it; "
             ">= 25x for the table load (the hydraulics alone).\n")

    L.append("## In-process: `cargo bench --bench realtime`\n")
    L.append("```text\n" + bench + "\n```\n")

    L.append("## Work-precision of the hydraulics (table scene, 1 s)\n")
    ref = wp["reference"]
    L.append(f"Error: the largest swing-angle difference on the output grid from scipy Radau at rtol {ref['rtol']:g} "
             f"({ref['wall_s']:.1f} s wall, {ref['nfev']} right-hand sides). scipy integrates the same "
             "right-hand side through libvvl.so (src/ffi.rs), restarted at every mode command. Every wall "
             "time is of the solve alone (best of 3 for Radau, vvl and diffsol, their runs alternating tolerance by "
             "tolerance; a vvl process adds its "
             f"start-up, {startup['table']:.2f} s with the table load: above). Right-hand sides include those "
             "of the difference Jacobians (diffsol's: two per column, its Jacobian-vector product). "
             "Steps are accepted steps; rejected counts error-test and Newton failures; LU counts "
             "factorisations (scipy's `nlu`); `-`: not reported by that solver."
             + ("" if wp["diffsol"] else " diffsol: not measured (tools/diffsol-bench is absent).") + "\n")
    link = os.path.relpath(os.path.abspath(png), os.path.dirname(os.path.abspath(a.out)))
    L.append(f"![work-precision]({link})\n")
    L.append("| solver | rtol | wall (s) | rhs evaluations | steps | rejected | Newton iterations | LU | max swing error (deg) |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    count = lambda r, k: "-" if r.get(k) is None else str(r[k])
    for r in wp["rows"]:
        if "failed" in r:
            L.append(f"| {r['solver']} | {r['rtol']:g} | failed: {r['failed']} | | | | | | |")
        else:
            L.append(f"| {r['solver']} | {r['rtol']:g} | {r['wall_s']:.3f} | {r['rhs']} | "
                     + " | ".join(count(r, k) for k in ["steps", "rejected", "newton", "lu"])
                     + f" | {r['error_deg']:.2e} |")
    L.append("")
    radau_pts = solver_points(wp["rows"], lambda s: s == "scipy Radau")
    diffsol_methods = sorted({r["solver"] for r in wp["rows"] if r["solver"].startswith("diffsol")})
    L.append("At equal error (a peer's wall time interpolated log-log at vvl's error; for diffsol the "
             "fastest of its methods there; `-`: vvl's error is outside the peer's measured range):\n")
    L.append("| vvl method, rtol | error (deg) | vvl wall (s) | scipy Radau wall (s) | Radau / vvl | best diffsol wall (s) | diffsol / vvl |")
    L.append("|---|---|---|---|---|---|---|")
    for r in wp["rows"]:
        if r["solver"].startswith("vvl") and "wall_s" in r:
            t = interp_wall(radau_pts, r["error_deg"])
            ds = [interp_wall(solver_points(wp["rows"], lambda s, m=m: s == m), r["error_deg"]) for m in diffsol_methods]
            ds = [d for d in ds if d is not None]
            d = min(ds) if ds else None
            ratio = "-" if t is None else f"{t / r['wall_s']:.1f}x"
            dratio = "-" if d is None else f"{d / r['wall_s']:.2f}x"
            L.append(f"| {r['solver']}, {r['rtol']:g} | {r['error_deg']:.2e} | {r['wall_s']:.3f} | {fmt(t, 2)} | "
                     f"{ratio} | {fmt(d, 3)} | {dratio} |")
    L.append("")
    L += fitted_comparison(wp["rows"])

    L.append("## Cam-tappet rig: vvl (rapier) and MuJoCo\n")
    L.append("15 mm base circle, 8 mm cycloidal lift over 120° + 120°, 1000 rpm, 50 g tappet, 30 N/mm + 200 N, "
             "one revolution; the same lobe polygon in both; errors against the analytic cam law (largest lift "
             "error; contact force box-filtered over 0.5 ms, RMS relative). vvl: `cargo bench --bench camrig` "
             "(the rig's contact settings, `RigSettings::default()`: 20 kHz, damping ratio 1, no recycling, one "
             "solver iteration; the lobe as the mechanism's binary-search polygon). MuJoCo: "
             "tools/camrig_mujoco.py (a planar model, convex mesh lobe, solref (2·dt, 1), solimp 0.9999), "
             "stepping timed in MuJoCo's own loop.\n")
    L.append("| engine | step (s) | vertices | max lift error (µm) | force RMS error (%) | wall per simulated s (s) | meets 5 µm / 1 % |")
    L.append("|---|---|---|---|---|---|---|")
    for r in rig:
        L.append(f"| {r['engine']} | {r['step_s']:g} | {r['vertices']} | {r['max_lift_error_um']:.2f} | "
                 f"{r['force_rms_error_percent']:.3f} | {r['wall_s_per_simulated_s']:.4f} | {'yes' if r['meets_goal'] else 'no'} |")
    L.append("")
    cheapest = {}
    for r in rig:
        if r["meets_goal"]:
            e = r["engine"]
            if e not in cheapest or r["wall_s_per_simulated_s"] < cheapest[e]["wall_s_per_simulated_s"]:
                cheapest[e] = r
    for e, r in cheapest.items():
        L.append(f"- cheapest setting of {e} that meets 5 µm / 1 %: step {r['step_s']:g} s, {r['vertices']} "
                 f"vertices, {r['wall_s_per_simulated_s']:.4f} s wall per simulated s")
    engines = sorted({r["engine"] for r in rig})
    mj = [e for e in engines if e.startswith("MuJoCo")]
    if "vvl (rapier2d-f64)" in cheapest and mj and mj[0] in cheapest:
        ratio = cheapest["vvl (rapier2d-f64)"]["wall_s_per_simulated_s"] / cheapest[mj[0]]["wall_s_per_simulated_s"]
        L.append(f"- vvl's cheapest over MuJoCo's: {ratio:.3f} (goal <= 0.5)")
    else:
        L.append("- no ratio: an engine meets the goal at no setting tried")
    L.append("")

    L.append("## Studies\n")
    w1, w2 = st["sweep_wall"][1], st["sweep_wall"][2]
    L.append(f"`vvl sweep scenes/reference.json --set sim.t_end_s=2.4 --vary "
             f"hydraulics.supply_pressure_mpa_g=0.15..0.3:8` ({st['sweep_runs']} runs, contact load; "
             f"best of 3 each, 1 and 2 threads alternating): "
             f"{w1:.2f} s on 1 thread, {w2:.2f} s on 2: {st['sweep_runs'] / w1:.2f} and "
             f"{st['sweep_runs'] / w2:.2f} runs per second, {w1 / w2:.2f}x (goal >= 1.8x).\n")
    for schedule, t in st["tolerance"].items():
        per = t["wall"] / t["samples"]
        L.append(f"`vvl tolerance scenes/reference.json --samples {t['samples']} --schedule {schedule}` "
                 f"(2 threads, contact load, start-up and the nominal run included): {t['wall']:.1f} s, "
                 f"{per:.2f} s per sample, {100 * (t['failing'] or 0):.0f} % of samples failing: 1 000 "
                 f"samples take about {1000 * per / 60:.1f} min (the samples are independent, so the time "
                 "is linear in their number; goal <= 5 min).\n")
        if t["plan"]:
            L.append(f"The every-switch schedule it ran: `{t['plan']}`\n")
    L.append("## Instruction counts (callgrind)\n")
    if counts is None:
        L.append("Not measured: valgrind is not installed.\n")
    else:
        L.append("`python3 tools/instructions.py --time 3`: the instructions three fixed runs execute, which do not "
                 "move with the host as the wall times above do (stable to about 0.02 % from run to run); "
                 "each part's share is its inclusive count. The last two columns time the same runs "
                 "natively (the whole process, best of 3): the instructions per second of CPU are the "
                 "host's speed at the time of this run, the figure to compare between two BENCHMARKS.md "
                 "before their wall times.\n")
        L.append(counts + "\n")
    write(a.out, "\n".join(L))
    print(f"benchmarks: wrote {a.out} and {png}", file=sys.stderr)


if __name__ == "__main__":
    main()
