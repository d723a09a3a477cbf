//! The rapier mechanism against the analytic lobe → intermediate cam → tappet chain
//! (kinematics within 5 µm, contact force within 1 % RMS), and the reference run's
//! valve events, hold and load audit.

use std::sync::OnceLock;

use vvl::coupling::{CAVITY_COLLAPSE_WINDOW_S, RunOutput, Summary};
use vvl::geometry::Vec2;
use vvl::mechanism::{Mechanism, MechanismSetup, Pair};
use vvl::record::run_csv;
use vvl::run::{run_scene, run_summary, summarise_scene};
use vvl::scene::{Scene, load_scene};

use crate::common::repo;

pub fn mechanism_scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&repo().join("scenes/reference.json"), &sets).unwrap()
}

/// The summary of the reference scene run with the overrides `sets` (a study's run,
/// `vvl::run::run_summary`).
fn reference_summary(sets: &[String]) -> Summary {
    run_summary(&repo().join("scenes/reference.json"), sets).unwrap()
}

/// The analytic valve motion with the pivot fixed at `pivot`: lift, and whether the
/// intermediate cam pushes the tappet, on a fine time grid.
struct Analytic {
    t: Vec<f64>,
    lift: Vec<f64>,
}

fn analytic(ms: &MechanismSetup, pivot: Vec2, t_end: f64, h: f64) -> Analytic {
    let n = (t_end / h).round() as usize;
    let mut psi = ms
        .chain
        .lever_angle(ms.cam_angle0, pivot, 0.0)
        .expect("rest angle");
    let (mut t, mut lift) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    for k in 0..=n {
        let tk = k as f64 * h;
        psi = ms
            .chain
            .lever_angle(ms.cam_angle0 + ms.cam_speed * tk, pivot, psi)
            .expect("lever angle");
        t.push(tk);
        lift.push(ms.chain.valve_lift(psi));
    }
    Analytic { t, lift }
}

/// Runs the mechanism with the pivot pinned at the lock of `mode_deg`, for `t_end`.
/// Returns per step: time, valve lift, valve speed, tappet contact force.
fn run_fixed_pivot(scene: &Scene, theta_deg: f64, t_end: f64) -> (Vec<[f64; 4]>, Vec2) {
    let ms = &scene.mechanism;
    let mut m = Mechanism::new(
        ms,
        &scene.profile.outline,
        &scene.check.map,
        &scene.setup.rotor,
        theta_deg.to_radians(),
    )
    .unwrap();
    m.fix_pivot();
    let pivot = m.pivot();
    let mut rows = Vec::new();
    while m.t < t_end - 1e-12 {
        m.apply(0.0, 0.0, 0.0);
        let f = m.step();
        rows.push([
            f.t,
            f.valve_lift,
            f.valve_speed,
            f.pair_force[Pair::IntermediateTappet],
        ]);
    }
    (rows, pivot)
}

#[test]
fn tappet_lift_follows_the_analytic_chain_within_5_um() {
    let scene = mechanism_scene(&[]);
    let ms = &scene.mechanism;
    let rev = std::f64::consts::TAU / ms.cam_speed;
    for (theta, level) in [(0.0, "high"), (52.5, "middle"), (105.0, "low")] {
        let (rows, pivot) = run_fixed_pivot(&scene, theta, rev);
        let an = analytic(ms, pivot, rev, ms.rig.dt);
        let mut worst: (f64, f64) = (0.0, 0.0);
        let mut peak: f64 = 0.0;
        for r in &rows {
            let k = (r[0] / ms.rig.dt).round() as usize;
            let e = (r[1] - an.lift[k]).abs();
            if e > worst.0 {
                worst = (e, r[0]);
            }
            peak = peak.max(r[1]);
        }
        eprintln!(
            "{level}: peak lift {:.4} mm (analytic {:.4}), worst lift error {:.2} µm at {:.4} s",
            peak * 1e3,
            an.lift.iter().copied().fold(0.0, f64::max) * 1e3,
            worst.0 * 1e6,
            worst.1
        );
        assert!(
            worst.0 < 5e-6,
            "{level}: {:.2} µm at t = {} s",
            worst.0 * 1e6,
            worst.1
        );
        assert!(an.t.len() > rows.len());
    }
}

