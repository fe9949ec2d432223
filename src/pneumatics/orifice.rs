//! Compressible mass flow through an orifice (Richer & Hurmuzlu 2000, Part I, eq. 11; the
//! Saint-Venant form, PARAMETERS.md §2):
//!
//! - choked, `P_d/P_u ≤ P_cr`: `ṁ = C_f A C1 P_u / √T`
//! - subsonic: `ṁ = C_f A C2 (P_u/√T) (P_d/P_u)^(1/k) √(1 − (P_d/P_u)^((k−1)/k))`
//!
//! The two branches meet exactly at the critical ratio (continuous). Near `P_d/P_u → 1` the
//! subsonic law has an infinite slope, which makes a closed valve's chamber infinitely stiff;
//! above `LAMINAR_RATIO` the flow is continued linearly in the pressure difference (matching
//! value at the junction), a standard regularisation that changes the flow by less than the
//! model's accuracy there.

use super::gas::Gas;

/// Pressure ratio above which the flow is continued linearly to zero at equal pressures.
pub const LAMINAR_RATIO: f64 = 0.999;

/// Mass flow (kg/s) from `p_from` to `p_to` (absolute Pa) through effective area `area_m2`
/// (discharge coefficient included). Negative when the flow runs backwards.
/// Builds the constants each call; hot loops keep an [`OrificeLaw`].
pub fn mass_flow(gas: &Gas, area_m2: f64, p_from: f64, p_to: f64) -> f64 {
    OrificeLaw::new(gas).mass_flow(area_m2, p_from, p_to).0
}

/// The orifice law with its gas constants folded in once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrificeLaw {
    inv_k: f64,
    critical_ratio: f64,
    /// `C1 / √T`.
    choked: f64,
    /// `C2 / √T`.
    subsonic: f64,
    /// `C2 φ(r_l) / ((1 − r_l) √T)`: the laminar continuation's conductance per area.
    laminar: f64,
}

impl OrificeLaw {
    /// The constants for `gas`.
    pub fn new(gas: &Gas) -> Self {
        let sqrt_t = gas.temperature_k.sqrt();
        let inv_k = 1.0 / gas.heat_ratio;
        let phi = |r: f64| {
            let a = r.powf(inv_k);
            a * (1.0 - r / a).max(0.0).sqrt()
        };
        let subsonic = gas.subsonic_coefficient() / sqrt_t;
        Self {
            inv_k,
            critical_ratio: gas.critical_ratio(),
            choked: gas.choked_coefficient() / sqrt_t,
            subsonic,
            laminar: subsonic * phi(LAMINAR_RATIO) / (1.0 - LAMINAR_RATIO),
        }
    }

    /// `(ṁ, ∂ṁ/∂p_from, ∂ṁ/∂p_to)`: mass flow (kg/s) from `p_from` to `p_to` and its
    /// derivatives, negative when the flow runs backwards.
    #[inline]
    pub fn mass_flow(&self, area_m2: f64, p_from: f64, p_to: f64) -> (f64, f64, f64) {
        if area_m2 <= 0.0 || p_from == p_to {
            let g = if area_m2 > 0.0 {
                self.laminar * area_m2
            } else {
                0.0
            };
            return (0.0, g, -g);
        }
        if p_to > p_from {
            let (m, d_up, d_down) = self.forward(area_m2, p_to, p_from);
            return (-m, -d_down, -d_up);
        }
        self.forward(area_m2, p_from, p_to)
    }

    /// Flow from `pu` down to `pd ≤ pu`.
    #[inline]
    fn forward(&self, area: f64, pu: f64, pd: f64) -> (f64, f64, f64) {
        let r = pd / pu;
        if r <= self.critical_ratio {
            let c = area * self.choked;
            return (c * pu, c, 0.0);
        }
        if r >= LAMINAR_RATIO {
            let g = area * self.laminar;
            return (g * (pu - pd), g, -g);
        }
        // φ(r) = a √s with a = r^(1/k), s = 1 − r/a (r^((k−1)/k) = r/a);
        // φ'(r) = a √s / (k r) − (1 − 1/k) / (2 √s).
        let a = r.powf(self.inv_k);
        let sq = (1.0 - r / a).max(1e-300).sqrt();
        let phi = a * sq;
        let dphi = phi * self.inv_k / r - (1.0 - self.inv_k) / (2.0 * sq);
        let k = area * self.subsonic;
        (k * pu * phi, k * (phi - r * dphi), k * dphi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_at_the_critical_ratio() {
        let gas = Gas::default();
        let pu = 6e5;
        let pcr = gas.critical_ratio();
        let below = mass_flow(&gas, 2e-6, pu, pu * (pcr - 1e-9));
        let above = mass_flow(&gas, 2e-6, pu, pu * (pcr + 1e-9));
        assert!((below - above).abs() < 1e-8 * below, "{below} vs {above}");
        assert!((pcr - 0.528).abs() < 1e-3);
    }

    #[test]
    fn continuous_at_the_laminar_junction_and_zero_at_equal_pressure() {
        let gas = Gas::default();
        let pu = 3e5;
        let a = mass_flow(&gas, 1e-6, pu, pu * (LAMINAR_RATIO - 1e-12));
        let b = mass_flow(&gas, 1e-6, pu, pu * (LAMINAR_RATIO + 1e-12));
        assert!((a - b).abs() < 1e-6 * a);
        assert_eq!(mass_flow(&gas, 1e-6, pu, pu), 0.0);
        assert_eq!(
            mass_flow(&gas, 1e-6, 2e5, 3e5),
            -mass_flow(&gas, 1e-6, 3e5, 2e5)
        );
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let law = OrificeLaw::new(&Gas::default());
        for (pu, pd) in [
            (6e5, 2e5),
            (6e5, 4e5),
            (6e5, 5.9e5),
            (3e5, 2.9985e5),
            (2e5, 5e5),
        ] {
            let (_, d_up, d_down) = law.mass_flow(2e-6, pu, pd);
            let h = 1e-3;
            let fu =
                (law.mass_flow(2e-6, pu + h, pd).0 - law.mass_flow(2e-6, pu - h, pd).0) / (2.0 * h);
            let fd =
                (law.mass_flow(2e-6, pu, pd + h).0 - law.mass_flow(2e-6, pu, pd - h).0) / (2.0 * h);
            assert!(
                (fu - d_up).abs() < 1e-6 * (1e-9 + fu.abs()) + 1e-16,
                "{pu} {pd}: {fu} vs {d_up}"
            );
            assert!(
                (fd - d_down).abs() < 1e-6 * (1e-9 + fd.abs()) + 1e-16,
                "{pu} {pd}: {fd} vs {d_down}"
            );
        }
    }

    #[test]
    fn flow_grows_monotonically_as_downstream_pressure_falls() {
        let gas = Gas::default();
        let mut last = 0.0;
        for i in (1..=1000).rev() {
            let pd = 6e5 * i as f64 / 1000.0;
            let m = mass_flow(&gas, 1e-6, 6e5, pd);
            assert!(m >= last - 1e-15, "not monotone at pd = {pd}");
            last = m;
        }
    }
}
