#!/usr/bin/env python3
"""The cam-tappet measurement rig in MuJoCo: the peer of `cargo bench --bench camrig`.

Reads a rig written by `cargo bench --bench camrig -- --dump-rig N FILE` (the lobe
polygon with N vertices, the tappet and spring, the analytic lift and contact force
every microsecond) and simulates it in MuJoCo as a planar model:

* the lobe is a convex mesh, the polygon extruded 10 mm along z, on a body turning
  about z on a hinge; the hinge carries an armature of 1000 kg m^2 and starts at the
  cam speed, so that the contact torque (a few N m) changes the speed by about 1e-6
  relative over a revolution (the cam is driven, as in rapier, where it is a kinematic
  body);
* the tappet is a 50 g box on a slide joint along y whose top face is the flat
  follower, its spring the joint's stiffness with springref = preload / rate;
* no gravity, frictionless contact (condim 1), the implicitfast integrator;
* contact softness at the stiffest MuJoCo allows by default: solref = (2 dt, 1), the
  smallest time constant its "refsafe" rule keeps, and solimp = (0.9999, 0.9999,
  0.001): the constraint impedance near 1, so the contact deflects little.

Measured over one revolution exactly as vvl measures its own rig
(vvl::mechanism::cam_tappet::CamRig): the largest lift error against the analytic
lift, and the RMS error of the contact force box-filtered over 0.5 ms against the
analytic force at the window's middle, relative to the analytic RMS. The wall time is
of a second pass that only steps, in MuJoCo's own loop (mujoco.rollout; best of
three), so that Python's per-step reading of the contacts is not counted against it.

    camrig_mujoco.py RIG.json --step 1e-4 [--step 5e-5 ...]   # one JSON object per step

Needs mujoco (pinned by tools/benchmarks.py, which installs it in its own venv).
"""
import argparse
import json
import math
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

THICKNESS_M = 0.01
ARMATURE_KG_M2 = 1000.0


def mjcf(rig, dt):
    verts = []
    for x, y in rig["outline_m"]:
        verts += [x, y, -THICKNESS_M / 2, x, y, THICKNESS_M / 2]
    rb = rig["base_radius_m"]
    k = rig["spring_rate_n_per_m"]
    f0 = rig["spring_preload_n"]
    mass = rig["tappet_mass_kg"]
    contact = f'condim="1" friction="0 0 0" solref="{2 * dt} 1" solimp="0.9999 0.9999 0.001 0.5 2"'
    return f"""
<mujoco model="camrig">
  <compiler angle="radian"/>
  <option timestep="{dt}" gravity="0 0 0" integrator="implicitfast"/>
  <asset>
    <mesh name="lobe" vertex="{' '.join(repr(v) for v in verts)}"/>
  </asset>
  <worldbody>
    <body name="cam" pos="0 0 0">
      <joint name="cam" type="hinge" axis="0 0 1" armature="{ARMATURE_KG_M2}" damping="0"/>
      <geom name="lobe" type="mesh" mesh="lobe" density="7800" {contact}/>
    </body>
    <body name="tappet" pos="0 {-rb} 0">
      <joint name="slide" type="slide" axis="0 1 0" stiffness="{k}" springref="{f0 / k}" damping="0"/>
      <geom name="face" type="box" size="0.025 0.002 0.01" pos="0 -0.002 0" mass="{mass}" {contact}/>
    </body>
  </worldbody>
</mujoco>
"""


def build(rig, dt):
    model = mujoco.MjModel.from_xml_string(mjcf(rig, dt))
    data = mujoco.MjData(model)
    cam = model.joint("cam")
    slide = model.joint("slide")
    data.qpos[slide.qposadr[0]] = -rig["initial_lift_m"]
    data.qvel[cam.dofadr[0]] = rig["omega_rad_s"]
    data.qvel[slide.dofadr[0]] = -rig["initial_lift_speed_m_s"]
    mujoco.mj_forward(model, data)
    return model, data


def measure(rig, dt):
    model, data = build(rig, dt)
    slide = model.joint("slide").qposadr[0]
    pair = {model.geom("lobe").id, model.geom("face").id}
    steps = int(round(rig["revolution_s"] / dt))
    ref_step = rig["reference_step_s"]
    lift_ref = rig["reference_lift_m"]
    force_ref = rig["reference_force_n"]
    f6 = np.zeros(6)
    max_err = 0.0
    forces = []
    for _ in range(steps):
        mujoco.mj_step(model, data)
        k = int(round(data.time / ref_step))
        max_err = max(max_err, abs(-data.qpos[slide] - lift_ref[k]))
        f = 0.0
        for i in range(data.ncon):
            c = data.contact[i]
            if {c.geom1, c.geom2} == pair:
                mujoco.mj_contactForce(model, data, i, f6)
                f += f6[0]
        forces.append((f, force_ref[k]))
    w = max(1, int(round(rig["force_filter_s"] / dt)))
    sq = sq_ref = 0.0
    sims = np.array([f for f, _ in forces])
    csum = np.concatenate([[0.0], np.cumsum(sims)])
    for i in range(len(forces) - w + 1):
        fs = (csum[i + w] - csum[i]) / w
        fa = forces[i + w // 2][1]
        sq += (fs - fa) ** 2
        sq_ref += fa * fa
    # Wall time of stepping alone, in MuJoCo's own loop (mujoco.rollout, no Python per
    # step), best of three.
    best = math.inf
    model, data = build(rig, dt)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    for _ in range(3):
        t0 = time.perf_counter()
        rollout.rollout(model, data, state0[None, :], nstep=steps)
        best = min(best, time.perf_counter() - t0)
    return {
        "engine": f"MuJoCo {mujoco.__version__}",
        "step_s": dt,
        "vertices": rig["vertices"],
        "max_lift_error_um": float(max_err * 1e6),
        "force_rms_error_percent": float(math.sqrt(sq / sq_ref) * 100.0),
        "wall_s_per_simulated_s": best / (steps * dt),
        "meets_goal": bool(max_err <= 5e-6 and math.sqrt(sq / sq_ref) <= 0.01),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rig", help="a rig written by `cargo bench --bench camrig -- --dump-rig N FILE`")
    ap.add_argument("--step", type=float, action="append", required=True, help="time step (s); repeatable")
    a = ap.parse_args()
    try:
        with open(a.rig) as f:
            rig = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"camrig_mujoco: {a.rig}: {e}")
    for dt in a.step:
        print(json.dumps(measure(rig, dt)), flush=True)


if __name__ == "__main__":
    main()
