//! Every integrator makes its own number of force evaluations per step (one; rk4: four) in
//! every scene, contacts, attachments and plasticity included: the stages after
//! integration commit what they change without evaluating the forces again
//! (`Integrator::set_particle`). A break of a spring restarts the integrator (one more
//! evaluation at that step), so a tearing scene is allowed one per step with a break.

use std::path::Path;

use sprung::{IntegratorKind, World};
use sprung_scene::Scene;

fn world(name: &str, kind: IntegratorKind) -> World<f64> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    let scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut w = scene.build::<f64>().unwrap_or_else(|e| panic!("{e}"));
    w.set_integrator(kind);
    w
}

/// Evaluations over `steps` steps after the first, and the number of steps at which a spring broke.
fn count(name: &str, kind: IntegratorKind, steps: u64) -> (u64, u64) {
    let mut w = world(name, kind);
    // The first step may evaluate once more (velocity Verlet and Boris start with no
    // acceleration kept); count from the second.
    w.step()
        .unwrap_or_else(|e| panic!("{name} under {kind}: {e}"));
    let e0 = w.evaluations();
    let mut break_steps = 0;
    for _ in 0..steps {
        let broken = w.broken_springs().len();
        w.step()
            .unwrap_or_else(|e| panic!("{name} under {kind}: {e}"));
        if w.broken_springs().len() > broken {
            break_steps += 1;
        }
    }
    (w.evaluations() - e0, break_steps)
}

#[test]
fn one_force_evaluation_per_step_in_scenes_with_contact_attachments_and_plasticity() {
    // pile: particle pairs on the ground; cloth_on_sphere: colliders; hanging_rope and
    // cloth: pins; jelly: a soft body bouncing; plastic_bar: creep; tearing_cloth:
    // breaking, attachments on a path.
    let scenes = [
        ("pile.toml", 150),
        ("cloth_on_sphere.toml", 100),
        ("jelly.toml", 100),
        ("plastic_bar.toml", 100),
        ("tearing_cloth.toml", 150),
    ];
    for (name, steps) in scenes {
        for kind in IntegratorKind::ALL {
            let (evaluations, breaks) = count(name, kind, steps);
            let expected = steps * u64::from(kind.evaluations_per_step());
            assert!(
                evaluations >= expected && evaluations <= expected + breaks,
                "{name} under {kind}: {evaluations} force evaluations in {steps} steps \
                 (expected {expected}, plus at most one per step with a break: {breaks})"
            );
        }
    }
}
