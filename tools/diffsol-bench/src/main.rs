//! diffsol on vvl's stand-alone hydraulics (the table-load scene): the same right-hand
//! side, loaded from libvvl.so (src/ffi.rs), integrated by diffsol's BDF, ESDIRK34 or
//! TR-BDF2 with nalgebra's dense LU, restarted at every mode command (the spool's
//! commanded position is the problem's parameter), and the swing angle written on the
//! scene's output grid — exactly as tools/radau_reference.py does with scipy.
//!
//! ```text
//! diffsol-bench LIBVVL SCENE OUT.csv [--method bdf|esdirk34|tr_bdf2] [--rtol R] [--t-end T]
//! ```
//!
//! Prints one JSON line: wall time of the solve, right-hand sides (those of the
//! Jacobian included), steps, rejected attempts (error test and Newton failures), LU
//! set-ups and Newton iterations.
//!
//! The Jacobian: vvl's circuit has no analytic Jacobian (vvl's own integrator takes
//! forward differences too), so diffsol is given a forward-difference Jacobian–vector
//! product, `J·v ≈ (f(x + δv) − f(x))/δ`, with `δ` scaled as vvl's differences are
//! (`√ε·max(|x_k|, s_k)/|v_k|` at the smallest over the nonzero components, `s_k`
//! the component's typical magnitude), from which diffsol assembles its dense Jacobian.
//! Tolerances as in the scipy reference: `atol_k = rtol·s_k`, quadratures (infinite
//! `s_k`) out of the error control.

use std::cell::{Cell, RefCell};
use std::ffi::{CString, c_char, c_void};
use std::rc::Rc;
use std::time::Instant;

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};

type M = NalgebraMat<f64>;
type LS = NalgebraLU<f64>;

type NewFn = unsafe extern "C" fn(*const c_char, *const c_char) -> *mut c_void;
type DimFn = unsafe extern "C" fn(*mut c_void) -> usize;
type InitialFn = unsafe extern "C" fn(*mut c_void, *mut f64);
type RhsFn = unsafe extern "C" fn(*mut c_void, f64, *const f64, f64, *mut f64);
type ScaleFn = unsafe extern "C" fn(*mut c_void, usize) -> f64;
type CommandsFn = unsafe extern "C" fn(*mut c_void, *mut f64, *mut f64, usize) -> usize;
type ScalarFn = unsafe extern "C" fn(*mut c_void) -> f64;

/// The loaded model and its right-hand side.
struct Model {
    ptr: *mut c_void,
    rhs: RhsFn,
    evals: Cell<u64>,
}

