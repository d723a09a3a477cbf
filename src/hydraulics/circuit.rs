//! The hydraulic circuit: supply, 3-position valve, lines, pilot-operated check valve,
//! the four chambers with their conduits and leakage paths, port C.
//!
//! ```text
//! gallery p_s ─[feed]─ P ─┬─[P→A]─ line A ─[port A]──────────── a1 ═conduit═ a2 ─┐
//!                           │          └─[A→T]─ tank                              [port C(θ)]
//!                           └─[P→B]─ line B ─[check valve, pilot A]─ b1 ═conduit═ b2 ─┤
//!                                      └─[B→T]─ tank          line C ─[C→T]─ tank ──┘
//! ```
//! plus leakage a1→b1, a2→b2 (vanes) and a1→b2, a2→b1 (shoes).
//!
//! **Continuity** (eq 3) for each chamber and line volume `i`, with net inflow
//! `N_i = Σ Q_in − Σ Q_out − V̇_i(θ')` (`V̇_a = K_V·θ'`, `V̇_b = −K_V·θ'`):
//! `dp_i/dt = K_eff(p_i)/V_i(θ) · σ_i·N_i`.
//!
//! **Cavitation**: `σ_i = 1` when `N_i ≥ 0`, else `S((p_i − p_v)/δ_cav)` with the C¹
//! smoothstep `S`: a chamber being emptied cannot fall below the vapour pressure `p_v`;
//! the part `(1 − σ_i)·N_i` of the net flow opens a vapour/air cavity instead of
//! compressing oil. Simplification (stated): the cavity volume is not tracked, so a
//! cavity collapses as soon as the net flow turns positive.
//!
//! **Volume bookkeeping**: quadrature states integrate the supply inflow, the tank
//! outflow, the compressed volume `Σ σ_i N_i·(…)` and the cavity volume; the geometric
//! volume of the four chambers is constant (`V_a + V_b` does not depend on θ), so
//! `V_supply − V_tank = V_compression + V_cavity + ΔV_geometric` must hold to rounding
//! if every internal flow leaves one volume and enters another.
//!
//! **Supply**: the engine's oil gallery at `p_s` (the oil pressure the engine's pump and
//! relief valve hold there) feeds the valve's supply port P through a feed drilling, an
//! orifice of area `A_feed`: `Q_supply = orifice(A_feed, p_s − p_P)`, so the pressure at
//! P falls with the flow drawn (the switching flow, and the leakage when the rotor is
//! stalled). The pump's own characteristic is neglected: the actuator draws under
//! 1 l/min from a pump delivering tens of l/min.
//!
//! Pressures are gauge (Pa); the fluid's bulk modulus is evaluated at `p + p_atm`.
//!
//! ## State layout
//! [`Layout`] places the circuit's states from an offset `base` (the stand-alone run
//! puts θ, θ' before them):
//!
//! | index | state | unit |
//! |---|---|---|
//! | base+0..4 | p_a1, p_a2, p_b1, p_b2 | Pa |
//! | base+4..7 | line pressures p_A, p_B, p_C | Pa |
//! | base+7 | spool position s | – |
//! | base+8 | check valve opening x | – |
//! | base+9 | supply port pressure p_P (behind the feed orifice) | Pa |
//! | then, if `conduit_inertance` | conduit flows Q_a1→a2, Q_b1→b2 | m³/s |
//! | last 4 | ∫Q_supply, ∫Q_tank, compressed volume, cavity volume | m³ |

use super::check_valve::{PilotCheckValve, smoothstep};
use super::conduit::Conduit;
use super::fluid::Fluid;
use super::orifice::{Orifice, OrificeLaw};
use super::port_c::PortCGeometry;
use super::rotor::RotorGeometry;
use super::valve::DirectionalValve;

crate::named::named_set! {
    /// The four chambers of the double-vane rotor (`[shoe 1] a1 [vane 1] b1 [shoe 2] a2
    /// [vane 2] b2` in the +θ direction).
    pub enum Chamber, per PerChamber {
        /// Fed by port A; grows with θ.
        A1 = "a1",
        /// Joined to a1 by the conduit; drained through port C above θ_middle.
        A2 = "a2",
        /// Fed by port B through the check valve; shrinks with θ.
        B1 = "b1",
        /// Joined to b1 by the conduit; drained through port C below θ_middle.
        B2 = "b2",
    }
}

