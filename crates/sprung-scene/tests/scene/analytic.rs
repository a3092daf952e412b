//! `Scene::analytic` recognises the scenes with closed forms, and the closed forms agree
//! with the engine.

use std::path::Path;

use sprung_scene::{Analytic, Scene};

fn load(name: &str) -> Scene {
    Scene::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(name),
    )
    .unwrap()
}

const ORBIT: &str = r#"
[simulation]
integrator = "leapfrog"
dt = 0.0001
duration = 2.0

[[particles]]
x = [0.0, 2.0, 0.0]
mass = 1.0
pinned = true

[[particles]]
x = [0.0, 0.9, 0.0]
v = [0.0, -0.3, 0.0]
mass = 0.5

[[springs]]
a = 0
b = 1
stiffness = 20.0
rest_length = 1.0

[[forces]]
type = "gravity"
"#;

#[test]
fn the_oscillator_scene_is_recognised() {
    let Some(Analytic::Oscillator {
        particle,
        anchor,
        axis,
        omega,
        equilibrium,
        x0,
        v0,
    }) = load("oscillator.toml").analytic()
    else {
        panic!("oscillator.toml has a closed form");
    };
    assert_eq!((particle, anchor, axis), (1, [0.0; 3], [1.0, 0.0, 0.0]));
    assert!((omega - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    assert_eq!((equilibrium, x0, v0), (1.0, 1.2, 0.0));
}

#[test]
fn the_projectile_scene_is_recognised() {
    assert_eq!(
        load("projectile.toml").analytic(),
        Some(Analytic::Ballistic {
            g: [0.0, -9.81, 0.0]
        })
    );
}

#[test]
fn scenes_without_a_closed_form_are_not_recognised() {
    for name in [
        "cloth.toml",
        "demo.toml",
        "hanging_rope.toml",
        "pendulum.toml",
    ] {
        assert_eq!(load(name).analytic(), None, "{name}");
    }
    let osc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/oscillator.toml"),
    )
    .unwrap();
    let variants = [
        osc.replace(
            "record_every = 10",
            "record_every = 10\ndamping = { drag = 0.1 }",
        ),
        osc.replace("rest_length = 1.0", "rest_length = 1.0\ndamping = 0.01"),
        format!("{osc}\n[[forces]]\ntype = \"drag\"\nlinear = 0.1\n"),
        format!("{osc}\n[[forces]]\ntype = \"gravity\"\n"),
        format!(
            "{osc}\n[[events]]\ntype = \"impulse\"\ntime = 1\nparticles = [1]\nimpulse = [1, 0, 0]\n"
        ),
        osc.replace(
            "x = [1.2, 0.0, 0.0]",
            "x = [1.2, 0.0, 0.0]\nv = [0.0, 0.1, 0.0]",
        ),
        osc.replace("pinned = true", "pinned = false"),
    ];
    for (i, v) in variants.iter().enumerate() {
        let s = Scene::from_str(v, "variant.toml").unwrap();
        assert_eq!(s.analytic(), None, "variant {i}");
    }
    // Along the axis, velocity and gravity are allowed.
    let along = osc.replace(
        "x = [1.2, 0.0, 0.0]",
        "x = [1.2, 0.0, 0.0]\nv = [0.5, 0.0, 0.0]",
    );
    let along = format!("{along}\n[[forces]]\ntype = \"gravity\"\ng = [2.0, 0.0, 0.0]\n");
    let Some(Analytic::Oscillator {
        equilibrium, v0, ..
    }) = Scene::from_str(&along, "a.toml").unwrap().analytic()
    else {
        panic!()
    };
    let k = 4.0 * std::f64::consts::PI.powi(2);
    assert!((equilibrium - (1.0 + 2.0 / k)).abs() < 1e-6 && v0 == 0.5);
}

/// Runs `scene` in f64 and returns the largest distance between the engine and the closed form.
fn worst_error(scene: &Scene, every: u64) -> f64 {
    let a = scene.analytic().expect("closed form");
    let mut w = scene.build::<f64>().unwrap();
    let x0: Vec<[f64; 3]> = w.positions().iter().map(|p| p.to_array()).collect();
    let v0: Vec<[f64; 3]> = w.velocities().iter().map(|p| p.to_array()).collect();
    let mut worst: f64 = 0.0;
    let mut done = 0;
    while done < scene.simulation.steps {
        w.step_n(every).unwrap();
        done += every;
        for (i, p) in w.positions().iter().enumerate() {
            let q = a.position(i, x0[i], v0[i], w.time()).unwrap();
            let d = (0..3)
                .map(|c| (p.to_array()[c] - q[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn the_oscillator_closed_form_matches_leapfrog_at_small_dt() {
    let scene = Scene::from_str(ORBIT, "vertical.toml").unwrap();
    let Some(Analytic::Oscillator {
        axis, equilibrium, ..
    }) = scene.analytic()
    else {
        panic!("recognised")
    };
    assert_eq!(axis, [0.0, -1.0, 0.0]);
    assert!(
        (equilibrium - (1.0 + 0.5 * 9.81 / 20.0)).abs() < 1e-12,
        "gravity along the axis shifts it by m·g/k"
    );
    let err = worst_error(&scene, 100);
    assert!(
        err < 1e-4,
        "leapfrog at dt = 1e-4 is {err} m from the closed form"
    );
    // The example scene too, at a smaller dt than it ships with.
    let osc = load("oscillator.toml");
    let text = std::fs::read_to_string(osc.source.as_ref().unwrap())
        .unwrap()
        .replace("dt = 0.001", "dt = 0.0001");
    let small = Scene::from_str(&text, "oscillator.toml").unwrap();
    assert!(worst_error(&small, 100) < 1e-4);
}

#[test]
fn the_ballistic_closed_form_matches_velocity_verlet() {
    let err = worst_error(&load("projectile.toml"), 1);
    assert!(
        err < 1e-9,
        "velocity Verlet is exact for constant gravity; error {err}"
    );
}

#[test]
fn positions_of_other_particles() {
    let a = Analytic::Ballistic {
        g: [0.0, -10.0, 0.0],
    };
    assert_eq!(
        a.position(7, [1.0, 0.0, 0.0], [1.0, 2.0, 0.0], 2.0),
        Some([3.0, -16.0, 0.0])
    );
    let o = load("oscillator.toml").analytic().unwrap();
    // The anchor is pinned: it stays.
    assert_eq!(o.position(0, [0.0; 3], [0.0; 3], 0.3), Some([0.0; 3]));
    // Half a period later the mass is on the other side of the equilibrium.
    let p = o.position(1, [1.2, 0.0, 0.0], [0.0; 3], 0.5).unwrap();
    assert!((p[0] - 0.8).abs() < 1e-12 && p[1] == 0.0);
}
