#!/usr/bin/env python3
"""Benchmark: vvl's SDIRK2 against scipy's Radau on the same equations (issue 3).

Simulates the reference scene (table load) for T seconds (default 1) with both solvers
over a range of tolerances, measures the wall time and the error of the swing angle
against a tight Radau reference, and reports the speed ratio at equal accuracy
(log-log interpolation of scipy's time at our error).

    bench_vs_radau.py [--t-end 1.0] [--ref-rtol 1e-9] > table.md

Needs: target/release/vvl and libvvl.so (cargo build --release), scipy (tools/requirements-rrd.txt).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def read_swing(path):
    with open(path) as f:
        return [(float(r["t_s"]), float(r["swing_deg"])) for r in csv.DictReader(f)]


def max_err(a, b):
    return max(abs(x[1] - y[1]) for x, y in zip(a, b))


def radau(lib, scene, t_end, rtol, out, timeout=None):
    r = subprocess.run([sys.executable, os.path.join(HERE, "radau_reference.py"), lib, scene, out,
                        "--rtol", str(rtol), "--set", f"sim.t_end_s={t_end}"],
                       capture_output=True, text=True, check=True, timeout=timeout)
    return json.loads(r.stdout.strip().splitlines()[-1])


def ours(vvl, scene, t_end, method, rtol, out):
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        r = subprocess.run([vvl, "run", scene, "--quiet", "--json", "--csv", out,
                            "--set", f"sim.t_end_s={t_end}", "--set", f"sim.rtol={rtol}",
                            "--set", f'sim.method="{method}"', "--set", 'load.model="table"'],
                           capture_output=True, text=True, check=True)
        best = min(best, time.perf_counter() - t0)
    s = json.loads(r.stdout)
    return best, s["integrator"]


def interp_time(points, err):
    """scipy's wall time at `err` from (err, time) points, log-log."""
    pts = sorted(points)
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= err <= e1:
            f = (math.log(err) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--ref-rtol", type=float, default=1e-9)
    ap.add_argument("--target", default=os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")))
    a = ap.parse_args()
    vvl = os.path.join(a.target, "release", "vvl")
    lib = os.path.join(a.target, "release", "libvvl.so")
    scene = os.path.join(ROOT, "scenes", "reference.json")
    tmp = tempfile.mkdtemp()
    ref_csv = os.path.join(tmp, "ref.csv")
    ref = radau(lib, scene, a.t_end, a.ref_rtol, ref_csv)
    ref_swing = read_swing(ref_csv)
    print(f"Reference: scipy Radau rtol {a.ref_rtol:g}, {a.t_end} s simulated, {ref['wall_s']:.1f} s wall, "
          f"{ref['nfev']} rhs evaluations\n")
    print("| solver | rtol | wall (s) | rhs evals | max swing error (deg) |")
    print("|---|---|---|---|---|")
    sp = []
    for rtol in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]:
        out = os.path.join(tmp, f"radau{rtol}.csv")
        try:
            r = radau(lib, scene, a.t_end, rtol, out, timeout=120)
        except subprocess.CalledProcessError as err:
            print(f"| scipy Radau | {rtol:g} | failed: {err.stdout.strip()} | | |")
            continue
        except subprocess.TimeoutExpired:
            print(f"| scipy Radau | {rtol:g} | did not finish in 120 s | | |")
            continue
        e = max_err(read_swing(out), ref_swing)
        sp.append((e, r["wall_s"]))
        print(f"| scipy Radau | {rtol:g} | {r['wall_s']:.3f} | {r['nfev']} | {e:.2e} |")
    rows = []
    for method in ["sdirk2", "esdirk3", "bdf"]:
        for rtol in [1e-3, 1e-4, 1e-5, 1e-6]:
            out = os.path.join(tmp, f"vvl{method}{rtol}.csv")
            wall, st = ours(vvl, scene, a.t_end, method, rtol, out)
            e = max_err(read_swing(out), ref_swing)
            rows.append((method, rtol, wall, e))
            print(f"| vvl {method} | {rtol:g} | {wall:.3f} | {st['rhs_evals']} "
                  f"(+{st['jacobian_evals']} Jacobians) | {e:.2e} |")
    print("\n| vvl method, rtol | error (deg) | vvl wall (s) | scipy wall at that error (s) | ratio |")
    print("|---|---|---|---|---|")
    for method, rtol, wall, e in rows:
        t = interp_time(sp, e)
        ratio = f"{t / wall:.0f}x" if t else "outside scipy's range"
        ts = f"{t:.2f}" if t else "-"
        print(f"| {method}, {rtol:g} | {e:.2e} | {wall:.3f} | {ts} | {ratio} |")


if __name__ == "__main__":
    main()