impl Model {
    fn f(&self, t: f64, x: &[f64], spool: f64, dy: &mut [f64]) {
        self.evals.set(self.evals.get() + 1);
        // SAFETY: x and dy have the model's dimension; ptr is a live model.
        unsafe { (self.rhs)(self.ptr, t, x.as_ptr(), spool, dy.as_mut_ptr()) }
    }
}

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("diffsol-bench: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err(
            "usage: diffsol-bench LIBVVL SCENE OUT.csv [--method bdf|esdirk34|tr_bdf2] [--rtol R] [--t-end T]"
                .into(),
        );
    }
    let method = arg(&args, "--method").unwrap_or_else(|| "bdf".into());
    let rtol: f64 = arg(&args, "--rtol")
        .map_or(Ok(1e-6), |s| s.parse())
        .map_err(|e| format!("--rtol: {e}"))?;
    let sets = match arg(&args, "--t-end") {
        Some(t) => format!("sim.t_end_s={t}"),
        None => String::new(),
    };
    // SAFETY: loading vvl's own library, whose initialisers are Rust's.
    let lib =
        unsafe { libloading::Library::new(&args[0]) }.map_err(|e| format!("{}: {e}", args[0]))?;
    macro_rules! sym {
        ($t:ty, $name:literal) => {
            // SAFETY: the symbol has this signature in src/ffi.rs.
            *unsafe { lib.get::<$t>($name) }.map_err(|e| format!("{e}"))?
        };
    }
    let new: NewFn = sym!(NewFn, b"vvl_standalone_new");
    let dim: DimFn = sym!(DimFn, b"vvl_standalone_dim");
    let initial: InitialFn = sym!(InitialFn, b"vvl_standalone_initial");
    let rhs: RhsFn = sym!(RhsFn, b"vvl_standalone_rhs");
    let scale_of: ScaleFn = sym!(ScaleFn, b"vvl_standalone_scale");
    let commands: CommandsFn = sym!(CommandsFn, b"vvl_standalone_commands");
    let initial_spool: ScalarFn = sym!(ScalarFn, b"vvl_standalone_initial_spool");
    let t_end_of: ScalarFn = sym!(ScalarFn, b"vvl_standalone_t_end");
    let output_step: ScalarFn = sym!(ScalarFn, b"vvl_standalone_output_step");

    let scene = CString::new(args[1].clone()).map_err(|e| e.to_string())?;
    let sets = CString::new(sets).map_err(|e| e.to_string())?;
    // SAFETY: NUL-terminated strings.
    let ptr = unsafe { new(scene.as_ptr(), sets.as_ptr()) };
    if ptr.is_null() {
        return Err(format!("{}: vvl refused the scene", args[1]));
    }
    // SAFETY: ptr is a live model for every call below.
    let n = unsafe { dim(ptr) };
    let mut y0 = vec![0.0; n];
    unsafe { initial(ptr, y0.as_mut_ptr()) };
    let scale: Vec<f64> = (0..n).map(|i| unsafe { scale_of(ptr, i) }).collect();
    let k = unsafe { commands(ptr, std::ptr::null_mut(), std::ptr::null_mut(), 0) };
    let (mut ct, mut cs) = (vec![0.0; k.max(1)], vec![0.0; k.max(1)]);
    unsafe { commands(ptr, ct.as_mut_ptr(), cs.as_mut_ptr(), k) };
    let t_end = unsafe { t_end_of(ptr) };
    let dt = unsafe { output_step(ptr) };
    let mut spool = unsafe { initial_spool(ptr) };
    for i in 0..k {
        if ct[i] <= 0.0 {
            spool = cs[i];
        }
    }
    let mut bounds = vec![0.0];
    let mut spools = vec![spool];
    for i in 0..k {
        if ct[i] > 0.0 && ct[i] < t_end {
            bounds.push(ct[i]);
            spools.push(cs[i]);
        }
    }
    bounds.push(t_end);
    let atol: Vec<f64> = scale
        .iter()
        .map(|&s| if s.is_finite() { rtol * s } else { 1.0 })
        .collect();
    let typical: Vec<f64> = scale
        .iter()
        .map(|&s| if s.is_finite() { s } else { 1.0 })
        .collect();
    let model = Rc::new(Model {
        ptr,
        rhs,
        evals: Cell::new(0),
    });
    let n_out = (t_end / dt + 1e-9).floor() as usize;
    let mut grid: Vec<f64> = (0..=n_out).map(|i| i as f64 * dt).collect();
    if *grid.last().unwrap_or(&0.0) < t_end - 1e-12 {
        grid.push(t_end);
    }
    let mut rows = vec![(0.0, y0[0])];
    let mut next = 1;
    let mut y = y0.clone();
    let mut steps = 0u64;
    // Rejected attempts (error-test and Newton failures), LU set-ups and Newton
    // iterations, from diffsol's statistics, summed over the segments.
    let (mut rejected, mut lu, mut newton) = (0usize, 0usize, 0usize);
    let start = Instant::now();
    for j in 0..bounds.len() - 1 {
        let (t0, t1) = (bounds[j], bounds[j + 1]);
        if t1 <= t0 {
            continue;
        }
        let (m1, m2) = (model.clone(), model.clone());
        let scratch = RefCell::new((vec![0.0; n], vec![0.0; n], vec![0.0; n]));
        let typ = typical.clone();
        let ystart = y.clone();
        let mut problem = OdeBuilder::<M>::new()
            .t0(t0)
            .h0(1e-7)
            .rtol(rtol)
            .atol(atol.clone())
            .p(vec![spools[j]])
            .rhs_implicit(
                move |x: &[f64], p: &[f64], t: f64, dy: &mut [f64]| m1.f(t, x, p[0], dy),
                move |x: &[f64], p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
                    let mut s = scratch.borrow_mut();
                    let (xs, f0, f1) = &mut *s;
                    let mut delta = f64::INFINITY;
                    for i in 0..n {
                        if v[i] != 0.0 {
                            delta = delta.min(x[i].abs().max(typ[i]) / v[i].abs());
                        }
                    }
                    if !delta.is_finite() {
                        jv.fill(0.0);
                        return;
                    }
                    let delta = f64::EPSILON.sqrt() * delta;
                    m2.f(t, x, p[0], f0);
                    for i in 0..n {
                        xs[i] = x[i] + delta * v[i];
                    }
                    m2.f(t, xs, p[0], f1);
                    for i in 0..n {
                        jv[i] = (f1[i] - f0[i]) / delta;
                    }
                },
            )
            .init(
                move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&ystart),
                n,
            )
            .build()
            .map_err(|e| format!("diffsol problem: {e}"))?;
        // No cap on the steps of a segment (diffsol's default, 5 000, is a few tenths
        // of a second of this circuit).
        problem.ode_options.max_number_timesteps = usize::MAX;
        macro_rules! integrate {
            ($solver:expr) => {{
                let mut solver = $solver.map_err(|e| format!("diffsol solver: {e}"))?;
                solver
                    .set_stop_time(t1)
                    .map_err(|e| format!("set_stop_time: {e}"))?;
                loop {
                    let reason = solver
                        .step()
                        .map_err(|e| format!("{method} failed at t = {}: {e}", solver.state().t))?;
                    steps += 1;
                    let t_now = solver.state().t;
                    while next < grid.len()
                        && grid[next] <= t_now + 1e-12
                        && grid[next] <= t1 + 1e-12
                    {
                        let yi = solver
                            .interpolate(grid[next].min(t_now))
                            .map_err(|e| format!("interpolate: {e}"))?;
                        rows.push((grid[next], yi[0]));
                        next += 1;
                    }
                    if matches!(reason, OdeSolverStopReason::TstopReached) {
                        break;
                    }
                }
                let st = solver.get_statistics();
                rejected += st.number_of_error_test_failures + st.number_of_nonlinear_solver_fails;
                lu += st.number_of_linear_solver_setups;
                newton += st.number_of_nonlinear_solver_iterations;
                let ys = solver.state().y;
                for i in 0..n {
                    y[i] = ys[i];
                }
            }};
        }
        match method.as_str() {
            "bdf" => integrate!(problem.bdf::<LS>()),
            "esdirk34" => integrate!(problem.esdirk34::<LS>()),
            "tr_bdf2" => integrate!(problem.tr_bdf2::<LS>()),
            other => {
                return Err(format!(
                    "--method: unknown method {other:?} (bdf, esdirk34, tr_bdf2)"
                ));
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let mut csv = String::from("t_s,swing_deg\n");
    for (t, th) in &rows {
        csv.push_str(&format!("{t:?},{:?}\n", th.to_degrees()));
    }
    std::fs::write(&args[2], csv).map_err(|e| format!("{}: {e}", args[2]))?;
    println!(
        "{}",
        serde_json::json!({
            "solver": format!("diffsol {method}"),
            "rtol": rtol,
            "wall_s": wall,
            "rhs": model.evals.get(),
            "steps": steps,
            "rejected": rejected,
            "lu_decompositions": lu,
            "newton_iterations": newton,
            "rows": rows.len(),
        })
    );
    Ok(())
}
