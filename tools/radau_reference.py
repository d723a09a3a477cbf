#!/usr/bin/env python3
"""Independent reference solution of a stand-alone `vvl run` scene.

Integrates the *same* right-hand side as the simulator (called through ctypes from
libvvl.so, see src/ffi.rs) with scipy's Radau IIA (order 5, its own Newton and
finite-difference Jacobian), restarted at every mode command, and writes the swing
angle on the scene's output grid.

    radau_reference.py LIBVVL SCENE OUT.csv [--rtol 1e-8] [--set key=value ...]

Prints one JSON line: wall time, steps (nfev, njev, nlu) and the settings.
"""
import argparse
import ctypes
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("lib")
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()

    lib = ctypes.CDLL(a.lib)
    P = ctypes.c_void_p
    D = ctypes.c_double
    DP = ctypes.POINTER(ctypes.c_double)
    lib.vvl_standalone_new.restype = P
    lib.vvl_standalone_new.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
    lib.vvl_standalone_dim.restype = ctypes.c_size_t
    lib.vvl_standalone_dim.argtypes = [P]
    lib.vvl_standalone_initial.argtypes = [P, DP]
    lib.vvl_standalone_rhs.argtypes = [P, D, DP, D, DP]
    lib.vvl_standalone_scale.restype = D
    lib.vvl_standalone_scale.argtypes = [P, ctypes.c_size_t]
    lib.vvl_standalone_commands.restype = ctypes.c_size_t
    lib.vvl_standalone_commands.argtypes = [P, DP, DP, ctypes.c_size_t]
    for f in ("initial_spool", "t_end", "output_step"):
        getattr(lib, "vvl_standalone_" + f).restype = D
        getattr(lib, "vvl_standalone_" + f).argtypes = [P]
    lib.vvl_standalone_free.argtypes = [P]

    m = lib.vvl_standalone_new(a.scene.encode(), "\n".join(a.set).encode())
    if not m:
        sys.exit(2)
    n = lib.vvl_standalone_dim(m)
    y0 = np.zeros(n)
    lib.vvl_standalone_initial(m, y0.ctypes.data_as(DP))
    scale = np.array([lib.vvl_standalone_scale(m, i) for i in range(n)])
    # Quadratures (infinite scale, volumes of ~1e-6 m³) get atol 1 m³: out of the error control.
    atol = np.where(np.isfinite(scale), a.rtol * np.where(np.isfinite(scale), scale, 1.0), 1.0)
    k = lib.vvl_standalone_commands(m, None, None, 0)
    ct = (ctypes.c_double * max(k, 1))()
    cs = (ctypes.c_double * max(k, 1))()
    lib.vvl_standalone_commands(m, ct, cs, k)
    t_end = lib.vvl_standalone_t_end(m)
    dt = lib.vvl_standalone_output_step(m)
    spool = lib.vvl_standalone_initial_spool(m)

    dy = np.zeros(n)
    dyp = dy.ctypes.data_as(DP)

    def rhs(t, y, s):
        y = np.ascontiguousarray(y, dtype=np.float64)
        lib.vvl_standalone_rhs(m, t, y.ctypes.data_as(DP), s, dyp)
        return dy.copy()

    n_out = int(math.floor(t_end / dt + 1e-9))
    grid = np.array([i * dt for i in range(n_out + 1)])
    if grid[-1] < t_end - 1e-12:
        grid = np.append(grid, t_end)
    bounds = [0.0] + [ct[i] for i in range(k) if 0.0 < ct[i] < t_end] + [t_end]
    spools = [spool] + [cs[i] for i in range(k) if 0.0 < ct[i] < t_end]
    # Commands at t = 0 apply from the start.
    for i in range(k):
        if ct[i] <= 0.0:
            spools[0] = cs[i]
    ts, thetas = [0.0], [y0[0]]
    y = y0
    stats = {"nfev": 0, "njev": 0, "nlu": 0}
    start = time.perf_counter()
    for j in range(len(bounds) - 1):
        t0, t1 = bounds[j], bounds[j + 1]
        if t1 <= t0:
            continue
        ev = grid[(grid > t0 + 1e-12) & (grid <= t1 + 1e-12)]
        ev = np.clip(ev, t0, t1)
        sol = solve_ivp(rhs, (t0, t1), y, method="Radau", t_eval=ev, rtol=a.rtol,
                        atol=atol, args=(spools[j],), first_step=1e-7)
        if not sol.success:
            print(json.dumps({"error": sol.message, "t": float(sol.t[-1])}))
            sys.exit(3)
        for key in stats:
            stats[key] += int(getattr(sol, key))
        ts.extend(sol.t.tolist())
        thetas.extend(sol.y[0].tolist())
        y = sol.y[:, -1] if ev.size and abs(sol.t[-1] - t1) < 1e-12 else solve_ivp(
            rhs, (t0, t1), y, method="Radau", rtol=a.rtol, atol=atol, args=(spools[j],)).y[:, -1]
    wall = time.perf_counter() - start
    with open(a.out, "w") as f:
        f.write("t_s,swing_deg\n")
        for t, th in zip(ts, thetas):
            f.write(f"{t!r},{math.degrees(th)!r}\n")
    lib.vvl_standalone_free(m)
    print(json.dumps({"solver": "scipy Radau", "rtol": a.rtol, "wall_s": wall, **stats,
                      "rows": len(ts)}))


if __name__ == "__main__":
    main()
