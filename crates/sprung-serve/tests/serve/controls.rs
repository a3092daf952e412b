//! The controls act on the simulation: pause and step, settings, drag, explosion, reset,
//! blow-up.

use crate::common::{Client, cloth_scene, energies, positions, server};
use serde_json::json;
use std::time::Duration;

#[tokio::test]
async fn pause_and_step_take_exactly_the_steps_asked() {
    let srv = server(cloth_scene("step", 4, 1.0 / 600.0), Duration::from_secs(5));
    let mut c = Client::connect(&srv).await;
    c.send(json!({"type": "pause"})).await;
    // Frames after the pause show the same step count.
    let mut h = c.frame().await.0;
    while h.flags & sprung_serve::protocol::flags::PAUSED == 0 {
        h = c.frame().await.0;
    }
    let paused = c.frame().await.0;
    assert_eq!(paused.c, c.frame().await.0.c);
    c.send(json!({"type": "step", "steps": 7})).await;
    let mut after = c.frame().await.0;
    while after.c == paused.c {
        after = c.frame().await.0;
    }
    assert_eq!(after.c, paused.c + 7);
    assert!((after.t - paused.t - 7.0 / 600.0).abs() < 1e-9);
    // `step` with no count: one display frame's worth (1/60 s = 10 steps).
    c.send(json!({"type": "step"})).await;
    let mut next = c.frame().await.0;
    while next.c == after.c {
        next = c.frame().await.0;
    }
    assert_eq!(next.c, after.c + 10);
}

#[tokio::test]
async fn settings_rebuild_keeping_the_state_and_drag_pulls_a_particle() {
    let srv = server(cloth_scene("drag", 6, 1.0 / 600.0), Duration::from_secs(5));
    let mut c = Client::connect(&srv).await;
    let scene = c.text("scene").await;
    let terms: Vec<String> = serde_json::from_value(scene["energy_terms"].clone()).unwrap();
    assert_eq!(
        terms,
        [
            "kinetic",
            "spring",
            "gravity",
            "dissipated",
            "injected",
            "balance"
        ]
    );
    c.send(json!({"type": "pause"})).await;
    let (h, b) = c.frame().await;
    let x0 = positions(&h, &b);

    // f64 and rk4: the new world starts from the positions the old one had.
    c.send(json!({"type": "settings", "integrator": "rk4", "precision": "f64"}))
        .await;
    let s = c.text("scene").await;
    assert_eq!(s["settings"]["integrator"], "rk4");
    assert_eq!(s["settings"]["precision"], "f64");
    let (h, b) = c.frame().await;
    assert_ne!(h.flags & sprung_serve::protocol::flags::F64, 0);
    let x1 = positions(&h, &b);
    let moved = x0
        .iter()
        .zip(&x1)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f32::max))
        .fold(0.0, f32::max);
    assert!(moved < 0.05, "the rebuilt world jumped by {moved} m");

    // Drag the free corner (last particle) 1 m up for 0.5 s: it rises towards the target,
    // and the pull's work is booked as injected energy.
    let i = 35;
    let start = x1[i];
    let target = [start[0] as f64, start[1] as f64 + 1.0, start[2] as f64];
    c.send(json!({"type": "drag_start", "particle": i, "target": target}))
        .await;
    c.send(json!({"type": "step", "steps": 300})).await;
    let (h, b) = loop {
        let (h, b) = c.frame().await;
        if h.c >= 300 {
            break (h, b);
        }
    };
    let x2 = positions(&h, &b);
    assert!(
        x2[i][1] > start[1] + 0.3,
        "dragged particle at y = {} from {}",
        x2[i][1],
        start[1]
    );
    let e = energies(&h, &b);
    assert!(e[4] > 0.0, "injected energy {}", e[4]);
    c.send(json!({"type": "drag_end"})).await;
}

