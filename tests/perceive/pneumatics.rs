//! Pneumatic laws: flow continuity at the choked boundary, the blocked cylinder's equilibrium
//! pressures of Figure 5.4, and clear errors for physically invalid configurations.

use perceive::pneumatics::orifice::mass_flow;
use perceive::pneumatics::{
    valve_voltages, Actuator, ActuatorConfig, CylinderConfig, Gas, SupplyConfig,
};

fn actuator() -> Actuator {
    Actuator::new(
        "elbow",
        ActuatorConfig::default(),
        SupplyConfig::default(),
        Gas::default(),
        (-1.0, 1.0),
    )
    .unwrap()
}

#[test]
fn flow_is_continuous_across_the_choked_boundary() {
    let gas = Gas::default();
    let pu = 7.01e5;
    let pcr = gas.critical_ratio();
    for eps in [1e-6, 1e-9, 1e-12] {
        let choked = mass_flow(&gas, 2e-6, pu, pu * (pcr - eps));
        let subsonic = mass_flow(&gas, 2e-6, pu, pu * (pcr + eps));
        assert!((choked - subsonic).abs() <= 1e-5 * choked * eps.sqrt().max(1e-6) + 1e-18);
    }
    // Choked flow does not depend on the downstream pressure.
    assert_eq!(
        mass_flow(&gas, 2e-6, pu, 1e5),
        mass_flow(&gas, 2e-6, pu, 2e5)
    );
}

#[test]
fn blocked_cylinder_settles_at_the_figure_5_4_equilibrium() {
    let act = actuator();
    let mut diffs = Vec::new();
    for u in [-5.0, -3.0, -1.0, 0.0, 1.0, 3.0, 5.0] {
        let (ue, uf) = valve_voltages(u);
        let mut state = act.rest_state();
        // Start both chambers mid-range so u = 0 (leakage only) also has somewhere to go.
        state.p_ext = 3.0e5;
        state.p_flex = 3.0e5;
        for _ in 0..3000 {
            act.advance(&mut state, 1e-3, 0.2, 0.0, ue, uf);
        }
        let (pe, pf) = (act.equilibrium_pressure(ue), act.equilibrium_pressure(uf));
        diffs.push(pe - pf);
        if u == 0.0 {
            // Both ports leak only: the pressures creep towards the leak equilibrium, slower
            // than when a port is open.
            assert!((state.p_ext - pe).abs() < (3.0e5 - pe).abs());
            continue;
        }
        assert!(
            (state.p_ext - pe).abs() < 2e-3 * pe,
            "u {u}: ext {} vs {pe}",
            state.p_ext
        );
        assert!(
            (state.p_flex - pf).abs() < 2e-3 * pf,
            "u {u}: flex {} vs {pf}",
            state.p_flex
        );
    }
    // Figure 5.4 (bottom): the equilibrium difference rises with u, is zero at u = 0 and
    // antisymmetric.
    assert!(diffs.windows(2).all(|w| w[1] > w[0]), "{diffs:?}");
    assert!(diffs[3].abs() < 1.0);
    assert!((diffs[0] + diffs[6]).abs() < 1e-3 * diffs[6]);
    // At full command the chambers reach supply and atmosphere.
    let s = SupplyConfig::default();
    assert!(act.equilibrium_pressure(10.0) > s.supply_pa * 0.99);
    assert!(act.equilibrium_pressure(0.0) < s.atmosphere_pa * 1.01);
}

#[test]
fn invalid_configurations_are_clear_errors() {
    let make = |config: ActuatorConfig, supply: SupplyConfig| {
        Actuator::new(
            "shoulder_pitch",
            config,
            supply,
            Gas::default(),
            (-1.0, 1.0),
        )
        .unwrap_err()
        .to_string()
    };
    let c = ActuatorConfig {
        cylinder: CylinderConfig {
            bore_m: -0.016,
            ..CylinderConfig::default()
        },
        ..ActuatorConfig::default()
    };
    let e = make(c, SupplyConfig::default());
    assert!(
        e.contains("shoulder_pitch") && e.contains("bore_m = -0.016"),
        "{e}"
    );

    let e = make(
        ActuatorConfig::default(),
        SupplyConfig {
            supply_pa: 9.0e4,
            ..SupplyConfig::default()
        },
    );
    assert!(
        e.contains("supply_pa = 90000") && e.contains("atmospheric"),
        "{e}"
    );

    let c = ActuatorConfig {
        max_substep_secs: 0.01,
        ..ActuatorConfig::default()
    };
    let e = make(c, SupplyConfig::default());
    assert!(
        e.contains("max_substep_secs") && e.contains("unstable"),
        "{e}"
    );

    let mut c = ActuatorConfig::default();
    c.cylinder.stroke_m = 0.005;
    let e = make(c, SupplyConfig::default());
    assert!(e.contains("stroke_m") && e.contains("travel"), "{e}");
}

#[test]
fn torque_follows_the_moment_arm_and_pressure_difference() {
    let mut act = actuator();
    act.config.friction = None;
    let mut state = act.rest_state();
    state.p_ext = 4.0e5;
    let arm = act.config.linkage.moment_arm(0.3);
    let force = act
        .config
        .cylinder
        .pressure_force(4.0e5, state.p_flex, 101_325.0);
    assert!((act.torque(&state, 0.3, 0.0) - arm * force).abs() < 1e-12);
    assert!(force > 0.0, "more pressure on the cap side extends the rod");
}
