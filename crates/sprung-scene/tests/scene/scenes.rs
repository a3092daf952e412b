//! Every example scene in `scenes/` loads, builds in both precisions and steps; the cloth
//! and demo scenes are stable for their whole run.

use std::path::{Path, PathBuf};

use sprung::{Real, SpringFamily, Vector3, World};
use sprung_scene::{EMBEDDED_DEMO, Precision, Scene};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn all_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn load(name: &str) -> Scene {
    Scene::from_file(&scenes_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn check_counts<R: Real>(scene: &Scene, world: &World<R>) {
    let m = world.model();
    assert_eq!(scene.particle_count(), m.particle_count(), "{}", scene.name);
    assert_eq!(scene.spring_count(), m.springs.len(), "{}", scene.name);
    let pinned = (0..m.particle_count()).filter(|&i| m.is_pinned(i)).count();
    assert_eq!(scene.pinned_count(), pinned, "{}", scene.name);
    let soft = scene.soft.soft_bodies.len() + scene.soft.hair.len();
    assert_eq!(
        m.bodies.len(),
        scene.ropes.len() + scene.cloths.len() + soft
    );
}

#[test]
fn the_expected_example_scenes_exist() {
    let names: Vec<String> = all_scenes()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for n in [
        "pendulum",
        "oscillator",
        "projectile",
        "hanging_rope",
        "cloth",
        "demo",
    ] {
        assert!(
            names.iter().any(|x| x == n),
            "scenes/{n}.toml is missing: {names:?}"
        );
    }
}

#[test]
fn every_scene_loads_builds_in_both_precisions_and_steps() {
    let scenes = all_scenes();
    assert!(scenes.len() >= 6);
    for path in scenes {
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with('#'),
            "{} must start with a comment saying what it shows",
            path.display()
        );
        let scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.source.as_deref(), Some(path.as_path()));
        assert!(scene.simulation.steps >= 50, "{}", scene.name);
        let mut w32 = scene.build::<f32>().unwrap_or_else(|e| panic!("{e}"));
        let mut w64 = scene.build::<f64>().unwrap_or_else(|e| panic!("{e}"));
        check_counts(&scene, &w32);
        check_counts(&scene, &w64);
        w32.step_n(50)
            .unwrap_or_else(|e| panic!("{}: {e}", scene.name));
        w64.step_n(50)
            .unwrap_or_else(|e| panic!("{}: {e}", scene.name));
        assert!((w64.time() - 50.0 * scene.simulation.dt).abs() < 1e-12);
        let summary = scene.summary();
        assert!(
            summary.contains(&scene.name) && summary.contains(scene.simulation.integrator.name())
        );
    }
}

#[test]
fn the_embedded_demo_is_the_demo_file() {
    let file = std::fs::read_to_string(scenes_dir().join("demo.toml")).unwrap();
    assert_eq!(EMBEDDED_DEMO, file);
    let scene = Scene::from_str(EMBEDDED_DEMO, "demo.toml").unwrap();
    assert_eq!(scene.name, "demo");
    assert_eq!(scene.source, None);
    // A few hundred particles, about 4 s, about 30 frames per second.
    assert!((200..=1000).contains(&scene.particle_count()));
    assert!((3.0..=5.0).contains(&scene.simulation.duration()));
    let frame = scene.simulation.dt * scene.simulation.record_every as f64;
    assert!((frame - 1.0 / 30.0).abs() < 0.002, "frame time {frame}");
    assert!(!scene.forces.is_empty() && scene.cloths.len() == 1);
}

/// Largest relative stretch of a structural spring.
fn max_strain<R: Real>(w: &World<R>) -> f64 {
    let (m, x) = (w.model(), w.positions());
    let sp = &m.springs;
    (0..sp.len())
        .filter(|&s| sp.family[s] == SpringFamily::Structural)
        .map(|s| {
            let d = x[sp.b[s] as usize] - x[sp.a[s] as usize];
            d.length().as_f64() / sp.rest_length[s].as_f64() - 1.0
        })
        .fold(0.0, f64::max)
}

