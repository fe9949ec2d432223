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

use super::gas::Gas;
use super::orifice::mass_flow;
use super::valve::PortAreas;

/// Polytropic exponent `n` (Richer & Hurmuzlu's α = 1.2 for the piston term).
pub const POLYTROPIC_EXPONENT: f64 = 1.2;

/// Net mass inflow `ṁ_in − ṁ_out` (kg/s) through both ports.
#[inline]
pub fn net_inflow(gas: &Gas, ports: &PortAreas, p: f64, p_supply: f64, p_atm: f64) -> f64 {
    mass_flow(gas, ports.supply_m2, p_supply, p) - mass_flow(gas, ports.exhaust_m2, p, p_atm)
}

/// `Ṗ` (Pa/s) at pressure `p`, volume `volume` and volume rate `volume_rate`.
#[inline]
pub fn pressure_rate(
    gas: &Gas,
    ports: &PortAreas,
    p: f64,
    volume: f64,
    volume_rate: f64,
    p_supply: f64,
    p_atm: f64,
) -> f64 {
    let rt = gas.gas_constant * gas.temperature_k;
    POLYTROPIC_EXPONENT / volume
        * (rt * net_inflow(gas, ports, p, p_supply, p_atm) - p * volume_rate)
}

/// One linearised implicit Euler step of length `dt`: `p' = p + dt f(p) / (1 − dt ∂f/∂p)`,
/// with `∂f/∂p` by a central difference. Clamped to stay positive.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn advance_pressure(
    gas: &Gas,
    ports: &PortAreas,
    p: f64,
    volume: f64,
    volume_rate: f64,
    p_supply: f64,
    p_atm: f64,
    dt: f64,
) -> f64 {
    let f = |x: f64| pressure_rate(gas, ports, x, volume, volume_rate, p_supply, p_atm);
    let h = 1.0 + 1e-6 * p.abs();
    let f0 = f(p);
    let dfdp = (f(p + h) - f(p - h)) / (2.0 * h);
    let denom = 1.0 - dt * dfdp.min(0.0);
    (p + dt * f0 / denom).max(1.0)
}
