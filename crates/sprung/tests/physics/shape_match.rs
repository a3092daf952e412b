//! Rigid clusters by shape matching (shape_match.rs): rigid while tumbling under gravity with
//! every integrator, no net force or torque from the projection, a soft cluster relaxing to
//! its shape at the closed-form rate, and clear errors for bad clusters.

use crate::common::{wiggle, wiggle_mass};
use glam::DVec3;
use sprung::forces::Gravity;
use sprung::{IntegratorKind, ModelBuilder, Particle, Vec3, World};

/// Eight particles at the corners of a box with sides 0.3, 0.2, 0.1 m plus one inside,
/// masses from `wiggle_mass`, spinning at `omega` about their centre and moving at `vel`.
fn cluster_world(kind: IntegratorKind, dt: f64, omega: [f64; 3], vel: [f64; 3]) -> World<f64> {
    let mut b = ModelBuilder::new();
    let mut pts = Vec::new();
    for k in 0..8 {
        let c = |bit: usize, h: f64| if k & bit == 0 { -h } else { h };
        pts.push([c(1, 0.15), c(2, 0.1), c(4, 0.05)]);
    }
    pts.push([0.03, -0.02, 0.01]);
    let mass: Vec<f64> = (0..pts.len()).map(wiggle_mass).collect();
    let total: f64 = mass.iter().sum();
    let com = pts
        .iter()
        .zip(&mass)
        .fold(DVec3::ZERO, |s, (p, &m)| s + DVec3::from(*p) * m)
        / total;
    let w = DVec3::from(omega);
    for (p, &m) in pts.iter().zip(&mass) {
        let v = DVec3::from(vel) + w.cross(DVec3::from(*p) - com);
        b.add_particle(Particle::at(*p, m).with_velocity(v.to_array()));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

fn distances(x: &[Vec3<f64>]) -> Vec<f64> {
    let mut d = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            d.push((x[i] - x[j]).length());
        }
    }
    d
}

