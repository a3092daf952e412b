//! Springs (physics.md §4): Hooke force f_a = k·(|d| − ℓ)·d/|d|, f_b = −f_a ("a stretched
//! spring pulls its ends together; a compressed one pushes them apart"); spring damping
//! f_a = k_D·(d̂·(v_b − v_a))·d̂, which "slows stretching and shrinking only, not rigid
//! motion"; and, the forces being equal and opposite, conservation of momentum.

use crate::common;
use crate::common::{momentum, momentum_scale, v3, wiggle, wiggle_mass};
use sprung::forces::{Force, ForceContext, SpringForces};
use sprung::{IntegratorKind, Model, ModelBuilder, Particle, SpringParams, Vec3, World};

/// Two free particles, a at `pa` and b at `pb`, one spring (k, k_D, ℓ).
fn pair(pa: [f64; 3], pb: [f64; 3], ma: f64, mb: f64, k: f64, kd: f64, rest: f64) -> ModelBuilder {
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at(pa, ma));
    let c = b.add_particle(Particle::at(pb, mb));
    b.add_spring(a, c, SpringParams::new(k, kd), Some(rest));
    b
}

/// The spring forces on every particle at (x, v).
fn forces(model: &Model<f64>, x: &[Vec3<f64>], v: &[Vec3<f64>]) -> Vec<Vec3<f64>> {
    let ctx = ForceContext {
        model,
        t: 0.0,
        x,
        v,
    };
    let mut f = vec![v3::<f64>([0.0; 3]); x.len()];
    SpringForces::<f64>::new().accumulate(&ctx, &mut f);
    f
}

#[test]
fn stretched_spring_pulls_its_ends_together_and_compressed_one_pushes_them_apart() {
    let dir = v3::<f64>([1.0 / 3.0, 2.0 / 3.0, -2.0 / 3.0]); // a unit vector
    let (k, rest) = (40.0, 0.8);
    let pa = [0.2, -0.1, 0.3];
    for len in [1.2, 0.5] {
        let pb = (v3::<f64>(pa) + dir * len).to_array();
        let (model, state) = pair(pa, pb, 1.0, 1.0, k, 0.0, rest)
            .finalize::<f64>()
            .unwrap();
        let f = forces(&model, &state.x, &state.v);
        let expected = dir * (k * (len - rest)); // on a
        assert!(
            (f[0] - expected).length() < 1e-12,
            "len {len}: f_a {:?} vs {expected:?}",
            f[0]
        );
        assert!((f[1] + f[0]).length() < 1e-15, "f_b = −f_a");
        let along = f[0].dot(dir); // > 0: a is pulled toward b
        if len > rest {
            assert!(
                along > 0.0,
                "stretched: f_a·d̂ = {along} must pull a toward b"
            );
        } else {
            assert!(
                along < 0.0,
                "compressed: f_a·d̂ = {along} must push a away from b"
            );
        }
        // Potential energy ½k(|d| − ℓ)².
        let ctx = ForceContext {
            model: &model,
            t: 0.0,
            x: &state.x,
            v: &state.v,
        };
        let u = SpringForces::<f64>::new().potential_energy(&ctx).unwrap();
        assert!((u - 0.5 * k * (len - rest).powi(2)).abs() < 1e-13);
    }
}

#[test]
fn one_tiny_step_accelerates_the_ends_along_the_spring_with_a_equal_f_over_m() {
    // a stretched (1.5 m, ℓ = 1 m) and compressed (0.6 m) spring between 1 kg and 3 kg.
    for (len, sign) in [(1.5_f64, 1.0_f64), (0.6, -1.0)] {
        let b = pair([0.0; 3], [len, 0.0, 0.0], 1.0, 3.0, 12.0, 0.0, 1.0);
        let (model, state) = b.finalize::<f64>().unwrap();
        let dt = 1e-7;
        let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, dt).unwrap();
        w.step().unwrap();
        let v = w.velocities();
        let f = 12.0 * (len - 1.0); // magnitude along +x on a
        assert!(
            (v[0].x / dt - f).abs() < 1e-9 * f.abs(),
            "a_a = {} vs {f}",
            v[0].x / dt
        );
        assert!(
            (v[1].x / dt + f / 3.0).abs() < 1e-9 * f.abs(),
            "a_b = {}",
            v[1].x / dt
        );
        assert!(v[0].x * sign > 0.0 && v[1].x * sign < 0.0);
        assert!(v[0].y == 0.0 && v[0].z == 0.0 && v[1].y == 0.0 && v[1].z == 0.0);
    }
}

