//! The example scenes of the physical forces show what their comments say: orbits stay
//! round, charges circle and drift, spheres float or sink, the flag takes energy from the
//! wind, the blast pushes outward. (Loading, building in both precisions and stepping every
//! scene is `scenes.rs`.)

use std::path::Path;

use sprung::{Real, Vec3, World};
use sprung_scene::Scene;

fn world<R: Real>(name: &str) -> (Scene, World<R>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    let scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let w = scene.build::<R>().unwrap_or_else(|e| panic!("{e}"));
    (scene, w)
}

#[test]
fn solar_system_planets_keep_their_orbits_and_energy() {
    let (_, mut w) = world::<f64>("solar_system.toml");
    let radii = [0.387, 0.723, 1.0, 1.524, 5.203];
    let e0 = w.energy();
    for _ in 0..10 {
        w.step_n(200).unwrap(); // one year in all
        let sun = w.positions()[0];
        for (k, a) in radii.iter().enumerate() {
            let r = (w.positions()[k + 1] - sun).length();
            assert!(
                (r / a - 1.0).abs() < 0.01,
                "planet {k}: r = {r} AU, a = {a} AU"
            );
        }
    }
    let e1 = w.energy();
    assert!(
        ((e1.total - e0.total) / e0.kinetic).abs() < 1e-5,
        "energy {} → {}",
        e0.total,
        e1.total
    );
    // After one year the Earth (particle 3) is back where it started, relative to the Sun.
    let earth = w.positions()[3] - w.positions()[0];
    let start = Vec3::<f64>::new(-0.939693, 0.0, 0.34202);
    assert!((earth - start).length() < 0.02, "Earth at {earth:?}");
}

#[test]
fn cyclotron_charges_stay_on_one_drifting_circle() {
    // Centre (−1, 0, 0) m at t = 0, drifting at E×B/|B|² = (−0.3, 0, 0) m/s; radius 1 m.
    let (scene, mut w) = world::<f64>("cyclotron.toml");
    assert_eq!(scene.simulation.integrator, sprung::IntegratorKind::Boris);
    w.step_n(1500).unwrap();
    let t = w.time();
    let centre = Vec3::<f64>::new(-1.0 - 0.3 * t, 0.0, 0.0);
    for (i, p) in w.positions().iter().enumerate().skip(1) {
        let r = (*p - centre).length();
        assert!(
            (r - 1.0).abs() < 1e-9,
            "charge {i}: {r} m from the drifting centre"
        );
    }
    assert_eq!(w.positions()[0], Vec3::<f64>::ZERO, "the marker is pinned");
}

#[test]
fn buoy_light_spheres_float_at_their_archimedes_depth_and_dense_ones_sink() {
    let (scene, mut w) = world::<f64>("buoy.toml");
    w.step_n(scene.simulation.steps).unwrap();
    let x = w.positions();
    for (k, rho) in [200.0, 400.0, 600.0, 800.0, 900.0].iter().enumerate() {
        let s = (0.1 - x[k].y).clamp(0.0, 0.2); // depth of the lowest point
        let fraction = std::f64::consts::PI * s * s * (0.3 - s)
            / 3.0
            / (4.0 / 3.0 * std::f64::consts::PI * 1e-3);
        assert!(
            (fraction - rho / 1000.0).abs() < 0.01,
            "{rho} kg/m³: submerged fraction {fraction}"
        );
    }
    for (k, p) in x.iter().enumerate().take(8).skip(5) {
        assert!(p.y < -0.3, "sphere {k} sinks: y = {}", p.y);
    }
    assert!(
        x[7].y < x[6].y && x[6].y < x[5].y,
        "denser ones sink faster"
    );
}

#[test]
fn flag_takes_energy_from_the_wind_and_blows_out() {
    let (_, mut w) = world::<f32>("flag.toml");
    w.step_n(8000).unwrap(); // 2 s
    let e = w.energy();
    assert!(e.injected > 0.0, "the wind put in {} J", e.injected);
    let far = w
        .positions()
        .iter()
        .map(|p| p.z.abs())
        .fold(0.0f32, f32::max);
    assert!(far > 0.1, "the flag left its plane by {far} m");
    assert!(w.adds_energy());
}

#[test]
fn explosion_scatters_the_grid_outward_with_zero_total_momentum() {
    let (_, mut w) = world::<f64>("explosion.toml");
    let x0 = w.positions().to_vec();
    w.step_n(600).unwrap(); // t = 0.6 s: the first blast (t0 = 0.2 s, 4 m/s) has passed all
    let centre = Vec3::<f64>::new(0.7, 0.0, 0.7);
    let v = w.velocities();
    let p = v.iter().fold(Vec3::<f64>::ZERO, |a, &b| a + b * 0.01);
    let scale: f64 = v.iter().map(|b| b.length() * 0.01).sum();
    assert!(p.length() < 1e-12 * scale, "total momentum {p:?}");
    for (i, (xi, x0i)) in w.positions().iter().zip(&x0).enumerate() {
        let (r0, r) = ((*x0i - centre).length(), (*xi - centre).length());
        if r0 > 0.0 {
            assert!(r > r0, "particle {i} moved inward: {r0} → {r}");
        }
    }
    assert!(w.energy().injected > 0.0);
}