crate::named::named_set! {
    /// The lines between the directional valve and the rotor.
    pub enum Line, per PerLine {
        /// Line A: valve → port A → a1.
        A = "A",
        /// Line B: valve → check valve → b1.
        B = "B",
        /// Line C: port C → valve → tank.
        C = "C",
    }
}

impl Chamber {
    /// The chambers on the a side (pressure there turns the rotor towards θ_max).
    pub fn is_a(self) -> bool {
        matches!(self, Chamber::A1 | Chamber::A2)
    }

    /// The name of its pressure state, for diagnoses.
    pub fn state_name(self) -> &'static str {
        match self {
            Chamber::A1 => "pressure of chamber a1",
            Chamber::A2 => "pressure of chamber a2",
            Chamber::B1 => "pressure of chamber b1",
            Chamber::B2 => "pressure of chamber b2",
        }
    }
}

impl Line {
    /// The name of its pressure state, for diagnoses.
    pub fn state_name(self) -> &'static str {
        match self {
            Line::A => "pressure of line A",
            Line::B => "pressure of line B",
            Line::C => "pressure of line C",
        }
    }
}

/// Litres per minute in one m³/s.
pub const LPM_PER_M3_S: f64 = 60_000.0;

/// Typical magnitude of a pressure state for the error norm (Pa): a pressure's absolute
/// tolerance is `atol = rtol × 0.3 MPa`, 30 Pa at the reference's rtol 1e-4 (0.015 % of
/// the 0.2 MPa supply). A numerical setting chosen by convergence, measured on the
/// reference schedule (2026-12-20) against the same run at rtol 1e-6: with 0.1 MPa
/// (10 Pa) the integrator resolved every 10–20 kPa transient that the sprag cam's
/// micro-motion in its lock pumps into a drained chamber to 10 Pa; 0.3 MPa takes 21 %
/// fewer integrator steps, 26 % fewer circuit evaluations and 36 % fewer LU
/// factorisations, with the switch responses the same on the output grid and every
/// chamber's peak pressure within 2 % of rtol 1e-6's (a2 0.304 against 0.309 MPa). 1 MPa
/// (100 Pa) saved 33 % of the steps but under-resolved the pressure ringing in a2 at
/// the high → middle switch's rebound: its peak came out 0.649 MPa, twice the converged
/// 0.31 MPa (peaks on the output rows then; taken at every integrator step since, they
/// show that pulse, a2's collapsing cavity, not to converge in the coupling step:
/// docs/model.md, *Known numerical error*).
pub const PRESSURE_SCALE_PA: f64 = 3e5;
/// Typical magnitude of a conduit flow state for the error norm (m³/s).
pub const FLOW_SCALE_M3_S: f64 = 1e-5;

/// Circuit parameters (SI, gauge pressures).
#[derive(Debug, Clone, PartialEq)]
pub struct CircuitParams {
    /// The oil.
    pub fluid: Fluid,
    /// Oil temperature (°C).
    pub oil_temperature_c: f64,
    /// Gallery (supply) pressure p_s (Pa, gauge).
    pub supply_pressure_pa: f64,
    /// Area of the feed orifice from the gallery to the valve's port P (m²).
    pub feed_area_m2: f64,
    /// Tank pressure (Pa, gauge).
    pub tank_pressure_pa: f64,
    /// Rotor and housing.
    pub rotor: RotorGeometry,
    /// Port C.
    pub port_c: PortCGeometry,
    /// Directional valve.
    pub valve: DirectionalValve,
    /// Check valve in line B.
    pub check_valve: PilotCheckValve,
    /// Port A passage area (m²), line A → a1.
    pub port_a_area_m2: f64,
    /// Orifice law of every orifice.
    pub orifice: Orifice,
    /// Conduits a1–a2 and b1–b2.
    pub conduit: Conduit,
    /// Model the conduits' inertance (flows as states).
    pub conduit_inertance: bool,
    /// Volumes of lines P, A, B, C (m³).
    pub line_volume_m3: [f64; 4],
    /// Pressure band above the vapour pressure over which a draining volume stops
    /// compressing oil δ_cav (Pa).
    pub cavitation_band_pa: f64,
}