#[tokio::test]
async fn an_explosion_kicks_particles_outwards_and_is_booked_as_injected() {
    let srv = server(cloth_scene("boom", 6, 1.0 / 600.0), Duration::from_secs(5));
    let mut c = Client::connect(&srv).await;
    c.send(json!({"type": "pause"})).await;
    let (h, b) = c.frame().await;
    let x0 = positions(&h, &b);
    let e0 = energies(&h, &b);
    // Below the cloth's middle: the front reaches it within a few steps.
    c.send(json!({"type": "explode", "centre": [0.25, 0.5, 0.25], "strength": 0.01}))
        .await;
    c.send(json!({"type": "step", "steps": 30})).await;
    let (h, b) = loop {
        let (h, b) = c.frame().await;
        if h.c >= 30 {
            break (h, b);
        }
    };
    let e1 = energies(&h, &b);
    assert!(e1[4] > e0[4] + 1e-4, "injected {} then {}", e0[4], e1[4]);
    // The middle particle moved up (away from the centre below it) against gravity.
    let mid = 3 * 6 + 3;
    assert!(positions(&h, &b)[mid][1] > x0[mid][1]);
}

#[tokio::test]
async fn a_blow_up_pauses_tells_and_reset_recovers() {
    let srv = server(
        cloth_scene("blowup", 5, 1.0 / 600.0),
        Duration::from_secs(5),
    );
    let mut c = Client::connect(&srv).await;
    // Forward Euler with dt 0.05: ω·dt = 0.05·√(200/0.01)·√2 ≈ 10, far past stable.
    c.send(json!({"type": "settings", "integrator": "euler", "dt": 0.05}))
        .await;
    let u = c.text("unstable").await;
    assert_eq!(u["integrator"], "euler");
    let msg = u["message"].as_str().unwrap();
    assert!(
        msg.starts_with("simulation became unstable") || msg.starts_with("simulation ran away"),
        "{msg}"
    );
    let (h, _) = c.frame().await;
    assert_ne!(h.flags & sprung_serve::protocol::flags::UNSTABLE, 0);
    c.send(json!({"type": "play"})).await;
    let e = c.text("error").await;
    assert!(
        e["message"]
            .as_str()
            .unwrap()
            .starts_with("play refused: the simulation blew up")
    );
    c.send(json!({"type": "settings", "integrator": "symplectic_euler", "dt": 1.0 / 600.0}))
        .await;
    c.text("scene").await;
    c.send(json!({"type": "play"})).await;
    let (h, b) = loop {
        let (h, b) = c.frame().await;
        if h.flags & sprung_serve::protocol::flags::PAUSED == 0 && h.c > 20 {
            break (h, b);
        }
    };
    assert_eq!(h.flags & sprung_serve::protocol::flags::UNSTABLE, 0);
    assert!(
        positions(&h, &b)
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite()))
    );
}

#[tokio::test]
async fn the_topology_message_describes_the_model() {
    let srv = server(cloth_scene("topo", 6, 1.0 / 600.0), Duration::from_secs(5));
    let mut c = Client::connect(&srv).await;
    let (h, b) = loop {
        if let crate::common::Received::Topology(h, b) = c.next().await {
            break (h, b);
        }
    };
    // 6 × 6 cloth: 2·5·6 structural springs, 2·5·5 triangles, two pinned corners.
    assert_eq!((h.n, h.a, h.b), (36, 60, 50));
    let springs = h.a as usize;
    let tris = h.b as usize;
    assert_eq!(
        b.len(),
        40 + 8 * springs + 4 * springs + 12 * tris + 4 * 36 + 36
    );
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let f32_at = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    // Every spring joins two particles 0.1 m apart at rest.
    for s in 0..springs {
        let (a, bb) = (u32_at(40 + 8 * s), u32_at(44 + 8 * s));
        assert!(a < 36 && bb < 36 && a != bb);
        assert!((f32_at(40 + 8 * springs + 4 * s) - 0.1).abs() < 1e-6);
    }
    let pins = &b[b.len() - 36..];
    assert_eq!(pins.iter().filter(|&&p| p == 1).count(), 2);
}
