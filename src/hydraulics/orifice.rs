//! Sharp-edged orifice with a smooth laminar–turbulent transition.
//!
//! `Q = C_d·A·√(2/ρ) · Δp / (Δp² + p_cr²)^{1/4}`: for `|Δp| ≫ p_cr` it is the turbulent
//! law `C_d A √(2|Δp|/ρ) sign Δp`, for `|Δp| ≪ p_cr` it is linear (laminar) with the
//! finite slope `C_d A √(2/ρ)/√p_cr`. The transition pressure follows from a critical
//! Reynolds number `Re_cr` on the hydraulic diameter `D_h = √(4A/π)`:
//! `p_cr = (ρ/2)·(Re_cr·ν/(C_d·D_h))²` (the velocity `C_d·√(2Δp/ρ)` gives `Re = Re_cr`).

/// An orifice (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orifice {
    /// Discharge coefficient C_d. Typical 0.6–0.7.
    pub cd: f64,
    /// Critical Reynolds number of the transition. Typical 10–20 for sharp orifices.
    pub re_critical: f64,
}

impl Default for Orifice {
    fn default() -> Self {
        Self {
            cd: 0.65,
            re_critical: 12.0,
        }
    }
}

impl Orifice {
    /// Transition pressure p_cr (Pa) for area `a` (m²), density `rho`, viscosity `nu`.
    pub fn p_critical(&self, a: f64, rho: f64, nu: f64) -> f64 {
        let dh = (4.0 * a / std::f64::consts::PI).sqrt().max(1e-9);
        0.5 * rho * (self.re_critical * nu / (self.cd * dh)).powi(2)
    }

    /// Flow (m³/s) and its derivative dQ/dΔp for area `a` (m²) and `dp` (Pa), for an oil
    /// of density `rho` and kinematic viscosity `nu` ([`OrificeLaw::flow`]).
    pub fn flow(&self, a: f64, dp: f64, rho: f64, nu: f64) -> (f64, f64) {
        self.law(rho, nu).flow(a, dp)
    }
}

/// An [`Orifice`]'s law for one oil (density and viscosity folded in): its per-oil
/// constants taken once (the circuit keeps one per run). With
/// `d_h = √(4A/π)`, `p_cr = ½ρ(Re_cr·ν/(C_d·d_h))² = c_cr/A`, `c_cr = ½ρ(Re_cr·ν/C_d)²·π/4`
/// (the hydraulic diameter's floor of 1 nm an area's floor of `π/4·10⁻¹⁸ m²`), and
/// `Q = C_d√(2/ρ)·A·Δp/(Δp² + p_cr²)^¼`: no square root of the area and one division
/// fewer per orifice in the circuit's right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrificeLaw {
    /// `C_d·√(2/ρ)` (m^1.5/kg^0.5).
    k: f64,
    /// `c_cr = p_cr·A` (N).
    pc_area: f64,
}

/// The area below which the hydraulic diameter is held at 1 nm (m²).
const AREA_FLOOR_M2: f64 = std::f64::consts::FRAC_PI_4 * 1e-18;

impl Orifice {
    /// The law for an oil of density `rho` (kg/m³) and kinematic viscosity `nu` (m²/s).
    pub fn law(&self, rho: f64, nu: f64) -> OrificeLaw {
        OrificeLaw {
            k: self.cd * (2.0 / rho).sqrt(),
            pc_area: 0.5
                * rho
                * (self.re_critical * nu / self.cd).powi(2)
                * std::f64::consts::FRAC_PI_4,
        }
    }
}

impl OrificeLaw {
    /// The transition pressure p_cr (Pa) for area `a` (m²): [`Orifice::p_critical`].
    pub fn p_critical(&self, a: f64) -> f64 {
        self.pc_area / a.max(AREA_FLOOR_M2)
    }

    /// Flow (m³/s) and its derivative dQ/dΔp for area `a` (m²) and `dp` (Pa).
    pub fn flow(&self, a: f64, dp: f64) -> (f64, f64) {
        if a <= 0.0 {
            return (0.0, 0.0);
        }
        let pc = self.p_critical(a);
        let k = self.k * a;
        let s = dp * dp + pc * pc;
        let quarter = s.sqrt().sqrt(); // s^{1/4} (sqrt is far cheaper than powf)
        // d/dΔp [Δp (Δp²+pc²)^(-1/4)] = (Δp²+pc²)^(-5/4) (Δp²/2 + pc²)
        (
            k * dp / quarter,
            k * (0.5 * dp * dp + pc * pc) / (s * quarter),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oils_critical_pressure_is_the_hydraulic_diameters() {
        // c_cr/A against ½ρ(Re_cr·ν/(C_d·d_h))² with d_h = √(4A/π) (floored at 1 nm),
        // below and above the floor.
        let o = Orifice::default();
        for (rho, nu) in [(860.0, 12e-6), (870.0, 60e-6), (850.0, 6e-6)] {
            let law = o.law(rho, nu);
            for a in [1e-22, 1e-18, 1e-12, 1e-9, 1e-7, 3e-6] {
                let (got, want) = (law.p_critical(a), o.p_critical(a, rho, nu));
                assert!((got - want).abs() <= 1e-14 * want, "{a}: {got} vs {want}");
            }
            assert_eq!(law.flow(0.0, 1e5), (0.0, 0.0));
            assert_eq!(o.flow(1e-7, 3e4, rho, nu), law.flow(1e-7, 3e4));
        }
    }

    #[test]
    fn turbulent_and_laminar_limits() {
        let o = Orifice::default();
        let (rho, nu) = (860.0, 12e-6);
        let a = std::f64::consts::PI * 0.25e-6; // 1 mm diameter
        let pc = o.p_critical(a, rho, nu);
        assert!(pc > 0.0 && pc < 1e3, "{pc}");
        let dp = 1e5;
        let turb = o.cd * a * (2.0 * dp / rho).sqrt();
        let (q, _) = o.flow(a, dp, rho, nu);
        assert!((q - turb).abs() / turb < 1e-4, "{q} vs {turb}");
        let (qn, _) = o.flow(a, -dp, rho, nu);
        assert_eq!(qn, -q);
        // Finite slope at zero, equal to the laminar law.
        let (q0, d0) = o.flow(a, 0.0, rho, nu);
        assert_eq!(q0, 0.0);
        assert!((d0 - o.cd * a * (2.0 / rho).sqrt() / pc.sqrt()).abs() / d0 < 1e-12);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let o = Orifice::default();
        for dp in [-3e5, -50.0, 0.0, 3.0, 400.0, 2e5] {
            let (_, d) = o.flow(1e-7, dp, 860.0, 12e-6);
            let h = 1e-3 * (dp.abs() + 1.0);
            let fd = (o.flow(1e-7, dp + h, 860.0, 12e-6).0 - o.flow(1e-7, dp - h, 860.0, 12e-6).0)
                / (2.0 * h);
            assert!((d - fd).abs() <= 1e-6 * d.abs(), "Δp = {dp}: {d} vs {fd}");
        }
    }
}
