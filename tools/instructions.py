#!/usr/bin/env python3
"""Instruction counts of fixed vvl runs under callgrind: a speed figure that does not
move with the host.

Wall times on this machine move by 30-50 % between runs and between hours (docs/
performance-log.md, *What the figures say*); the number of instructions a run executes does
not. This tool runs three fixed workloads under valgrind's callgrind and prints, for
each, the instructions in total, per simulated second, and the inclusive share of the
parts that matter:

- `study sample`: the reference with the contact load on the every-switch schedule of
  `vvl tolerance --schedule every-switch`, its first 0.7 s (the first switch and the
  start of the second): what a tolerance study's sample spends its time on;
- `contact`: the reference with the contact load, its first 1 s (the first switch);
- `table`: the reference with the table load, the whole 6.1 s schedule, CSV written.

    tools/instructions.py [--target DIR] [--json] [--time N]

`--time N` also runs each workload N times natively and reports its best CPU time and
the instructions per second of CPU that gives: the host's speed on that workload at the
time of the run, which is what moves the wall times between runs (BENCHMARKS.md).

Needs valgrind (callgrind, callgrind_annotate) and a release build (`cargo build
--release`). Takes about two minutes. A change that is meant to be faster should show
fewer instructions here; one that is not meant to change speed should leave these
figures alone. Instructions are not time (a cache miss or a long dependency chain costs
more than its count), so a wall-time change is still measured with runs alternated.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENE = os.path.join(ROOT, "scenes", "reference.json")

# The every-switch schedule as vvl tolerance builds it for the reference (BENCHMARKS.md).
EVERY_SWITCH = ('control.schedule=[{"mode":"middle","t_s":0.1},{"mode":"high","t_s":0.75},'
                '{"mode":"middle","t_s":1.3},{"mode":"low","t_s":1.65},{"mode":"high","t_s":1.95},'
                '{"mode":"low","t_s":2.9}]')

# (label, simulated seconds, extra arguments of `vvl run`)
WORKLOADS = [
    ("study sample", 0.7, ["--set", EVERY_SWITCH, "--set", "control.advance_when_held=true",
                           "--set", "sim.t_end_s=0.7"]),
    ("contact", 1.0, ["--set", "sim.t_end_s=1.0"]),
    ("table", 6.1, ["--set", 'load.model="table"', "--csv", "{tmp}/run.csv"]),
]

# The parts reported, each an inclusive function cost: (label, pattern in
# callgrind_annotate's function column).
PARTS = [
    ("rapier step", r"rapier2d_f64::pipeline::physics_world::PhysicsWorld::step \["),
    ("hydraulics advance (coupled)", r"vvl::hydraulics::actuator::Actuator::advance \["),
    ("hydraulics sensitivity (coupled)", r"vvl::hydraulics::actuator::Actuator::sensitivity \["),
    ("hydraulics (stand-alone run)", r"vvl::coupling::standalone::run \["),
    ("lock cycles (table start-up)", r"vvl::scene::load_section::lock_cycles \["),
    ("scene loading", r"vvl::scene::scene_file::load_scene \["),
    ("CSV", r"vvl::record::csv::run_csv \["),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--target", default=os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")))
    ap.add_argument("--json", action="store_true", help="print JSON instead of a Markdown table")
    ap.add_argument("--time", type=int, default=0, metavar="N",
                    help="also time each workload natively, best CPU time of N runs")
    a = ap.parse_args()
    vvl = os.path.join(a.target, "release", "vvl")
    for tool in ["valgrind", "callgrind_annotate"]:
        if shutil.which(tool) is None:
            sys.exit(f"instructions: {tool} not found (install valgrind)")
    if not os.path.exists(vvl):
        sys.exit(f"instructions: {vvl} not found (cargo build --release)")
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, seconds, extra in WORKLOADS:
            out = os.path.join(tmp, "cg.out")
            args = [x.replace("{tmp}", tmp) for x in extra]
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", vvl, "run", SCENE,
                   "--quiet", "--out", os.path.join(tmp, "s.json")] + args
            subprocess.run(cmd, check=True, capture_output=True,
                           env=dict(os.environ, RERUN_ANALYTICS="off"))
            text = subprocess.run(["callgrind_annotate", "--inclusive=yes", out], check=True,
                                  capture_output=True, text=True).stdout
            total = None
            parts = {}
            for line in text.splitlines():
                m = re.match(r"\s*([0-9,]+) \(\s*[0-9.]+%\)\s+(.*)", line)
                if not m:
                    continue
                n = int(m.group(1).replace(",", ""))
                what = m.group(2)
                if "PROGRAM TOTALS" in what:
                    total = n
                for name, pat in PARTS:
                    if name not in parts and re.search(pat, what):
                        parts[name] = n
            cpu = None
            for _ in range(a.time):
                native = [vvl, "run", SCENE, "--quiet", "--out", os.path.join(tmp, "s.json")] + args
                p = subprocess.Popen(native, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     env=dict(os.environ, RERUN_ANALYTICS="off"))
                _, status, usage = os.wait4(p.pid, 0)
                if os.waitstatus_to_exitcode(status) != 0:
                    sys.exit(f"instructions: {' '.join(native)} failed")
                c = usage.ru_utime + usage.ru_stime
                cpu = c if cpu is None else min(cpu, c)
            results.append({"workload": label, "simulated_s": seconds, "instructions": total,
                            "parts": parts, "cpu_s": cpu})
    if a.json:
        print(json.dumps({"parts": [n for n, _ in PARTS], "workloads": results}, indent=1))
        return
    timed = a.time > 0
    extra = f" | CPU (s, best of {a.time}) | 10⁹ instructions per CPU s" if timed else ""
    print("| workload | simulated (s) | instructions (10⁶) | per simulated s (10⁶) | "
          + " | ".join(name for name, _ in PARTS) + extra + " |")
    print("|---|---|---|---|" + "---|" * len(PARTS) + ("---|---|" if timed else ""))
    for r in results:
        t = r["instructions"]
        cells = [f"{100 * r['parts'][n] / t:.1f} %" if n in r["parts"] else "-" for n, _ in PARTS]
        if timed:
            cells += [f"{r['cpu_s']:.3f}", f"{t / 1e9 / r['cpu_s']:.2f}"]
        print(f"| {r['workload']} | {r['simulated_s']} | {t / 1e6:.0f} | {t / 1e6 / r['simulated_s']:.0f} | "
              + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
