//! Explosions (physics.md §4): one outward impulse S / max(r, r_min)² per particle, at the end
//! of the step in which the front R(t) = s·(t − t0) passes it.

use sprung::{Explosion, IntegratorKind, ModelBuilder, Particle, Vec3, World};
use std::f64::consts::TAU;

const DT: f64 = 1e-3;

/// Free particles of mass `m` at `points`, no forces.
fn particles(points: &[[f64; 3]], m: f64, kind: IntegratorKind) -> World<f64> {
    let mut b = ModelBuilder::new();
    for &p in points {
        b.add_particle(Particle::at(p, m));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, DT).unwrap()
}

#[test]
fn a_particle_is_hit_once_when_the_front_reaches_it() {
    // Front speed 10 m/s from t0 = 0.05 s: it reaches r = 1.0035 m at t = 0.15035 s, inside the
    // step that ends at t = 0.151 s (step 151). Impulse S/r² = 2/1.0035² N·s on 0.5 kg.
    let r = 1.0035;
    let far = 30.0;
    for kind in IntegratorKind::ALL {
        let mut w = particles(&[[0.0, r, 0.0], [far, 0.0, 0.0]], 0.5, kind);
        w.add_explosion(Explosion::new([0.0; 3], 0.05, 10.0, 2.0))
            .unwrap();
        assert!(w.adds_energy());
        let expected = 2.0 / (r * r) / 0.5;
        let mut hit_at = None;
        for step in 1..=400u64 {
            w.step().unwrap();
            let v = w.velocities();
            let speed = v[0].length();
            if hit_at.is_none() && speed > 0.0 {
                hit_at = Some(step);
                assert!(
                    (v[0] - Vec3::<f64>::new(0.0, expected, 0.0)).length() < 1e-12 * expected,
                    "{kind}: {v:?}"
                );
            } else if hit_at.is_some() {
                assert!(
                    (speed - expected).abs() < 1e-12 * expected,
                    "{kind}: hit again at step {step}"
                );
            }
            // The front has travelled at most 10·(0.4 − 0.05) = 3.5 m: the far one is untouched.
            assert_eq!(v[1], Vec3::<f64>::ZERO, "{kind}");
        }
        assert_eq!(hit_at, Some(151), "{kind}");
        // Energy put in: ½·m·v², counted as injected.
        let e = w.energy();
        assert!(
            (e.injected - 0.5 * 0.5 * expected * expected).abs() < 1e-9 * e.injected,
            "{kind}: {}",
            e.injected
        );
    }
}

#[test]
fn a_symmetric_ring_gets_zero_total_momentum() {
    // 12 particles on a circle of radius 0.05 m < r_min = 0.1 m: each gets S / r_min², outward.
    let ring: Vec<[f64; 3]> = (0..12)
        .map(|k| {
            let a = TAU * k as f64 / 12.0;
            [1.0 + 0.05 * a.cos(), 2.0, 0.05 * a.sin()]
        })
        .collect();
    let mut w = particles(&ring, 2.0, IntegratorKind::VelocityVerlet);
    w.add_explosion(Explosion::new([1.0, 2.0, 0.0], 0.0, 5.0, 0.3))
        .unwrap();
    w.step_n(20).unwrap();
    let v = w.velocities();
    let p = v.iter().fold(Vec3::<f64>::ZERO, |a, &b| a + b * 2.0);
    // Each has 30 N·s: the sum cancels to rounding.
    assert!(p.length() < 1e-14 * 12.0 * 30.0, "total momentum {p:?}");
    for (i, vi) in v.iter().enumerate() {
        assert!(
            (vi.length() * 2.0 - 0.3 / 0.01).abs() < 1e-12,
            "particle {i}: {}",
            vi.length() * 2.0
        );
        let out = Vec3::<f64>::from_array(ring[i]) - Vec3::<f64>::new(1.0, 2.0, 0.0);
        assert!(
            vi.cross(out).length() < 1e-12 * vi.length() * out.length(),
            "radial"
        );
    }
}

#[test]
fn a_shell_spreads_the_same_impulse_over_the_steps_it_overlaps() {
    // Shell width 0.05 m at 10 m/s: the shell takes 5 ms = 5 steps to pass a particle. A heavy
    // particle (1e12 kg at 1e-6 m/s: it does not move) gets S/r² in all, in about five parts.
    let m = 1e12;
    let mut w = particles(&[[2.0003, 0.0, 0.0]], m, IntegratorKind::Leapfrog);
    let mut e = Explosion::new([0.0; 3], 0.0, 10.0, 4e6);
    e.shell_width = 0.05;
    w.add_explosion(e).unwrap();
    let mut parts = 0;
    let mut last = 0.0;
    for _ in 0..300 {
        w.step().unwrap();
        let s = w.velocities()[0].length();
        if s > last {
            parts += 1;
            last = s;
        }
    }
    let total = last * m;
    let expected = 4e6 / (2.0003f64 * 2.0003);
    assert!(
        (total / expected - 1.0).abs() < 1e-6,
        "total impulse {total}, expected {expected}"
    );
    assert!((5..=6).contains(&parts), "spread over {parts} steps");
}

#[test]
fn bad_explosions_are_refused() {
    let mut w = particles(&[[1.0, 0.0, 0.0]], 1.0, IntegratorKind::Leapfrog);
    let mut e = Explosion::new([0.0; 3], 0.0, 0.0, 1.0);
    assert!(
        w.add_explosion(e)
            .unwrap_err()
            .to_string()
            .contains("explosion speed")
    );
    e.speed = 1.0;
    e.min_radius = 0.0;
    assert!(
        w.add_explosion(e)
            .unwrap_err()
            .to_string()
            .contains("explosion min_radius")
    );
}
