#!/usr/bin/env python3
"""How the single-step response of the reference scene varies with supply pressure,
clearance, oil temperature and engine speed: one `vvl run --set` per row.

    sensitivity.py [VVL] > table.md      (VVL defaults to $CARGO_TARGET_DIR/release/vvl)
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "reference.json")

ROWS = [
    ("supply 0.10 MPa", ["hydraulics.supply_pressure_mpa=0.1"]),
    ("supply 0.15 MPa", ["hydraulics.supply_pressure_mpa=0.15"]),
    ("reference (0.2 MPa, 25 µm, 90 °C, 2000 rpm)", []),
    ("supply 0.25 MPa", ["hydraulics.supply_pressure_mpa=0.25"]),
    ("supply 0.30 MPa", ["hydraulics.supply_pressure_mpa=0.3"]),
    ("clearance x0.5 (12.5 µm)", ["hydraulics.clearance_axial_um=12.5", "hydraulics.clearance_radial_um=12.5"]),
    ("clearance x1.5 (37.5 µm)", ["hydraulics.clearance_axial_um=37.5", "hydraulics.clearance_radial_um=37.5"]),
    ("clearance x2 (50 µm)", ["hydraulics.clearance_axial_um=50", "hydraulics.clearance_radial_um=50"]),
    ("oil 20 °C", ["hydraulics.oil_temperature_c=20"]),
    ("oil 60 °C", ["hydraulics.oil_temperature_c=60"]),
    ("oil 120 °C", ["hydraulics.oil_temperature_c=120"]),
    ("1000 rpm", ["engine.crank_speed_rpm=1000"]),
    ("4000 rpm", ["engine.crank_speed_rpm=4000"]),
    ("6000 rpm", ["engine.crank_speed_rpm=6000"]),
    ("0.10 MPa, 50 µm", ["hydraulics.supply_pressure_mpa=0.1", "hydraulics.clearance_axial_um=50",
                         "hydraulics.clearance_radial_um=50"]),
]


def main():
    vvl = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "release", "vvl")
    print("response_s of each switch (s; `-` = not reached before the next command, "
          "final angle in brackets), max set-back in one valve event (deg)\n")
    head = None
    for label, sets in ROWS:
        args = [vvl, "run", SCENE, "--quiet", "--json"]
        for s in sets:
            args += ["--set", s]
        r = subprocess.run(args, capture_output=True, text=True)
        if r.returncode not in (0, 3):
            print(f"| {label} | error: {r.stderr.strip()} |")
            continue
        s = json.loads(r.stdout)
        sw = s["switches"]
        if head is None:
            head = [f"{w['from']}→{w['to']}" for w in sw]
            print("| case | " + " | ".join(head) + " | max set-back | peak MPa | cavitation s |")
            print("|---|" + "---|" * (len(head) + 3))
        cells = []
        for w in sw:
            cells.append(f"{w['response_s']:.3f}" if w["reached"] else f"- ({w['final_deg']:.1f}°)")
        setback = max(w["max_setback_deg"] for w in sw)
        status = "" if s["status"] == "completed" else " (diverged)"
        print(f"| {label}{status} | " + " | ".join(cells) +
              f" | {setback:.2f} | {s['peak_pressure_mpa']:.2f} | {s['cavitation_s']:.3f} |")


if __name__ == "__main__":
    main()
