//! A C interface to the stand-alone model's right-hand side (the scene with its table
//! load, `load.model = table` forced), so that an independent
//! solver (tools/radau_reference.py: scipy's Radau through ctypes) integrates exactly
//! the same equations. Not used by the simulator itself.
//!
//! ```text
//! m = vvl_standalone_new("scenes/reference.json", "sim.t_end_s=1\n…")  // NULL on error
//! n = vvl_standalone_dim(m)
//! vvl_standalone_initial(m, y)                 // y[n]
//! vvl_standalone_rhs(m, t, y, spool, dy)       // dy[n]; spool = commanded position
//! vvl_standalone_scale(m, i)                   // typical magnitude (inf: quadrature)
//! vvl_standalone_commands(m, t[], spool[], k)  // the schedule; returns its length
//! vvl_standalone_initial_spool(m), vvl_standalone_t_end(m), vvl_standalone_output_step(m)
//! vvl_standalone_free(m)
//! ```
//! The last error message is printed to stderr by `vvl_standalone_new`.

use std::ffi::{CStr, c_char};
use std::path::Path;

use crate::coupling::{RunSetup, Standalone, THETA, TableLoad};
use crate::hydraulics::{Circuit, OdeSystem};
use crate::scene::load_scene;

/// A loaded scene with its circuit and table load, for the C interface.
pub struct FfiModel {
    setup: RunSetup,
    load: TableLoad,
    circuit: Circuit,
}

impl FfiModel {
    fn system(&self, spool: f64) -> Standalone<'_> {
        Standalone {
            circuit: &self.circuit,
            rotor: &self.setup.rotor,
            load: &self.load,
            spool_target: spool,
        }
    }
}

/// Loads a scene with newline-separated `--set` overrides (`sets` may be NULL).
///
/// # Safety
/// `path` and `sets` must be NUL-terminated strings (or `sets` NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_new(
    path: *const c_char,
    sets: *const c_char,
) -> *mut FfiModel {
    if path.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: the caller passes NUL-terminated strings.
    let path = unsafe { CStr::from_ptr(path) }
        .to_string_lossy()
        .into_owned();
    let sets: Vec<String> = if sets.is_null() {
        Vec::new()
    } else {
        // SAFETY: as above.
        unsafe { CStr::from_ptr(sets) }
            .to_string_lossy()
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(str::to_string)
            .collect()
    };
    let mut sets = sets;
    sets.push("load.model=\"table\"".to_string());
    match load_scene(Path::new(&path), &sets) {
        Ok(scene) if scene.setup.advance_when_held => {
            eprintln!(
                "error: {}: control.advance_when_held: the stand-alone model for a peer solver runs the fixed schedule; set it false",
                path
            );
            std::ptr::null_mut()
        }
        Ok(scene) => {
            let circuit = Circuit::new(scene.setup.circuit.clone(), 2);
            let Some(load) = scene.table else {
                return std::ptr::null_mut();
            };
            Box::into_raw(Box::new(FfiModel {
                setup: scene.setup,
                load,
                circuit,
            }))
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::ptr::null_mut()
        }
    }
}

/// Frees a model.
///
/// # Safety
/// `m` must come from [`vvl_standalone_new`] and not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_free(m: *mut FfiModel) {
    if !m.is_null() {
        // SAFETY: `m` came from Box::into_raw.
        drop(unsafe { Box::from_raw(m) });
    }
}

/// State dimension.
///
/// # Safety
/// `m` must be a live model.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_dim(m: *const FfiModel) -> usize {
    // SAFETY: live model.
    unsafe { &*m }.circuit.layout.end
}

/// Initial state into `y` (dim values).
///
/// # Safety
/// `m` live, `y` valid for dim writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_initial(m: *const FfiModel, y: *mut f64) {
    // SAFETY: live model; y has dim elements.
    let m = unsafe { &*m };
    let n = m.circuit.layout.end;
    let y = unsafe { std::slice::from_raw_parts_mut(y, n) };
    y.fill(0.0);
    m.circuit.initial_state(m.setup.initial_mode, y);
    y[THETA] = m.setup.initial_swing;
}

/// Right-hand side `dy = f(t, y)` with the spool commanded to `spool`.
///
/// # Safety
/// `m` live, `y` and `dy` valid for dim elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_rhs(
    m: *const FfiModel,
    t: f64,
    y: *const f64,
    spool: f64,
    dy: *mut f64,
) {
    // SAFETY: live model; y, dy have dim elements.
    let m = unsafe { &*m };
    let n = m.circuit.layout.end;
    let (y, dy) = unsafe {
        (
            std::slice::from_raw_parts(y, n),
            std::slice::from_raw_parts_mut(dy, n),
        )
    };
    m.system(spool).eval(t, y, dy);
}

/// Typical magnitude of state `i` (infinite for quadratures).
///
/// # Safety
/// `m` live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_scale(m: *const FfiModel, i: usize) -> f64 {
    // SAFETY: live model.
    unsafe { &*m }.system(0.0).tolerance_scale(i)
}

/// Copies up to `k` commands (time, spool position) and returns how many there are.
///
/// # Safety
/// `m` live, `t` and `spool` valid for `k` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_commands(
    m: *const FfiModel,
    t: *mut f64,
    spool: *mut f64,
    k: usize,
) -> usize {
    // SAFETY: live model, buffers of k elements.
    let m = unsafe { &*m };
    for (i, c) in m.setup.schedule.iter().take(k).enumerate() {
        unsafe {
            *t.add(i) = c.t_s;
            *spool.add(i) = c.mode.spool();
        }
    }
    m.setup.schedule.len()
}

/// Spool position of the initial mode.
///
/// # Safety
/// `m` live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_initial_spool(m: *const FfiModel) -> f64 {
    // SAFETY: live model.
    unsafe { &*m }.setup.initial_mode.spool()
}

/// End time (s).
///
/// # Safety
/// `m` live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_t_end(m: *const FfiModel) -> f64 {
    // SAFETY: live model.
    unsafe { &*m }.setup.t_end
}

/// Output step (s).
///
/// # Safety
/// `m` live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vvl_standalone_output_step(m: *const FfiModel) -> f64 {
    // SAFETY: live model.
    unsafe { &*m }.setup.output_step
}