#[test]
fn tappet_contact_force_is_mass_times_acceleration_plus_spring_within_1_percent() {
    // Box filter of 0.5 ms on both sides. The analytic force while the cam pushes:
    // m·ẍ + F₀ + k·x; its integral over a window is m·Δẋ + ∫(F₀ + k·x) over the pushed
    // part, plus the pick-up impulse m·ẋ₊ where the lash closes (the landing on the
    // seat is taken by the seat, not by the intermediate cam).
    let scene = mechanism_scene(&[]);
    let ms = &scene.mechanism;
    let rev = std::f64::consts::TAU / ms.cam_speed;
    let (rows, pivot) = run_fixed_pivot(&scene, 0.0, rev);
    let h = 1e-6;
    let an = analytic(ms, pivot, rev, h);
    let m = ms.tappet_mass;
    let n = an.t.len();
    // Impulse the intermediate cam delivers over the fine interval [t_k, t_k+1]: the
    // momentum change at node k (u: velocity over an interval) unless it is the landing
    // on the seat, plus the spring while the valve is off its seat.
    let u: Vec<f64> = (0..n - 1)
        .map(|k| (an.lift[k + 1] - an.lift[k]) / h)
        .collect();
    let mut cum = vec![0.0; n];
    for k in 1..n - 1 {
        let landing = u[k - 1] < 0.0 && an.lift[k] == 0.0;
        let dp = if landing { 0.0 } else { m * (u[k] - u[k - 1]) };
        let off_seat = an.lift[k] > 0.0 || an.lift[k + 1] > 0.0;
        let spring = if off_seat {
            (ms.valve_preload + ms.valve_rate * 0.5 * (an.lift[k] + an.lift[k + 1])) * h
        } else {
            0.0
        };
        cum[k + 1] = cum[k] + dp + spring;
    }
    let dt = ms.rig.dt;
    let w: f64 = 0.5e-3;
    let per = (w / dt).round() as usize;
    let (mut se, mut sr) = (0.0, 0.0);
    let mut count = 0;
    let mut edge = Vec::new();
    for win in rows.windows(per).step_by(per / 2) {
        let t1 = win[0][0] - dt; // the first step's impulse acts over [t − dt, t]
        let t2 = win[per - 1][0];
        let sim: f64 = win.iter().map(|r| r[3] * dt).sum::<f64>() / (t2 - t1);
        let k1 = ((t1 / h).round() as usize).min(n - 1);
        let k2 = ((t2 / h).round() as usize).min(n - 1);
        let ana = (cum[k2] - cum[k1]) / (t2 - t1);
        // Windows wholly inside the pushed phase; the two that hold the pick-up and
        // the landing are compared as impulses below (there a µs of timing moves the
        // window mean by tens of newtons).
        if an.lift[k1..=k2].contains(&0.0) {
            if an.lift[k1..=k2].iter().any(|&l| l > 0.0) {
                edge.push((t1, t2, sim * (t2 - t1), ana * (t2 - t1)));
            }
            continue;
        }
        if std::env::var_os("VVL_TRACE").is_some() {
            eprintln!("{t1:.5} sim {sim:.3} ana {ana:.3} diff {:.3}", sim - ana);
        }
        se += (sim - ana).powi(2);
        sr += ana.powi(2);
        count += 1;
    }
    let rms = (se / sr).sqrt();
    eprintln!(
        "tappet contact force: {count} windows while pushed, RMS error {:.3} %",
        rms * 100.0
    );
    assert!(count > 20);
    assert!(rms < 0.01, "RMS {:.3} %", rms * 100.0);
    // Pick-up and landing: the impulse over the windows that hold them.
    let (sim_i, ana_i) = edge.iter().fold((0.0, 0.0), |(a, b), e| (a + e.2, b + e.3));
    eprintln!(
        "lash windows: {} with {:.4} N·s simulated, {:.4} N·s analytic",
        edge.len(),
        sim_i,
        ana_i
    );
    assert!(!edge.is_empty());
    // Measured 5.8 %: the compliant contacts close the lash and land a few µs off the
    // rigid analytic times.
    assert!((sim_i - ana_i).abs() < 0.1 * ana_i, "{sim_i} vs {ana_i}");
}