/// Indices of the states (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Chamber pressures.
    pub chambers: PerChamber<usize>,
    /// Line pressures.
    pub lines: PerLine<usize>,
    /// Spool position.
    pub spool: usize,
    /// Check valve opening.
    pub check: usize,
    /// Supply port pressure p_P, behind the feed orifice.
    pub supply_line: usize,
    /// Conduit flows a1→a2, b1→b2, when inertance is modelled.
    pub conduits: Option<[usize; 2]>,
    /// Quadratures: ∫Q_supply, ∫Q_tank, compressed volume, cavity volume.
    pub quadratures: [usize; 4],
    /// One past the last index.
    pub end: usize,
}

impl Layout {
    /// The layout for `params`, starting at `base`.
    pub fn new(params: &CircuitParams, base: usize) -> Self {
        let supply_line = base + 9;
        let mut i = base + 10;
        let conduits = params.conduit_inertance.then(|| {
            i += 2;
            [i - 2, i - 1]
        });
        let quadratures = [i, i + 1, i + 2, i + 3];
        Layout {
            chambers: PerChamber([base, base + 1, base + 2, base + 3]),
            lines: PerLine([base + 4, base + 5, base + 6]),
            spool: base + 7,
            check: base + 8,
            supply_line,
            conduits,
            quadratures,
            end: i + 4,
        }
    }

    /// Name of state `i` (for diagnoses), or None outside the circuit.
    pub fn name(&self, i: usize) -> Option<&'static str> {
        const Q: [&str; 4] = [
            "supplied volume",
            "drained volume",
            "compressed volume",
            "cavity volume",
        ];
        if let Some((c, _)) = self.chambers.iter().find(|(_, j)| **j == i) {
            return Some(c.state_name());
        }
        if let Some((l, _)) = self.lines.iter().find(|(_, j)| **j == i) {
            return Some(l.state_name());
        }
        if let Some(k) = self.quadratures.iter().position(|&c| c == i) {
            return Some(Q[k]);
        }
        if let Some(c) = self.conduits {
            if c[0] == i {
                return Some("flow in conduit a1-a2");
            }
            if c[1] == i {
                return Some("flow in conduit b1-b2");
            }
        }
        if self.supply_line == i {
            return Some("pressure of the supply port P");
        }
        if i == self.spool {
            return Some("spool position");
        }
        if i == self.check {
            return Some("check valve opening");
        }
        None
    }

    /// Typical magnitude of state `i` for the error norm (∞: left out of it).
    pub fn tolerance_scale(&self, i: usize) -> f64 {
        if self.quadratures.contains(&i) {
            f64::INFINITY
        } else if self.conduits.is_some_and(|c| c.contains(&i)) {
            FLOW_SCALE_M3_S
        } else if i == self.spool || i == self.check {
            1.0
        } else {
            PRESSURE_SCALE_PA
        }
    }
}

/// Flows of one evaluation (m³/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flows {
    /// Into a1 through port A.
    pub port_a: f64,
    /// Into b1 through the check valve.
    pub port_b: f64,
    /// Out of the chambers through port C (from b2 or a2).
    pub port_c: f64,
    /// Total internal leakage a → b (vanes + shoes).
    pub leakage: f64,
    /// From the supply.
    pub supply: f64,
    /// To the tank.
    pub tank: f64,
    /// Conduit a1 → a2.
    pub conduit_a: f64,
    /// Conduit b1 → b2.
    pub conduit_b: f64,
}

/// What an evaluation returns besides the derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CircuitOutput {
    /// Drive torque on the rotor (N·m).
    pub drive_torque: f64,
    /// The flows.
    pub flows: Flows,
    /// Target opening of the check valve.
    pub check_target: f64,
    /// Whether any chamber is within the cavitation band.
    pub cavitating: bool,
}

/// The circuit with its temperature-dependent properties evaluated once.
#[derive(Debug, Clone, PartialEq)]
pub struct Circuit {
    /// Parameters.
    pub params: CircuitParams,
    /// State layout.
    pub layout: Layout,
    /// Density ρ (kg/m³).
    pub rho: f64,
    /// Kinematic viscosity ν (m²/s).
    pub nu: f64,
    /// Dynamic viscosity μ (Pa·s).
    pub mu: f64,
    /// Vapour pressure, gauge (Pa).
    pub p_vapour: f64,
    /// The orifice law for this oil.
    orifice_law: OrificeLaw,
}