/// ω·dt of the stiffest family, and a bound over all springs of an interior particle
/// (Gershgorin on the stiffness matrix: λ_max <= 2·Σk/m).
fn stability(scene: &Scene) -> (f64, f64) {
    let dt = scene.simulation.dt;
    let c = &scene.cloths[0];
    let ks = [Some(c.structural), c.shear, c.bending].map(|p| p.map_or(0.0, |p| p.stiffness));
    let k_max = ks.iter().copied().fold(0.0, f64::max);
    let sum: f64 = ks.iter().map(|k| 4.0 * k).sum();
    (
        dt * (k_max / c.particle_mass).sqrt(),
        dt * (2.0 * sum / c.particle_mass).sqrt(),
    )
}

fn run_whole_cloth(name: &str) {
    let scene = load(name);
    let (family, bound) = stability(&scene);
    assert!(
        family < 0.5,
        "{name}: ω·dt = {family} for the stiffest family"
    );
    assert!(bound < 1.5, "{name}: ω·dt bound {bound} over all springs");
    let mut w = scene.build::<f32>().unwrap();
    let e0 = w.energy().total;
    let every = scene.simulation.record_every;
    let mut left = scene.simulation.steps;
    let mut worst: f64 = 0.0;
    while left > 0 {
        let n = every.min(left);
        w.step_n(n).unwrap_or_else(|e| panic!("{name}: {e}"));
        left -= n;
        worst = worst.max(max_strain(&w));
    }
    assert!((w.time() - scene.simulation.duration()).abs() < 1e-6);
    // Not rubbery, not blown up: springs stretch a few percent, the cloth hangs below its pins.
    assert!(
        worst < 0.2,
        "{name}: a structural spring stretched by {worst}"
    );
    let top = scene.cloths[0].origin[1];
    assert!(
        w.positions()
            .iter()
            .all(|p| p.is_finite() && (p.y as f64) <= top + 1e-3)
    );
    // Energy never grows beyond what the control forces put in.
    let e = w.energy();
    assert!(
        e.total <= e0 + e.injected + 1e-3 * e0.abs().max(1.0),
        "{name}: energy {e0} -> {}",
        e.total
    );
}

#[test]
fn cloth_runs_its_whole_duration_in_f32_without_blowing_up() {
    let scene = load("cloth.toml");
    assert_eq!((scene.cloths[0].width, scene.cloths[0].height), (24, 24));
    assert_eq!(
        scene.simulation.integrator,
        sprung::IntegratorKind::SymplecticEuler
    );
    assert_eq!(scene.cloths[0].pins, vec![(0, 0), (23, 0)]);
    run_whole_cloth("cloth.toml");
}

#[test]
fn demo_runs_its_whole_duration_in_f32_without_blowing_up() {
    assert_eq!(load("demo.toml").simulation.precision, Precision::F32);
    run_whole_cloth("demo.toml");
}

#[test]
fn the_rope_hangs_and_settles_without_blowing_up() {
    let scene = load("hanging_rope.toml");
    assert_eq!(scene.ropes[0].segments, 30);
    let mut w = scene.build::<f32>().unwrap();
    w.step_n(scene.simulation.steps).unwrap();
    assert!(max_strain(&w) < 0.1);
    // The free end has swung down below the pin.
    let end = w.positions()[30];
    assert!((end.y as f64) < 1.0, "free end at {end:?}");
}

#[test]
fn the_summary_describes_the_scene() {
    let s = load("demo.toml").summary();
    for part in [
        "scene 'demo'",
        "integrator: symplectic_euler",
        "dt: 0.00025 s, steps: 16000, duration: 4 s",
        "record every 133 steps",
        "precision f32",
        "velocity damping: exact, drag 0.3",
        "particles: 400 (2 pinned)",
        "springs: 2202 (760 structural, 722 shear, 720 bending)",
        "bodies: cloth 'cloth' (20 x 20)",
        "forces: gravity g = [0, -9.81, 0]; control keyframes (4 keys, t = 1.9..2.9 s) on body 'cloth' (400 particles)",
        "events: none",
    ] {
        assert!(s.contains(part), "summary lacks {part:?}:\n{s}");
    }
    let s = load("pendulum.toml").summary();
    assert!(
        s.contains("springs: 1 (1 custom)") && s.contains("2 loose particles"),
        "{s}"
    );
}
