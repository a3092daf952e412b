//! The integrator lab (sprung_scene::lab): measured orders against theory on the oscillator
//! (closed form) and on a 3-D spring system (RK4 reference), the bisected stability limit
//! against 2/ω, and its errors.

use sprung::IntegratorKind;
use sprung_scene::Scene;
use sprung_scene::lab::{LabSettings, parse_integrators, run_lab, stable_dt};

fn oscillator() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/oscillator.toml");
    Scene::from_file(std::path::Path::new(path)).expect("the oscillator scene")
}

/// Four free particles in 3-D (a tetrahedron, springs on its six edges, stretched and
/// spinning a little), no gravity, no damping: no closed form.
const TETRA: &str = r#"
name = "tetra"
[simulation]
integrator = "leapfrog"
dt = 0.002
duration = 1.0
[[particles]]
x = [0.0, 0.0, 0.0]
v = [0.1, 0.0, -0.05]
mass = 1.0
[[particles]]
x = [1.1, 0.0, 0.0]
v = [0.0, 0.2, 0.0]
mass = 1.5
[[particles]]
x = [0.5, 0.9, 0.0]
v = [-0.1, 0.0, 0.1]
mass = 0.8
[[particles]]
x = [0.5, 0.3, 0.85]
v = [0.0, -0.15, 0.0]
mass = 1.2
[[springs]]
a = 0
b = 1
stiffness = 30.0
rest_length = 1.0
[[springs]]
a = 0
b = 2
stiffness = 25.0
rest_length = 1.0
[[springs]]
a = 0
b = 3
stiffness = 20.0
rest_length = 1.0
[[springs]]
a = 1
b = 2
stiffness = 30.0
rest_length = 1.0
[[springs]]
a = 1
b = 3
stiffness = 25.0
rest_length = 1.0
[[springs]]
a = 2
b = 3
stiffness = 20.0
rest_length = 1.0
"#;

fn orders_within(scene: &Scene, kinds: &str, duration: f64) {
    let settings = LabSettings {
        integrators: parse_integrators(kinds).unwrap(),
        duration: Some(duration),
        trial_steps: 200,
        ..LabSettings::default()
    };
    let report = run_lab(scene, &settings, &mut |_, _, _| {}).unwrap();
    assert_eq!(report.rows.len(), settings.integrators.len());
    for r in &report.rows {
        let theory = f64::from(r.expected_order);
        assert!(
            (r.observed_order - theory).abs() <= 0.3,
            "{}: observed order {} against {theory} (errors {:?})\n{}",
            r.integrator,
            r.observed_order,
            r.errors,
            report.table()
        );
    }
}

#[test]
fn orders_on_the_oscillator_match_theory() {
    let s = oscillator();
    assert!(s.analytic().is_some());
    orders_within(
        &s,
        "euler,symplectic_euler,leapfrog,velocity_verlet,verlet,rk4,boris,implicit_euler,reversible_leapfrog",
        1.0,
    );
}

#[test]
fn orders_on_a_3d_spring_system_match_theory() {
    let s = Scene::from_str(TETRA, "tetra.toml").unwrap();
    assert!(s.analytic().is_none());
    orders_within(
        &s,
        "euler,symplectic_euler,leapfrog,verlet,rk4,reversible_leapfrog",
        1.0,
    );
}

#[test]
fn symplectic_euler_stable_dt_is_two_over_omega() {
    // ω = 2π rad/s: the limit is 2/ω = 0.3183 s.
    let s = oscillator();
    let dt = stable_dt(&s, IntegratorKind::SymplecticEuler, 1e-3, 10.0, 2000)
        .unwrap()
        .expect("a blow-up below 10 s");
    let predicted = 2.0 / (2.0 * std::f64::consts::PI);
    assert!(
        (dt / predicted - 1.0).abs() < 0.05,
        "bisected {dt} s against 2/ω = {predicted} s"
    );
}

#[test]
fn unknown_integrators_are_named_with_the_allowed_ones() {
    assert_eq!(
        parse_integrators("leapfrog,leap_frog").unwrap_err(),
        format!(
            "unknown integrator 'leap_frog'; expected one of: {}",
            IntegratorKind::names().join(", ")
        )
    );
    assert!(
        parse_integrators(" , ")
            .unwrap_err()
            .starts_with("name at least one integrator")
    );
}
