//! Impulses and teleports (physics.md §5: "Impulse: v += J / m, applied once … Teleport
//! (kinematic displacement): p += d with no physical cause. In Verlet, move p_old too.") and
//! scheduled events, for every integrator.

use crate::common::{oscillator, v3};
use sprung::control::Discontinuity;
use sprung::{IntegratorKind, ModelBuilder, Particle, ScheduledEvent, World};

const J: [f64; 3] = [0.3, -0.2, 0.5];
const D: [f64; 3] = [0.05, -0.02, 0.01];

/// One free particle (no forces at all) of mass 2 kg.
fn free_particle(kind: IntegratorKind, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.1, -0.3, 0.2], 2.0).with_velocity([0.4, 0.1, -0.2]));
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

#[test]
fn impulse_changes_whole_step_velocity_by_j_over_m_and_not_the_position() {
    // In a force field (the oscillator, bob of 2 kg), mid-run.
    for kind in IntegratorKind::ALL {
        let mut w = oscillator::<f64>(kind, 3.0, 0.5, 2.0, 0.01);
        w.step_n(23).unwrap();
        let x = w.positions().to_vec();
        let v = w.velocities();
        w.apply_impulse(1, J).unwrap();
        assert_eq!(w.positions(), &x[..], "{kind}: an impulse moved a particle");
        let dv = w.velocities()[1] - v[1];
        let expected = v3::<f64>(J) / 2.0;
        assert!(
            (dv - expected).length() < 1e-12,
            "{kind}: Δv = {dv:?}, J/m = {expected:?}"
        );
        // The energy put in is the change of kinetic energy, ½m(|v + J/m|² − |v|²).
        let v1 = v[1] + expected;
        let de = 0.5 * 2.0 * (v1.length_squared() - v[1].length_squared());
        let injected = w.energy().injected;
        assert!(
            (injected - de).abs() < 1e-12,
            "{kind}: injected {injected} vs ΔKE {de}"
        );
    }
}

#[test]
fn teleport_moves_the_position_and_keeps_the_velocity_of_a_free_particle() {
    for kind in IntegratorKind::ALL {
        let mut w = free_particle(kind, 0.01);
        w.step_n(17).unwrap();
        let x = w.positions()[0];
        let v = w.velocities()[0];
        w.teleport(0, D).unwrap();
        assert!(
            (w.positions()[0] - (x + v3::<f64>(D))).length() < 1e-15,
            "{kind}"
        );
        assert!(
            (w.velocities()[0] - v).length() < 1e-12,
            "{kind}: velocity changed"
        );
    }
}

#[test]
fn teleport_keeps_the_whole_step_velocity_in_a_force_field() {
    // World::teleport promises "keeping its velocity", and World::velocities returns the
    // whole-step velocity "whatever the integrator stores". In a spring field the
    // acceleration changes with the position, so an integrator that kept only its stored
    // half-step velocity (leapfrog's v_{n−1/2}, verlet's p_now − p_old) would report a
    // whole-step velocity that jumps by (a_new − a_old)·dt/2 = −ω²·d·dt/2 (regression test).
    let mut wrong = Vec::new();
    for kind in IntegratorKind::ALL {
        let mut w = oscillator::<f64>(kind, 3.0, 0.5, 2.0, 0.01);
        w.step_n(23).unwrap();
        let x = w.positions()[1];
        let v = w.velocities()[1];
        w.teleport(1, D).unwrap();
        assert!(
            (w.positions()[1] - (x + v3::<f64>(D))).length() < 1e-15,
            "{kind}"
        );
        let dv = (w.velocities()[1] - v).length();
        if dv >= 1e-12 {
            wrong.push(format!("{kind}: Δv = {dv:.6e} m/s"));
        }
    }
    // (For the record: ω²·|d|·dt/2 = 2.4648e-3 m/s here.)
    assert!(
        wrong.is_empty(),
        "teleport changed the whole-step velocity: {wrong:?}"
    );
}

#[test]
fn free_particle_ends_at_the_same_place_after_an_impulse_whatever_the_integrator() {
    // With no forces every method is exact: x = x₀ + v₀·t₁ + (v₀ + J/m)·(t − t₁).
    let (dt, n1, n2) = (0.01, 30, 70);
    let x0 = [0.1, -0.3, 0.2];
    let v0 = [0.4, 0.1, -0.2];
    let mut ends = Vec::new();
    for kind in IntegratorKind::ALL {
        let mut w = free_particle(kind, dt);
        w.step_n(n1).unwrap();
        w.apply_impulse(0, J).unwrap();
        w.step_n(n2).unwrap();
        let (t1, t2) = (n1 as f64 * dt, n2 as f64 * dt);
        let expected: [f64; 3] =
            std::array::from_fn(|c| x0[c] + v0[c] * t1 + (v0[c] + J[c] / 2.0) * t2);
        let x = w.positions()[0];
        assert!(
            (x - v3::<f64>(expected)).length() < 1e-12,
            "{kind}: {x:?} vs {expected:?}"
        );
        ends.push(x);
    }
    for (k, x) in ends.iter().enumerate() {
        assert!(
            (*x - ends[0]).length() < 1e-12,
            "{} differs",
            IntegratorKind::ALL[k]
        );
    }
}

