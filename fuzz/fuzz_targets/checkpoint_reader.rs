//! Arbitrary bytes as a checkpoint file, and as a snapshot restored into a small world:
//! refused with an error or accepted, never a panic; a world that accepts a snapshot still
//! steps (or errors) without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprung::Snapshot;
use sprung_scene::{Checkpoint, Scene};

const SCENE: &str = include_str!("../../scenes/pendulum.toml");

fuzz_target!(|data: &[u8]| {
    if let Ok(ck) = Checkpoint::decode(data, "fuzz.ckpt") {
        if let Ok(mut w) = ck.world::<f64>() {
            let _ = w.step_n(2);
        }
    }
    // Most mutations fail the checksum: the snapshot reader gets the bytes directly too.
    let Ok(scene) = Scene::from_str(SCENE, "pendulum.toml") else {
        return;
    };
    for kind in [sprung::IntegratorKind::Leapfrog, sprung::IntegratorKind::Xpbd] {
        let Ok(mut w) = scene.build::<f64>() else {
            return;
        };
        w.set_integrator(kind);
        let before = w.snapshot();
        match w.restore(&Snapshot::from_bytes(data.to_vec())) {
            Ok(()) => {
                let _ = w.step_n(2);
            }
            Err(_) => assert!(w.snapshot() == before, "a refused restore changed the world"),
        }
    }
});