/// The reference mechanism's full schedule with the contact load, run once for the
/// tests that read it.
fn reference_run() -> &'static (Scene, RunOutput, Summary) {
    static RUN: OnceLock<(Scene, RunOutput, Summary)> = OnceLock::new();
    RUN.get_or_init(|| {
        let scene = mechanism_scene(&[]);
        let out = run_scene(&scene, &mut |_| true).unwrap();
        let summary = summarise_scene(&scene, &out);
        (scene, out, summary)
    })
}

#[test]
fn every_switch_leaves_its_lock_and_reaches_the_next() {
    let (_, out, s) = reference_run();
    assert!(out.divergence.is_none(), "{:?}", out.divergence);
    assert_eq!(s.load_model, "contact");
    assert_eq!(s.switches.len(), 5);
    for w in &s.switches {
        assert!(w.reached, "{} → {} did not reach its lock", w.from, w.to);
    }
    // Every switch leaves its lock and reaches the next (events for the recording).
    let count = |kind: &str| out.events.iter().filter(|e| e.kind.name() == kind).count();
    assert_eq!(count("lock_lost"), 5, "{:?}", out.events);
    assert!(count("lock_reached") >= 5);
    assert_eq!(count("mode_command"), 5);
    // On the way into (or out of) a lock the cam crosses the band where friction alone
    // can hold it (its foot within μ·h of the contact; h ≤ 12 mm, the farthest facet).
    let mu = 0.1;
    let holds: Vec<f64> = out
        .events
        .iter()
        .filter_map(|e| match e.kind {
            vvl::coupling::EventKind::FrictionHoldStart { outside, .. } => Some(outside),
            _ => None,
        })
        .collect();
    assert!(holds.len() >= 5, "{holds:?}");
    assert!(
        holds.iter().all(|&x| x > 0.0 && x <= mu * 12e-3 + 1e-9),
        "{holds:?}"
    );
    assert!(count("friction_hold_end") + 1 >= holds.len());
}

#[test]
fn the_rotor_holds_against_the_load_while_switching_towards_higher_lift() {
    // The check valve in line B closes in the valve events of a switch towards higher
    // lift, and the rotor gives back a few degrees of its travel per event (the creep
    // through the reference's 52 µm clearances), against 15–20° gained per cycle.
    let (_, out, s) = reference_run();
    for w in s.switches.iter().filter(|w| w.towards_higher_lift) {
        let t1 = w.t_command_s + w.response_s.unwrap();
        let closures = out
            .events
            .iter()
            .filter(|e| {
                e.kind.name() == "check_valve_closed" && e.t_s > w.t_command_s && e.t_s < t1
            })
            .count();
        eprintln!(
            "{} → {}: {} valve events, {closures} check valve closures, setback {:.2}°",
            w.from, w.to, w.open_events, w.max_setback_deg
        );
        assert!(
            closures >= 1,
            "no check valve closure in {} events",
            w.open_events
        );
        assert!(w.max_setback_deg < 7.0, "setback {}°", w.max_setback_deg);
    }
    assert!(s.check_valve_closures >= 10);
}

#[test]
fn the_three_load_torque_estimates_agree_within_2_percent() {
    let (_, _, s) = reference_run();
    let a = &s.mechanism.as_ref().unwrap().load_audit;
    eprintln!("{a:?}");
    assert!(a.rows > 500, "{} flank rows", a.rows);
    assert!(a.contact_vs_geometric_rms_percent.unwrap() < 2.0);
    assert!(a.power_balance_events_rms_percent.unwrap() < 2.0);
}

#[test]
fn the_same_scene_gives_identical_csv_bytes() {
    let (scene, out, _) = reference_run();
    let again = run_scene(scene, &mut |_| true).unwrap();
    assert!(
        run_csv(out) == run_csv(&again),
        "two runs of the reference mechanism differ"
    );
}