#[test]
fn spring_damping_force_is_k_d_times_the_relative_speed_along_the_spring() {
    let dir = v3::<f64>([0.6, 0.0, 0.8]);
    let (model, state) = pair([0.0; 3], dir.to_array(), 1.0, 1.0, 10.0, 2.5, 1.0)
        .finalize::<f64>()
        .unwrap();
    // Ends at rest length (no Hooke force); b moves away along d̂ at 0.4 m/s plus any
    // perpendicular velocity, a moves perpendicular to d̂.
    let perp = v3::<f64>([0.8, 0.5, -0.6]);
    assert!(perp.dot(dir).abs() < 1e-15);
    let v = vec![perp * 2.0, dir * 0.4 + perp * -1.0];
    let f = forces(&model, &state.x, &v);
    let expected = dir * (2.5 * 0.4);
    assert!(
        (f[0] - expected).length() < 1e-14,
        "{:?} vs {expected:?}",
        f[0]
    );
    assert!((f[1] + expected).length() < 1e-14);
    // Purely perpendicular relative motion: no damping force at all.
    let f = forces(&model, &state.x, &[perp, perp * -3.0]);
    assert!(f[0].length() < 1e-14 && f[1].length() < 1e-14, "{f:?}");
}

#[test]
fn spring_damping_leaves_a_rigidly_translating_pair_undamped() {
    for kind in IntegratorKind::ALL {
        let mut b = ModelBuilder::new();
        b.add_particle(Particle::at([0.0; 3], 1.0).with_velocity([1.0, 2.0, 3.0]));
        b.add_particle(Particle::at([0.3, 0.4, 0.0], 2.0).with_velocity([1.0, 2.0, 3.0]));
        b.add_spring(0, 1, SpringParams::new(50.0, 5.0), None);
        let (model, state) = b.finalize::<f64>().unwrap();
        let mut w = World::new(model, state, kind, 1e-3).unwrap();
        let e0 = w.energy();
        w.step_n(1_000).unwrap();
        let e = w.energy();
        assert!(
            (e.kinetic - e0.kinetic).abs() < 1e-12 * e0.kinetic,
            "{kind}: KE changed"
        );
        assert!(
            e.dissipated.abs() < 1e-12,
            "{kind}: dissipated {}",
            e.dissipated
        );
        let d = w.positions()[1] - w.positions()[0];
        assert!(
            (d.length() - 0.5).abs() < 1e-12,
            "{kind}: length {}",
            d.length()
        );
    }
}

/// A pair of 1 kg particles rotating rigidly at angular speed Ω = 2 rad/s about their
/// centre, at separation L = 1 m, with a spring whose tension supplies the centripetal force
/// exactly: k·(L − ℓ) = m·Ω²·L/2. Uniform circular motion is then an exact solution.
fn rotating_pair(kind: IntegratorKind, kd: f64, dt: f64) -> World<f64> {
    let (omega, k, len) = (2.0, 100.0, 1.0);
    let r = len / 2.0;
    let rest = len - omega * omega * r / k;
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([r, 0.0, 0.0], 1.0).with_velocity([0.0, omega * r, 0.0]));
    b.add_particle(Particle::at([-r, 0.0, 0.0], 1.0).with_velocity([0.0, -omega * r, 0.0]));
    b.add_spring(0, 1, SpringParams::new(k, kd), Some(rest));
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

/// Over 1 s (2 rad) with k_D = 5 and without: (max relative speed along the spring,
/// dissipated / E₀, (E_damped − E_undamped) / E₀), and the final position of particle 0.
fn rotate(kind: IntegratorKind, dt: f64) -> (f64, f64, f64, Vec3<f64>) {
    let mut damped = rotating_pair(kind, 5.0, dt);
    let mut free = rotating_pair(kind, 0.0, dt);
    let e0 = damped.energy().total;
    let mut along: f64 = 0.0;
    for _ in 0..(1.0 / dt).round() as usize {
        damped.step().unwrap();
        free.step().unwrap();
        let x = damped.positions();
        let d = (x[0] - x[1]) / (x[0] - x[1]).length();
        let v = damped.velocities();
        along = along.max(d.dot(v[0] - v[1]).abs());
    }
    let (ed, ef) = (damped.energy(), free.energy());
    (
        along,
        ed.dissipated / e0,
        (ed.total - ef.total) / e0,
        damped.positions()[0],
    )
}