impl Circuit {
    /// Builds the circuit with its states from `base`.
    pub fn new(params: CircuitParams, base: usize) -> Self {
        let layout = Layout::new(&params, base);
        let f = &params.fluid;
        let nu = f.kinematic_viscosity(params.oil_temperature_c);
        Circuit {
            rho: f.density_kg_m3,
            nu,
            mu: f.density_kg_m3 * nu,
            p_vapour: f.vapour_pressure_pa - f.p_atm_pa,
            orifice_law: params.orifice.law(f.density_kg_m3, nu),
            layout,
            params,
        }
    }

    /// Initial state for a rotor resting in `mode`'s position: the spool in place, the
    /// supplied volumes at supply pressure, the drained ones at tank pressure, the
    /// check valve open if line B is supplied.
    pub fn initial_state(&self, mode: super::valve::Mode, y: &mut [f64]) {
        use super::valve::Mode;
        let (ps, pt) = (self.params.supply_pressure_pa, self.params.tank_pressure_pa);
        let l = &self.layout;
        let (pa, pb) = match mode {
            Mode::High => (pt, ps),
            Mode::Middle => (ps, ps),
            Mode::Low => (ps, pt),
        };
        for (c, &i) in l.chambers.iter() {
            y[i] = if c.is_a() { pa } else { pb };
        }
        y[l.lines[Line::A]] = pa;
        y[l.lines[Line::B]] = pb;
        y[l.lines[Line::C]] = pt;
        y[l.spool] = mode.spool();
        y[l.check] = if mode == Mode::Low { 0.0 } else { 1.0 };
        y[l.supply_line] = ps;
        if let Some(c) = l.conduits {
            y[c[0]] = 0.0;
            y[c[1]] = 0.0;
        }
        for &q in &l.quadratures {
            y[q] = 0.0;
        }
    }

    fn orifice(&self, a: f64, dp: f64) -> f64 {
        self.orifice_law.flow(a, dp).0
    }