#[test]
fn coupled_response_converges_in_the_mechanical_step() {
    // The first switch (low → middle, against the load) at the reference step and at
    // half of it.
    let response = |dt: &str| {
        reference_summary(&["sim.t_end_s=0.6".into(), format!("mechanism.step_s={dt}")]).switches[0]
            .response_s
            .unwrap()
    };
    let (r1, r2) = (response("5e-5"), response("2.5e-5"));
    eprintln!("low → middle: {r1:.5} s at 5e-5 s, {r2:.5} s at 2.5e-5 s");
    assert!((r1 - r2).abs() <= 0.02 * r2, "{r1} vs {r2}");
}

/// The chambers' peak pressures (the highest at the end of any integrator step) through
/// the high → middle switch (the reference to 2.7 s). a1, b1 and b2 converge: with the
/// contact load at the scene's rtol 1e-4 within 3 % of 1e-5, and at the scene's step
/// within 3 % of 1.25e-5 s. a2's peak is a cavity's collapse: a valve event carries the
/// cam forward while a2 cavitates, the cam swings back, and when a2's cavity closes at
/// 2.610 s the rotor strikes the oil, a pulse about 0.2 ms wide. The summary flags it
/// (`cavity_collapse_peaks`, 2.3 ms after a2 left its cavitation band). With the
/// contact load its height is not converged in the coupling step: the hydraulics sees
/// the rotor's speed frozen over each step (measured 2026-12-21, MPa: 0.87 at the
/// scene's 5e-5 s and 1.95 at rtol 1e-5; 0.54 at 2.5e-5 s, 0.64 at 1.25e-5 s, 0.58 at
/// 1e-5 s, 0.49 at 6.25e-6 s, 0.39 at 3.1e-6 s, 0.32 at 1.6e-6 s). Asked: the scene's
/// figure above the two finer steps' (an over-estimate, docs/outputs.md). With the table
/// load (the rotor inside the integrator, no coupling step) the same pulse converges in
/// the tolerance: 0.661 MPa at rtol 1e-4, 1e-5 and 1e-6; asked within 1 % of 1e-6.
#[test]
fn the_chambers_peaks_converge_and_a_cavity_collapse_is_flagged() {
    let run = |sets: &[&str]| {
        let mut all = vec!["sim.t_end_s=2.7".to_string()];
        all.extend(sets.iter().map(|s| s.to_string()));
        let s = reference_summary(&all);
        let p = s.peak_chamber_pressures_mpa_g;
        let flagged: Vec<_> = s.cavity_collapse_peaks.iter().map(|c| c.chamber).collect();
        assert_eq!(flagged, ["a2"], "{sets:?}: {:?}", s.cavity_collapse_peaks);
        let c = &s.cavity_collapse_peaks[0];
        assert!(
            (2.605..2.615).contains(&c.t_s)
                && c.after_cavity_s > 0.0
                && c.after_cavity_s <= CAVITY_COLLAPSE_WINDOW_S
                && c.pressure_mpa_g == p.a2,
            "{sets:?}: {c:?}"
        );
        [("a1", p.a1), ("a2", p.a2), ("b1", p.b1), ("b2", p.b2)]
    };
    let scene = run(&[]);
    let tight = run(&["sim.rtol=1e-5"]);
    let half = run(&["mechanism.step_s=2.5e-5"]);
    let quarter = run(&["mechanism.step_s=1.25e-5"]);
    eprintln!(
        "peak chamber pressures (MPa): {scene:?} at the scene's setting, {tight:?} at rtol 1e-5; \
         {half:?} at 2.5e-5 s, {quarter:?} at 1.25e-5 s"
    );
    for (what, other) in [("rtol 1e-5", &tight), ("1.25e-5 s", &quarter)] {
        for ((name, a), (_, b)) in scene.iter().zip(other) {
            if *name != "a2" {
                assert!(
                    (a - b).abs() <= 0.03 * b,
                    "{name}: {a} MPa at the scene's setting, {b} at {what}"
                );
            }
        }
    }
    let a2 = scene[1].1;
    assert!(
        a2 > half[1].1 && a2 > quarter[1].1,
        "a2's cavity-collapse pulse: {a2} MPa at the scene's step, {} at 2.5e-5 s, {} at 1.25e-5 s",
        half[1].1,
        quarter[1].1
    );
    let table = |rtol: &str| {
        let s = reference_summary(&[
            "sim.t_end_s=2.7".into(),
            "load.model=\"table\"".into(),
            format!("sim.rtol={rtol}"),
        ]);
        let c: Vec<_> = s.cavity_collapse_peaks.iter().map(|c| c.chamber).collect();
        assert_eq!(c, ["a2"], "table load at rtol {rtol}");
        s.peak_chamber_pressures_mpa_g.a2
    };
    let (loose, fine) = (table("1e-4"), table("1e-6"));
    assert!(
        (loose - fine).abs() <= 0.01 * fine,
        "table load: a2's pulse {loose} MPa at rtol 1e-4, {fine} at 1e-6"
    );
}

