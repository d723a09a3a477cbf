#![warn(missing_docs)]
// `!(x > 0.0)` is how this crate rejects NaN together with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! # vvl — a simulator for a 3-step variable valve lift mechanism
//!
//! A camshaft drives an intermediate cam whose pivot is set by a sprag cam, turned by a
//! hydraulic rotary vane actuator; the sprag cam self-locks on flat facets. The
//! library is organised by parts:
//!
//! * [`geometry`] — convex outlines, the support function, the self-lock check;
//! * [`hydraulics`] — the lumped actuator model;
//! * [`mechanism`] — cam lobes from lift tables, the analytic valve-train chain, the
//!   rapier mechanism;
//! * [`scene`] — input files → checked domain types, errors with key paths;
//! * [`coupling`] — a run: the stand-alone actuator with the table load, or the
//!   actuator coupled to the rapier mechanism with the contact load;
//! * [`run`] — a scene's run from end to end ([`run::run_scene`], [`run::summarise_scene`]);
//! * [`calibrate`] — the calibration of the reference design to the paper's simulation;
//!   [`sensitivity`] — one-at-a-time sensitivity to the assumed parameters;
//!   [`predict`] — the model's predictions against the operating conditions;
//!   [`study`] — many runs of a scene over threads, the runner beneath both;
//! * [`record`] — JSON/CSV/Rerun outputs, atomic writes, golden comparison;
//! * [`ffi`] — a C interface to the right-hand side, for independent reference solvers.
//!
//! Everything inside is SI; units appear in file keys and report keys.

pub mod calibrate;
pub mod coupling;
pub mod error;
pub mod ffi;
pub mod fuzzing;
pub mod geometry;
pub mod hydraulics;
pub mod map;
pub mod mechanism;
mod named;
pub mod predict;
pub mod record;
pub mod run;
pub mod scene;
pub mod sensitivity;
pub mod study;
pub mod sweep;
pub mod tolerance;
pub mod validate;

pub use error::{Error, Result};
