//! Pressure dynamics of one chamber, polytropic with exponent `n` (PARAMETERS.md §2):
//!
//! `Ṗ = n (R T / V) (ṁ_in − ṁ_out) − n (P / V) V̇`
//!
//! Richer & Hurmuzlu (2000, eq. 20) weight inflow by `α_in = k` and outflow by `α_out = 1`;
//! with both ports of a valve open at once (every command between 0 and 10 V, Figure 5.4) that
//! weighting settles where `k ṁ_in = ṁ_out`, which breaks mass conservation in steady state.
//! A single exponent `n` keeps the steady state at `ṁ_in = ṁ_out` (the equilibrium of
//! Figure 5.4) and lies between isothermal (1) and adiabatic (1.4). Flows through the valve's
//! two ports (to the supply and to atmosphere) follow the orifice law. The chamber is stiff (a
//! small volume behind a large port), so it is advanced by a linearised implicit Euler step,
//! stable for any step length.

use super::orifice::OrificeLaw;
use super::valve::PortAreas;

/// Polytropic exponent `n` (Richer & Hurmuzlu's α = 1.2 for the piston term).
pub const POLYTROPIC_EXPONENT: f64 = 1.2;

/// `(ṁ_in − ṁ_out, its derivative with respect to the chamber pressure)`.
#[inline]
pub fn net_inflow(
    law: &OrificeLaw,
    ports: &PortAreas,
    p: f64,
    p_supply: f64,
    p_atm: f64,
) -> (f64, f64) {
    let (from_supply, _, d_in) = law.mass_flow(ports.supply_m2, p_supply, p);
    let (to_atm, d_out, _) = law.mass_flow(ports.exhaust_m2, p, p_atm);
    (from_supply - to_atm, d_in - d_out)
}

/// One linearised implicit Euler step of length `dt`: `p' = p + dt f(p) / (1 − dt ∂f/∂p)`,
/// with the analytic `∂f/∂p` of the orifice law. Clamped to stay positive.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn advance_pressure(
    law: &OrificeLaw,
    rt: f64,
    ports: &PortAreas,
    p: f64,
    volume: f64,
    volume_rate: f64,
    p_supply: f64,
    p_atm: f64,
    dt: f64,
) -> f64 {
    let (net, dnet) = net_inflow(law, ports, p, p_supply, p_atm);
    let scale = POLYTROPIC_EXPONENT / volume;
    let f0 = scale * (rt * net - p * volume_rate);
    let dfdp = scale * (rt * dnet - volume_rate);
    let denom = 1.0 - dt * dfdp.min(0.0);
    (p + dt * f0 / denom).max(1.0)
}