/// What the coupling step (`mechanism.step_s`: the hydraulics and rapier exchange θ, θ'
/// and the torque once per step) does to a switch against the valve events' load, for
/// a switch from low (low → middle) and one from middle (middle → high), against a
/// converged run (1.25e-5 s, 1 substep × 4 iterations; 6.25e-6 s with 4 × 4 agrees
/// within 1.2 %). Measured: at the reference's 5e-5 s × 4 × 4 the responses are 0.2 %
/// and 0.8 % short, but the set-back of the sprag cam in a valve event is 5 % and 13 %
/// short (2.76° against 3.19° for middle → high); at 2.5e-5 s, 1.3 % and 3.6 %. The
/// set-back converges with the coupling step, not with rapier's iterations: 8 substeps
/// × 4 at 5e-5 s overshoot instead (whole schedule: set-backs 26 % above 4 × 4's,
/// middle → high 9 % slower).
#[test]
fn the_response_and_the_setback_converge_in_the_coupling_step() {
    for (initial, target) in [("low", "middle"), ("middle", "high")] {
        let run = |numerics: &[&str]| {
            let mut sets = vec![
                "sim.t_end_s=0.6".to_string(),
                format!("control.initial_mode=\"{initial}\""),
                format!("control.schedule=[{{\"t_s\":0.1,\"mode\":\"{target}\"}}]"),
            ];
            sets.extend(numerics.iter().map(|s| s.to_string()));
            let w = reference_summary(&sets).switches[0].clone();
            (w.response_s.unwrap(), w.max_setback_deg)
        };
        let reference = run(&[]);
        let half = run(&["mechanism.step_s=2.5e-5"]);
        let converged = run(&[
            "mechanism.step_s=1.25e-5",
            "mechanism.contact.solver_iterations=1",
        ]);
        eprintln!(
            "{initial} → {target}: response {:.5} / {:.5} / {:.5} s, set-back {:.3} / {:.3} / {:.3}° at 5e-5 / 2.5e-5 / 1.25e-5 s",
            reference.0, half.0, converged.0, reference.1, half.1, converged.1
        );
        let rel = |x: f64, y: f64| (x - y).abs() / y;
        assert!(converged.1 > 1.0, "no set-back to compare");
        assert!(
            rel(reference.0, converged.0) <= 0.015,
            "{reference:?} vs {converged:?}"
        );
        assert!(
            rel(half.0, converged.0) <= 0.01,
            "{half:?} vs {converged:?}"
        );
        assert!(
            rel(half.1, converged.1) <= 0.05,
            "{half:?} vs {converged:?}"
        );
        // The reference step's known bias: the set-back short, by less than 15 %.
        assert!(
            reference.1 < converged.1 && rel(reference.1, converged.1) <= 0.15,
            "{reference:?} vs {converged:?}"
        );
    }
}