    /// Right-hand side of the circuit's states for rotor angle `theta` (rad) and speed
    /// `omega` (rad/s), spool command `spool_target`; writes `dy` at the layout's indices.
    pub fn eval(
        &self,
        theta: f64,
        omega: f64,
        y: &[f64],
        spool_target: f64,
        dy: &mut [f64],
    ) -> CircuitOutput {
        let p = &self.params;
        let l = &self.layout;
        let [a1, a2, b1, b2] = l.chambers.map(|i| y[i]).0;
        let [pa, pb, pc] = l.lines.map(|i| y[i]).0;
        let s = y[l.spool];
        let x = y[l.check];
        let pt = p.tank_pressure_pa;

        // Supply port, behind the feed orifice.
        let pp = y[l.supply_line];
        // Directional valve.
        let va = p.valve.areas(s);
        let q_pa = self.orifice(va.p_a, pp - pa);
        let q_at = self.orifice(va.a_t, pa - pt);
        let q_pb = self.orifice(va.p_b, pp - pb);
        let q_bt = self.orifice(va.b_t, pb - pt);
        let q_ct = self.orifice(va.c_t, pc - pt);
        // Ports.
        let q_a1 = self.orifice(p.port_a_area_m2, pa - a1);
        let q_b1 = self.orifice(p.check_valve.area(x), pb - b1);
        let (area_b2, area_a2) = p.port_c.open_area(theta);
        let q_c_b2 = self.orifice(area_b2, b2 - pc);
        let q_c_a2 = self.orifice(area_a2, a2 - pc);
        // Conduits.
        let r = p.conduit.resistance(self.mu);
        let (q_a12, q_b12) = match l.conduits {
            Some([ia, ib]) => {
                let ind = p.conduit.inertance(self.rho);
                dy[ia] = (a1 - a2 - r * y[ia]) / ind;
                dy[ib] = (b1 - b2 - r * y[ib]) / ind;
                (y[ia], y[ib])
            }
            None => ((a1 - a2) / r, (b1 - b2) / r),
        };
        // Leakage.
        let leak = p.rotor.leakage([a1, a2, b1, b2], omega, self.mu);
        let kv_w = p.rotor.k_t() * omega;

        // Net inflows N_i.
        let n_a1 = q_a1 - q_a12 - leak.a1_b1 - leak.a1_b2 - kv_w;
        let n_a2 = q_a12 - q_c_a2 - leak.a2_b2 - leak.a2_b1 - kv_w;
        let n_b1 = q_b1 - q_b12 + leak.a1_b1 + leak.a2_b1 + kv_w;
        let n_b2 = q_b12 - q_c_b2 + leak.a2_b2 + leak.a1_b2 + kv_w;
        let n_la = q_pa - q_at - q_a1;
        let n_lb = q_pb - q_bt - q_b1;
        let n_lc = q_c_a2 + q_c_b2 - q_ct;
        let (va_ch, vb_ch) = p.rotor.volumes(theta);
        let [vp, vla, vlb, vlc] = p.line_volume_m3;

        let mut compressed = 0.0;
        let mut cavity = 0.0;
        let mut cavitating = false;
        let mut volume = |i: usize, pr: f64, v: f64, n: f64, dy: &mut [f64]| {
            let sigma = if n >= 0.0 {
                1.0
            } else {
                smoothstep((pr - self.p_vapour) / p.cavitation_band_pa)
            };
            if pr < self.p_vapour + p.cavitation_band_pa && l.chambers.values().any(|&c| c == i) {
                cavitating = true;
            }
            let k = p.fluid.effective_bulk_modulus(pr + p.fluid.p_atm_pa);
            dy[i] = k / v * sigma * n;
            compressed += sigma * n;
            cavity += (1.0 - sigma) * n;
        };
        volume(l.chambers[Chamber::A1], a1, va_ch, n_a1, dy);
        volume(l.chambers[Chamber::A2], a2, va_ch, n_a2, dy);
        volume(l.chambers[Chamber::B1], b1, vb_ch, n_b1, dy);
        volume(l.chambers[Chamber::B2], b2, vb_ch, n_b2, dy);
        volume(l.lines[Line::A], pa, vla, n_la, dy);
        volume(l.lines[Line::B], pb, vlb, n_lb, dy);
        volume(l.lines[Line::C], pc, vlc, n_lc, dy);
        let q_supply = self.orifice(p.feed_area_m2, p.supply_pressure_pa - pp);
        volume(l.supply_line, pp, vp, q_supply - q_pa - q_pb, dy);
        let q_tank = q_at + q_bt + q_ct;

        dy[l.spool] = p.valve.spool_rate(s, spool_target);
        let check_target = p.check_valve.target_opening(pb, b1, pa);
        dy[l.check] = p.check_valve.opening_rate(x, check_target);
        let [iq_s, iq_t, iq_c, iq_v] = l.quadratures;
        dy[iq_s] = q_supply;
        dy[iq_t] = q_tank;
        dy[iq_c] = compressed;
        dy[iq_v] = cavity;

        CircuitOutput {
            drive_torque: p.rotor.drive_torque(a1, a2, b1, b2),
            flows: Flows {
                port_a: q_a1,
                port_b: q_b1,
                port_c: q_c_a2 + q_c_b2,
                leakage: leak.a1_b1 + leak.a2_b2 + leak.a1_b2 + leak.a2_b1,
                supply: q_supply,
                tank: q_tank,
                conduit_a: q_a12,
                conduit_b: q_b12,
            },
            check_target,
            cavitating,
        }
    }

    /// Volume balance of a state `y` whose quadratures started at 0.
    pub fn volume_balance(&self, y: &[f64]) -> VolumeBalance {
        let [supply, tank, compressed, cavity] = self.layout.quadratures.map(|i| y[i]);
        VolumeBalance {
            supply_m3: supply,
            tank_m3: tank,
            compressed_m3: compressed,
            cavity_m3: cavity,
            residual_m3: supply - tank - compressed - cavity,
        }
    }
}

/// The oil volume balance over a run (m³): what came from the supply, went to the tank,
/// was compressed in the volumes and opened as cavities. The chambers' geometric volume
/// is constant, so `residual = supply − tank − compressed − cavity` is rounding only.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct VolumeBalance {
    /// ∫ Q_supply dt.
    pub supply_m3: f64,
    /// ∫ Q_tank dt.
    pub tank_m3: f64,
    /// ∫ Σ (V_i/K_i)·dp_i/dt dt.
    pub compressed_m3: f64,
    /// ∫ Σ (1 − σ_i)·N_i dt (cavities opened, negative).
    pub cavity_m3: f64,
    /// The residual.
    pub residual_m3: f64,
}

impl VolumeBalance {
    /// Residual relative to the oil that passed through (supply + tank).
    pub fn relative_residual(&self) -> f64 {
        self.residual_m3.abs() / (self.supply_m3.abs() + self.tank_m3.abs()).max(f64::MIN_POSITIVE)
    }
}