#[test]
fn impulse_on_a_pinned_particle_does_nothing() {
    for kind in IntegratorKind::ALL {
        let mut w = oscillator::<f64>(kind, 3.0, 0.5, 2.0, 0.01);
        w.step_n(5).unwrap();
        let x = w.positions().to_vec();
        let v = w.velocities();
        w.apply_impulse(0, [10.0, 20.0, 30.0]).unwrap();
        assert_eq!(w.positions(), &x[..], "{kind}");
        let v2 = w.velocities();
        assert_eq!(
            v2[0],
            v3::<f64>([0.0; 3]),
            "{kind}: pinned particle got a velocity"
        );
        assert!(
            (v2[1] - v[1]).length() < 1e-14,
            "{kind}: the bob was affected"
        );
        w.step_n(5).unwrap();
        assert_eq!(w.positions()[0], x[0], "{kind}: the pinned anchor moved");
        assert_eq!(w.energy().injected, 0.0, "{kind}");
    }
}

#[test]
fn scheduled_impulse_fires_exactly_once_at_the_step_that_reaches_its_time() {
    // dt = 0.01; an event at t = 0.05 is due at the end of step 5 (t₅ = 0.05), one at
    // t = 0.0537 at the end of step 6 (the first t_n >= 0.0537).
    for kind in IntegratorKind::ALL {
        let mut w = free_particle(kind, 0.01);
        let v0 = w.velocities()[0];
        for time in [0.05, 0.0537] {
            w.schedule(ScheduledEvent {
                time,
                particles: vec![0],
                what: Discontinuity::Impulse(J),
            })
            .unwrap();
        }
        let dv = v3::<f64>(J) / 2.0;
        let mut seen = Vec::new();
        for n in 1..=20u64 {
            w.step().unwrap();
            let kicks = ((w.velocities()[0] - v0).length() / dv.length()).round() as u32;
            seen.push(kicks);
            let expected = match n {
                1..=4 => 0,
                5 => 1,
                _ => 2,
            };
            assert_eq!(kicks, expected, "{kind}: after step {n} (t = {})", w.time());
        }
        // Exactly J/m each, not approximately.
        assert!(
            (w.velocities()[0] - (v0 + dv * 2.0)).length() < 1e-12,
            "{kind}: {seen:?}"
        );
    }
}

#[test]
fn scheduled_teleport_and_queued_impulse_apply_at_the_end_of_their_step() {
    for kind in IntegratorKind::ALL {
        let dt = 0.01;
        let mut w = free_particle(kind, dt);
        let x0 = w.positions()[0];
        let v0 = w.velocities()[0];
        w.schedule(ScheduledEvent {
            time: 0.03,
            particles: vec![0],
            what: Discontinuity::Teleport(D),
        })
        .unwrap();
        w.step_n(3).unwrap();
        // Three free steps, then the teleport.
        let expected = x0 + v0 * (3.0 * dt) + v3::<f64>(D);
        assert!(
            (w.positions()[0] - expected).length() < 1e-14,
            "{kind}: teleport at step 3"
        );
        w.step_n(5).unwrap();
        let expected = x0 + v0 * (8.0 * dt) + v3::<f64>(D);
        assert!(
            (w.positions()[0] - expected).length() < 1e-13,
            "{kind}: teleported twice?"
        );
        assert!((w.velocities()[0] - v0).length() < 1e-13, "{kind}");

        // A queued impulse is applied after the integration of the next step: that step
        // moves the particle at the old velocity.
        let x = w.positions()[0];
        w.queue_impulse(0, J).unwrap();
        assert!(
            (w.velocities()[0] - v0).length() < 1e-13,
            "{kind}: applied too early"
        );
        w.step().unwrap();
        assert!(
            (w.positions()[0] - (x + v0 * dt)).length() < 1e-13,
            "{kind}"
        );
        let v = w.velocities()[0];
        assert!((v - (v0 + v3::<f64>(J) / 2.0)).length() < 1e-12, "{kind}");
        w.step().unwrap();
        assert!(
            (w.velocities()[0] - v).length() < 1e-13,
            "{kind}: queued impulse applied twice"
        );
    }
}

#[test]
fn scheduled_event_on_several_particles_kicks_each_by_its_own_mass() {
    let mut b = ModelBuilder::new();
    for m in [1.0, 2.0, 4.0] {
        b.add_particle(Particle::at([0.0; 3], m));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 0.1).unwrap();
    w.schedule(ScheduledEvent {
        time: 0.1,
        particles: vec![0, 1, 2],
        what: Discontinuity::Impulse(J),
    })
    .unwrap();
    w.step().unwrap();
    let v = w.velocities();
    for (i, m) in [1.0, 2.0, 4.0].into_iter().enumerate() {
        assert!((v[i] - v3::<f64>(J) / m).length() < 1e-15, "particle {i}");
    }
    // Momentum added: 3·J in total.
    let p: f64 = (0..3).map(|i| w.model().mass[i] * v[i].x).sum();
    assert!((p - 3.0 * J[0]).abs() < 1e-15);
}