#[test]
fn spring_damping_leaves_a_rigidly_rotating_pair_undamped() {
    // RK4 evaluates the damping with whole-step velocities; velocity Verlet, leapfrog and
    // verlet with a whole-step velocity predicted to O(dt²): the rigid rotation stays rigid
    // to the integrator's accuracy and nothing is dissipated.
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::VelocityVerlet,
        IntegratorKind::Leapfrog,
        IntegratorKind::Verlet,
    ] {
        let (along, diss, de, p) = rotate(kind, 1e-3);
        assert!(
            along < 1e-6,
            "{kind}: relative speed along the spring {along} (Ωr = 1)"
        );
        assert!(diss < 1e-12, "{kind}: dissipated {diss} of E0");
        assert!(
            de.abs() < 1e-12,
            "{kind}: damped and undamped energies differ by {de}"
        );
        let exact = v3::<f64>([0.5 * 2f64.cos(), 0.5 * 2f64.sin(), 0.0]);
        assert!((p - exact).length() < 1e-5, "{kind}: {p:?} vs {exact:?}");
    }
}

#[test]
fn spring_damping_damps_a_stretching_pair_as_the_damped_oscillator_closed_form() {
    // Two 1 kg ends at rest length, flying apart at relative speed u. The stretch s obeys
    // μ·s'' = −k·s − k_D·s' with μ = ½ kg: s(t) = (u/ω_d)·e^(−γt)·sin(ω_d t), γ = k_D/(2μ),
    // ω_d = sqrt(k/μ − γ²). The energy lost is reported as dissipated.
    let (k, kd, u) = (50.0, 1.0, 0.6);
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.0; 3], 1.0).with_velocity([-u / 2.0, 0.0, 0.0]));
    b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0).with_velocity([u / 2.0, 0.0, 0.0]));
    b.add_spring(0, 1, SpringParams::new(k, kd), None);
    let (model, state) = b.finalize::<f64>().unwrap();
    let dt = 1e-3;
    let mut w = World::new(model, state, IntegratorKind::Rk4, dt).unwrap();
    let e0 = w.energy().total;
    let (mu, gamma) = (0.5, kd / (2.0 * 0.5));
    let wd = (k / mu - gamma * gamma).sqrt();
    for _ in 0..3_000 {
        w.step().unwrap();
        let t = w.time();
        let s = w.positions()[1].x - w.positions()[0].x - 1.0;
        let exact = u / wd * (-gamma * t).exp() * (wd * t).sin();
        assert!((s - exact).abs() < 1e-9, "t = {t}: stretch {s} vs {exact}");
    }
    let e = w.energy();
    assert!(
        e.total < 0.1 * e0,
        "3 s at γ = 1/s must remove most of the energy: {}",
        e.total
    );
    assert!(
        // The dissipated energy is the trapezoid rule on the dissipated power: O(dt²).
        (e.total + e.dissipated - e0).abs() < 1e-5 * e0,
        "total {} + dissipated {} vs start {e0}",
        e.total,
        e.dissipated
    );
}

/// An irregular free 3-D chain of 24 particles with neighbour and i–i+2 springs (damped).
fn tangle(kind: IntegratorKind) -> World<f64> {
    let mut b = ModelBuilder::new();
    for i in 0..24 {
        let off = wiggle(i + 100, 0.03);
        let x = [-0.6 + 0.05 * i as f64 + off[0], off[1], off[2]];
        b.add_particle(Particle::at(x, wiggle_mass(i)).with_velocity(wiggle(i, 0.5)));
    }
    for i in 0..23 {
        b.add_spring(i, i + 1, SpringParams::new(80.0, 0.2), None);
        if i + 2 < 24 {
            b.add_spring(i, i + 2, SpringParams::new(20.0, 0.0), Some(0.09));
        }
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, 1e-3).unwrap()
}

#[test]
fn isolated_spring_system_conserves_momentum_for_every_integrator() {
    for kind in IntegratorKind::ALL {
        let mut w = tangle(kind);
        let p0 = momentum(&mut w);
        let scale = momentum_scale(&mut w);
        let x0 = w.positions().to_vec();
        w.step_n(1_000).unwrap();
        let p = momentum(&mut w);
        let dp = common::norm(common::sub(p, p0));
        assert!(
            dp <= 1e-12 * scale,
            "{kind}: momentum changed by {dp} (scale {scale})"
        );
        // The system did move and deform (the test is not vacuous).
        assert!(
            common::max_distance::<f64>(w.positions(), &x0) > 0.1,
            "{kind}"
        );
    }
}
