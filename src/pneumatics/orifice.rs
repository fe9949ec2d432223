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
#[inline]
pub fn mass_flow(gas: &Gas, area_m2: f64, p_from: f64, p_to: f64) -> f64 {
    if area_m2 <= 0.0 || p_from == p_to {
        return 0.0;
    }
    if p_to > p_from {
        return -mass_flow(gas, area_m2, p_to, p_from);
    }
    let (pu, pd) = (p_from, p_to);
    let ratio = pd / pu;
    let sqrt_t = gas.temperature_k.sqrt();
    if ratio <= gas.critical_ratio() {
        return area_m2 * gas.choked_coefficient() * pu / sqrt_t;
    }
    if ratio < LAMINAR_RATIO {
        return subsonic(gas, area_m2, pu, ratio, sqrt_t);
    }
    // Linear continuation: ṁ ∝ (1 − r), equal to the subsonic value at r = LAMINAR_RATIO.
    let at_junction = subsonic(gas, area_m2, pu, LAMINAR_RATIO, sqrt_t);
    at_junction * (1.0 - ratio) / (1.0 - LAMINAR_RATIO)
}

#[inline]
fn subsonic(gas: &Gas, area_m2: f64, pu: f64, ratio: f64, sqrt_t: f64) -> f64 {
    let k = gas.heat_ratio;
    let term = 1.0 - ratio.powf((k - 1.0) / k);
    area_m2 * gas.subsonic_coefficient() * pu / sqrt_t * ratio.powf(1.0 / k) * term.max(0.0).sqrt()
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