/// `test`'s switch responses, valve events' peak lifts and lock margins (where both held
/// the lock throughout) within 1 % of `reference`'s, the same switches reached and the
/// same number of valve events; `label` names the comparison in a failure.
fn assert_within_1_percent(label: &str, test: &Summary, reference: &Summary) {
    assert_eq!(test.switches.len(), reference.switches.len(), "{label}");
    for (x, r) in test.switches.iter().zip(&reference.switches) {
        assert_eq!(x.reached, r.reached, "{label} {}→{}", r.from, r.to);
        if let (Some(rx), Some(rr)) = (x.response_s, r.response_s) {
            assert!(
                (rx - rr).abs() <= 0.01 * rr,
                "{label} {}→{}: response {rx} s against {rr} s",
                r.from,
                r.to
            );
        }
    }
    let (mx, mr) = (
        test.mechanism.as_ref().unwrap(),
        reference.mechanism.as_ref().unwrap(),
    );
    assert_eq!(mx.valve_events.len(), mr.valve_events.len(), "{label}");
    for (x, r) in mx.valve_events.iter().zip(&mr.valve_events) {
        assert!(
            (x.peak_lift_mm - r.peak_lift_mm).abs() <= 0.01 * r.peak_lift_mm,
            "{label} event at {} s: peak {} mm against {} mm",
            r.t_open_s,
            x.peak_lift_mm,
            r.peak_lift_mm
        );
        if x.locked_throughout && r.locked_throughout {
            let (lx, lr) = (x.min_lock_margin_mm.unwrap(), r.min_lock_margin_mm.unwrap());
            assert!(
                (lx - lr).abs() <= 0.01 * lr.abs(),
                "{label} event at {} s: margin {lx} mm against {lr} mm",
                r.t_open_s
            );
        }
    }
}

/// The quiet step (`mechanism.quiet_step_s`, where the valve stays closed and the sprag
/// cam rests in its lock) against the fine step throughout: the same switch responses,
/// lock margins and peak lifts within 1 %, at the paper's two pressures over the whole
/// schedule; and the quiet step does cover a good part of the run.
#[test]
fn the_quiet_step_gives_the_fine_steps_responses_margins_and_lifts_within_1_percent() {
    for p in ["0.2", "0.1"] {
        let supply = format!("hydraulics.supply_pressure_mpa_g={p}");
        let quiet = mechanism_scene(&[&supply]);
        assert!(
            quiet.mechanism.quiet_multiple > 1,
            "the reference uses the quiet step"
        );
        let fine = mechanism_scene(&[&supply, "mechanism.quiet_step_s=5e-5"]);
        assert_eq!(fine.mechanism.quiet_multiple, 1);
        let (a, b) = (
            summarise_scene(&quiet, &run_scene(&quiet, &mut |_| true).unwrap()),
            summarise_scene(&fine, &run_scene(&fine, &mut |_| true).unwrap()),
        );
        assert_within_1_percent(&format!("{p} MPa, quiet step against fine"), &a, &b);
    }
}

/// `sim.method = "bdf"` in the coupled run, whose hydraulics advance one mechanical step
/// per call with θ, θ' frozen and the BDF history carried from call to call: the scene's
/// SDIRK2 switch responses, peak lifts and lock margins within 1 % over the first two
/// switches (low → middle, middle → high), both reached, bit-identical on a rerun.
#[test]
fn bdf_in_the_coupled_run_gives_the_dirk_methods_responses_lifts_and_margins() {
    let end = "sim.t_end_s=2.4";
    let dirk = mechanism_scene(&[end]);
    let bdf = mechanism_scene(&[end, "sim.method=\"bdf\""]);
    let run = |sc: &Scene| run_scene(sc, &mut |_| true).unwrap();
    let (ra, rb) = (run(&dirk), run(&bdf));
    assert_eq!(rb.samples, run(&bdf).samples, "bit-identical rerun");
    let (a, b) = (summarise_scene(&dirk, &ra), summarise_scene(&bdf, &rb));
    assert_eq!(a.switches.len(), 2);
    assert!(
        a.switches
            .iter()
            .chain(&b.switches)
            .all(|s| s.response_s.is_some()),
        "both switches reached with both methods"
    );
    assert_within_1_percent("BDF against SDIRK2", &b, &a);
}