fn worst_relative(d: &[f64], d0: &[f64]) -> f64 {
    d.iter()
        .zip(d0)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_rigid_cluster_keeps_its_distances_while_tumbling_under_gravity_with_every_integrator() {
    let dt = 1e-3;
    for kind in IntegratorKind::ALL {
        let mut w = cluster_world(kind, dt, [3.0, -5.0, 2.0], [0.5, 2.0, 0.0]);
        w.add_force(Box::new(Gravity::earth()));
        let all: Vec<usize> = (0..9).collect();
        assert_eq!(w.add_rigid_cluster(&all, 1.0).unwrap(), 0);
        let d0 = distances(w.positions());
        let x0 = w.positions().to_vec();
        for _ in 0..20 {
            w.step_n(50).unwrap();
            let worst = worst_relative(&distances(w.positions()), &d0);
            assert!(worst <= 1e-6, "{kind}: distances off by {worst} (relative)");
        }
        // It did tumble (turned by about |ω|·t = 6 rad) and fall.
        let turn = w.rigid_clusters()[0].rotation().to_axis_angle().1;
        assert!(turn > 0.5, "{kind}: turned by {turn} rad only");
        let fell = x0[8].y - w.positions()[8].y;
        assert!(fell > 1.0, "{kind}: fell by {fell} m only");
        // The centre of mass falls as a free particle does (the projection moves no mass
        // centre): 2 m/s up, g down, over 1 s: y = 2 − 9.81/2 ± O(dt).
        let m = &w.model().mass;
        let total: f64 = m.iter().sum();
        let com_y = (0..9).map(|i| m[i] * w.positions()[i].y).sum::<f64>() / total;
        let com_y0 = (0..9).map(|i| m[i] * x0[i].y).sum::<f64>() / total;
        let exact = 2.0 - 0.5 * 9.81;
        assert!(
            (com_y - com_y0 - exact).abs() < 0.02,
            "{kind}: centre of mass moved by {} in y, free fall gives {exact}",
            com_y - com_y0
        );
    }
}

#[test]
fn the_projection_conserves_linear_and_angular_momentum_of_a_free_cluster() {
    // No force: symplectic Euler drifts x̃ = x + v·dt, then the projection changes v. The
    // momentum Σ m·v and the angular momentum Σ m·x̃ × v at the drifted positions (where
    // the velocity change is applied) must be unchanged by it, for a rigid and a soft
    // cluster whose particles start with unrelated velocities (a strong deformation).
    for stiffness in [1.0, 0.5] {
        let dt = 0.01;
        let mut w = cluster_world(IntegratorKind::SymplecticEuler, dt, [0.0; 3], [0.0; 3]);
        let v: Vec<Vec3<f64>> = (0..9).map(|i| DVec3::from(wiggle(i, 1.0))).collect();
        w.set_velocities(&v).unwrap();
        w.add_rigid_cluster(&(0..9).collect::<Vec<_>>(), stiffness)
            .unwrap();
        let m = w.model().mass.clone();
        let mut changed = 0.0f64;
        for step in 0..100 {
            let (x0, v0) = (w.positions().to_vec(), w.velocities());
            w.step().unwrap();
            let v1 = w.velocities();
            let drifted: Vec<DVec3> = x0.iter().zip(&v0).map(|(x, v)| *x + *v * dt).collect();
            let (mut p0, mut p1, mut l0, mut l1) =
                (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
            let mut scale = 0.0;
            for i in 0..9 {
                p0 += v0[i] * m[i];
                p1 += v1[i] * m[i];
                l0 += drifted[i].cross(v0[i]) * m[i];
                l1 += drifted[i].cross(v1[i]) * m[i];
                scale += m[i] * v0[i].length() * (1.0 + drifted[i].length());
                changed = changed.max((v1[i] - v0[i]).length());
            }
            assert!(
                (p1 - p0).length() <= 1e-12 * scale,
                "stiffness {stiffness}, step {step}: momentum changed by {}",
                (p1 - p0).length()
            );
            assert!(
                (l1 - l0).length() <= 1e-11 * scale,
                "stiffness {stiffness}, step {step}: angular momentum changed by {}",
                (l1 - l0).length()
            );
        }
        // The projection did change velocities (the test is not vacuous).
        assert!(changed > 0.1, "largest velocity change {changed}");
    }
}

#[test]
fn stiffness_half_moves_a_deformed_cluster_half_way_to_its_shape_and_relaxes_it() {
    let mut w = cluster_world(IntegratorKind::SymplecticEuler, 0.01, [0.0; 3], [0.0; 3]);
    w.add_rigid_cluster(&(0..9).collect::<Vec<_>>(), 0.5)
        .unwrap();
    let d0 = distances(w.positions());
    // Deform it: stretch along x, shear, move one corner.
    let mut x = w.positions().to_vec();
    for p in &mut x {
        p.x *= 1.3;
        p.y += 0.2 * p.z;
    }
    x[3].z += 0.05;
    w.set_positions(&x).unwrap();
    let e_start = worst_relative(&distances(&x), &d0);
    // At rest and with no force the integrator leaves x as it is; the step moves each
    // particle half way to its goal g, and the goal of the moved cluster is the same (its
    // centre and rotation do not change), so g = 2·x₁ − x₀ must be the rest shape, rigidly
    // placed.
    w.step().unwrap();
    let x1 = w.positions().to_vec();
    let g: Vec<Vec3<f64>> = x1.iter().zip(&x).map(|(a, b)| *a * 2.0 - *b).collect();
    let worst = worst_relative(&distances(&g), &d0);
    assert!(
        worst <= 1e-12,
        "the goal is not the rest shape: off by {worst}"
    );
    let half = worst_relative(&distances(&x1), &d0);
    assert!(
        half < e_start && half > 0.2 * e_start,
        "{half} against {e_start}"
    );
    // The deviation then decays by sqrt(1 − s) per step (the projection with its velocity
    // correction is a damped oscillation): after 80 steps 0.707^80 ≈ 1e-12 of it is left.
    w.step_n(80).unwrap();
    let end = worst_relative(&distances(w.positions()), &d0);
    assert!(end <= 1e-6 * e_start, "relaxed to {end} of {e_start} only");
}

#[test]
fn a_cluster_hanging_from_a_pin_swings_rigidly_about_it() {
    let mut w = cluster_world(IntegratorKind::VelocityVerlet, 1e-3, [0.0; 3], [0.0; 3]);
    w.add_force(Box::new(Gravity::earth()));
    // Pin corner 0 (kinematic, held where it is).
    let corner = w.positions()[0].to_array();
    w.attach(sprung::Attachment::point(0, corner)).unwrap();
    w.add_rigid_cluster(&(0..9).collect::<Vec<_>>(), 1.0)
        .unwrap();
    let x0 = w.positions().to_vec();
    let d0 = distances(&x0);
    w.step_n(1000).unwrap();
    assert_eq!(w.positions()[0], x0[0], "the pinned corner moved");
    let worst = worst_relative(&distances(w.positions()), &d0);
    assert!(worst <= 1e-6, "distances off by {worst}");
    assert!(w.positions()[7].y < x0[7].y - 0.05, "it did not swing down");
}

#[test]
fn bad_clusters_are_rejected_with_what_is_wrong_and_allowed() {
    let mut w = cluster_world(IntegratorKind::Leapfrog, 1e-3, [0.0; 3], [0.0; 3]);
    let err = |w: &mut World<f64>, p: &[usize], s: f64| {
        w.add_rigid_cluster(p, s).unwrap_err().to_string()
    };
    assert_eq!(
        err(&mut w, &[], 1.0),
        "rigid cluster particles: the list is empty; give at least 3 particles not on one line"
    );
    assert_eq!(
        err(&mut w, &[0, 1, 9], 1.0),
        "rigid cluster particle: index 9 is out of range (there are 9)"
    );
    assert_eq!(
        err(&mut w, &[0, 1, 2, 1], 1.0),
        "rigid cluster particles: particle 1 is listed twice; each particle may appear once"
    );
    for s in [0.0, -0.5, 1.5, f64::NAN] {
        assert_eq!(
            err(&mut w, &[0, 1, 2], s),
            format!("rigid cluster stiffness: must be in (0, 1] (1: rigid), got {s}")
        );
    }
    assert_eq!(
        err(&mut w, &[0, 1], 1.0),
        "rigid cluster particles: needs at least 3 particles not on one line, got 2"
    );
    // Three corners of a face are not on one line: accepted.
    assert!(w.add_rigid_cluster(&[0, 1, 2], 1.0).is_ok());
    for i in [4, 5, 6] {
        let p = w.positions()[i].to_array();
        w.attach(sprung::Attachment::point(i, p)).unwrap();
    }
    assert_eq!(
        err(&mut w, &[4, 5, 6], 1.0),
        "rigid cluster particles: all of them are pinned; a cluster needs a particle that can move"
    );
}

#[test]
fn particles_on_one_line_are_not_a_rigid_cluster() {
    let mut b = ModelBuilder::new();
    for i in 0..4 {
        b.add_particle(Particle::at([0.1 * i as f64, 0.2 * i as f64, 0.0], 1.0));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap();
    assert_eq!(
        w.add_rigid_cluster(&[0, 1, 2, 3], 1.0)
            .unwrap_err()
            .to_string(),
        "rigid cluster particles: they are all on one line (or at one point); a rigid cluster needs at least 3 particles not on one line"
    );
    assert!(w.rigid_clusters().is_empty());
}
