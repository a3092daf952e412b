//! Charges in fields (physics.md §4): the Boris pusher in a uniform magnetic field
//! (cyclotron radius, constant kinetic energy, E×B drift), forward Euler spiralling out, and
//! Coulomb's law converting potential into kinetic energy.

use sprung::forces::{CoulombParams, Electric, ElectricParams, Magnetic, NBodyMethod};
use sprung::{IntegratorKind, ModelBuilder, Particle, Vec3, Vector3, World};
use std::f64::consts::TAU;

/// One particle of mass `m` and charge `q` at the origin with velocity `v0`, in a uniform
/// B and E.
fn charge_in_fields(
    kind: IntegratorKind,
    q: f64,
    m: f64,
    v0: [f64; 3],
    b: [f64; 3],
    e: [f64; 3],
    dt: f64,
) -> World<f64> {
    let mut builder = ModelBuilder::new();
    let i = builder.add_particle(Particle::at([0.0; 3], m).with_velocity(v0));
    builder.set_charge(i, q);
    let (model, state) = builder.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, dt).unwrap();
    w.add_force(Box::new(Magnetic::uniform(b)));
    if e != [0.0; 3] {
        w.add_force(Box::new(Electric::<f64>::uniform(e).unwrap()));
    }
    w
}

fn kinetic(w: &mut World<f64>) -> f64 {
    w.energy().kinetic
}

#[test]
fn boris_circles_at_the_cyclotron_radius_with_constant_kinetic_energy() {
    // q = −2 C, m = 0.5 kg, B = 3 T along z, v = 4 m/s along x: r = m·v/(|q|·B) = 1/3 m,
    // ω = |q|·B/m = 12 rad/s; centre c = x0 + m·(v × B)/(q·B²). 100,000 steps of ω·dt = 0.012.
    let (q, m, bz, speed) = (-2.0f64, 0.5, 3.0, 4.0);
    let radius = m * speed / (q.abs() * bz);
    let omega = q.abs() * bz / m;
    let dt = 0.012 / omega;
    let mut w = charge_in_fields(
        IntegratorKind::Boris,
        q,
        m,
        [speed, 0.0, 0.0],
        [0.0, 0.0, bz],
        [0.0; 3],
        dt,
    );
    let v0 = Vec3::<f64>::new(speed, 0.0, 0.0);
    let centre = v0.cross(Vec3::<f64>::new(0.0, 0.0, bz)) * (m / (q * bz * bz));
    let ke0 = kinetic(&mut w);
    let (mut worst_r, mut worst_ke): (f64, f64) = (0.0, 0.0);
    for _ in 0..1000 {
        w.step_n(100).unwrap();
        let r = (w.positions()[0] - centre).length();
        worst_r = worst_r.max((r / radius - 1.0).abs());
        worst_ke = worst_ke.max((kinetic(&mut w) / ke0 - 1.0).abs());
    }
    println!(
        "boris: radius error {worst_r:.3e}, kinetic energy error {worst_ke:.3e} over 100,000 steps"
    );
    assert!(worst_r < 1e-6, "radius off by {worst_r} (relative)");
    assert!(
        worst_ke < 1e-10,
        "kinetic energy changed by {worst_ke} (relative)"
    );
    assert!(w.positions()[0].z.abs() < 1e-12, "the orbit left its plane");
}

#[test]
fn forward_euler_spirals_a_charge_outward_where_boris_does_not() {
    // Euler's velocity update v += (q/m)·v×B·dt multiplies |v| by sqrt(1 + ω²dt²) every step.
    let (q, m, b) = (1.0, 1.0, [0.0, 0.0, 1.0]);
    let dt = TAU / 200.0;
    let mut euler = charge_in_fields(
        IntegratorKind::Euler,
        q,
        m,
        [1.0, 0.0, 0.0],
        b,
        [0.0; 3],
        dt,
    );
    let mut boris = charge_in_fields(
        IntegratorKind::Boris,
        q,
        m,
        [1.0, 0.0, 0.0],
        b,
        [0.0; 3],
        dt,
    );
    let (e0, b0) = (kinetic(&mut euler), kinetic(&mut boris));
    euler.step_n(1000).unwrap();
    boris.step_n(1000).unwrap();
    let grown = kinetic(&mut euler) / e0;
    let expected = (1.0 + dt * dt).powi(1000);
    assert!(
        (grown / expected - 1.0).abs() < 1e-9,
        "euler: kinetic energy ×{grown}, expected ×{expected}"
    );
    assert!(grown > 2.0);
    assert!((kinetic(&mut boris) / b0 - 1.0).abs() < 1e-12);
}

#[test]
fn crossed_fields_drift_at_e_cross_b_over_b_squared() {
    // E = 2 V/m along y, B = 0.5 T along z (q/m = 1): v_d = E×B/|B|² = (4, 0, 0) m/s.
    let (e, b) = ([0.0, 2.0, 0.0], [0.0, 0.0, 0.5]);
    let drift = Vec3::<f64>::new(e[1] * b[2], 0.0, 0.0) / (b[2] * b[2]);
    let dt = 1e-3;
    // Started at the drift velocity the Lorentz force vanishes: a straight line.
    let mut w = charge_in_fields(IntegratorKind::Boris, 1.0, 1.0, drift.to_array(), b, e, dt);
    w.step_n(10_000).unwrap();
    let v = w.velocities()[0];
    assert!(
        (v - drift).length() < 1e-12 * drift.length(),
        "velocity {v:?}, drift {drift:?}"
    );
    // Started at rest it gyrates (period 2π/ω = 4π s) about a centre moving at v_d: over 40
    // periods the mean velocity is v_d up to one gyration diameter (2·|v_d|/ω) per run time.
    let mut w = charge_in_fields(IntegratorKind::Boris, 1.0, 1.0, [0.0; 3], b, e, dt);
    let t = 40.0 * 2.0 * TAU;
    w.step_n((t / dt).round() as u64).unwrap();
    let mean = w.positions()[0] / w.time();
    let bound = 2.0 * drift.length() / 0.5 / w.time();
    println!("E×B drift: mean velocity {mean:?}, expected {drift:?}");
    assert!(
        (mean - drift).length() < bound,
        "mean velocity {mean:?}, drift {drift:?}"
    );
    assert!((mean - drift).length() < 1e-3 * drift.length());
}

#[test]
fn coulomb_repulsion_conserves_total_energy() {
    // Two like charges (q = 1 C, m = 1 kg, k = 1) released 0.1 m apart from rest: U = k·q²/r
    // turns into kinetic energy; leapfrog with dt far below the time scale sqrt(m·r³/(k·q²)).
    let mut b = ModelBuilder::new();
    for x in [-0.05, 0.05] {
        let i = b.add_particle(Particle::at([x, 0.0, 0.0], 1.0));
        b.set_charge(i, 1.0);
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1e-5).unwrap();
    let coulomb = CoulombParams::new(1.0, 0.0, NBodyMethod::Direct);
    w.add_force(Box::new(
        Electric::<f64>::new(ElectricParams {
            field: [0.0; 3],
            coulomb: Some(coulomb),
        })
        .unwrap(),
    ));
    let e0 = w.energy();
    assert!((e0.potential_term("electric").unwrap() - 10.0).abs() < 1e-12);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        w.step_n(1000).unwrap();
        worst = worst.max((w.energy().total / e0.total - 1.0).abs());
    }
    let e1 = w.energy();
    let r = (w.positions()[1] - w.positions()[0]).length();
    println!(
        "coulomb: largest relative energy error {worst:.3e}; separation {r:.3} m, kinetic {:.4} J",
        e1.kinetic
    );
    assert!(worst < 1e-6, "total energy changed by {worst} (relative)");
    assert!(
        e1.kinetic > 0.9 * 10.0 * (1.0 - 0.1 / r),
        "kinetic {} at r = {r}",
        e1.kinetic
    );
}

/// Coulomb forces (k = 1, ε = 0.01 m) on charged particles at rest, by `method`.
fn coulomb_forces(x: &[[f64; 3]], q: &[f64], method: NBodyMethod) -> (Vec<Vec3<f64>>, f64) {
    use sprung::forces::{Force, ForceContext};
    let mut b = ModelBuilder::new();
    for (p, &qi) in x.iter().zip(q) {
        let i = b.add_particle(Particle::at(*p, 1.0));
        b.set_charge(i, qi);
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let v = vec![Vec3::<f64>::ZERO; x.len()];
    let ctx = ForceContext {
        model: &model,
        t: 0.0,
        x: &state.x,
        v: &v,
    };
    let params = ElectricParams {
        field: [0.0; 3],
        coulomb: Some(CoulombParams::new(1.0, 0.01, method)),
    };
    let mut e = Electric::<f64>::new(params).unwrap();
    let mut f = vec![Vec3::<f64>::ZERO; x.len()];
    e.accumulate(&ctx, &mut f);
    (f, e.potential_energy(&ctx).unwrap())
}

#[test]
fn barnes_hut_coulomb_sees_a_neutral_cluster_by_its_dipole() {
    // 40 charges ±1 (net zero, a dipole moment from their placement) in a 0.1 m box, and a probe
    // charge 10 m away: the cluster's monopole is zero, so without the dipole term the probe
    // would feel nothing; with it the error is the quadrupole's, ~ (0.1/10) of the field.
    let mut x = Vec::new();
    let mut q = Vec::new();
    for k in 0..40 {
        let s = k as f64;
        x.push([
            (s * 0.37).fract() * 0.1,
            (s * 0.61).fract() * 0.1,
            (s * 0.83).fract() * 0.1,
        ]);
        q.push(if k % 2 == 0 { 1.0 } else { -1.0 });
    }
    x.push([10.0, 3.0, -2.0]);
    q.push(1.0);
    let probe = x.len() - 1;
    let (direct, _) = coulomb_forces(&x, &q, NBodyMethod::Direct);
    let (bh, _) = coulomb_forces(&x, &q, NBodyMethod::BarnesHut { theta: 0.5 });
    let rel = (bh[probe] - direct[probe]).length() / direct[probe].length();
    println!("neutral cluster seen from 10 m: relative error {rel:.3e}");
    assert!(direct[probe].length() > 0.0);
    assert!(rel < 2e-2, "relative error {rel}");
}

#[test]
fn barnes_hut_coulomb_on_a_mixed_sign_lattice() {
    // Alternating charges +1 / −1.5 on a jittered 12³ lattice: the net force on a charge is a
    // small remainder of large, cancelling terms, so the error is measured against the force
    // scale Σ_j |k q_i q_j| / r² (what the expansion's truncation is relative to).
    let n = 12;
    let (mut x, mut q) = (Vec::new(), Vec::new());
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let jitter = ((i * 31 + j * 17 + k * 7) % 11) as f64 * 0.01;
                x.push([i as f64 + jitter, j as f64, k as f64 - jitter]);
                q.push(if (i + j + k) % 2 == 0 { 1.0 } else { -1.5 });
            }
        }
    }
    let (direct, u_direct) = coulomb_forces(&x, &q, NBodyMethod::Direct);
    let (bh, u_bh) = coulomb_forces(&x, &q, NBodyMethod::BarnesHut { theta: 0.5 });
    let scale = |i: usize| -> f64 {
        let pi = Vec3::<f64>::from_array(x[i]);
        (0..x.len())
            .filter(|&j| j != i)
            .map(|j| (q[i] * q[j]).abs() / (Vec3::<f64>::from_array(x[j]) - pi).length_squared())
            .sum()
    };
    let mut rel: Vec<f64> = (0..x.len())
        .map(|i| (bh[i] - direct[i]).length() / direct[i].length())
        .collect();
    let mut scaled: Vec<f64> = (0..x.len())
        .map(|i| (bh[i] - direct[i]).length() / scale(i))
        .collect();
    rel.sort_by(f64::total_cmp);
    scaled.sort_by(f64::total_cmp);
    let m = rel.len();
    println!(
        "mixed-sign lattice: relative error median {:.3e}, 99th {:.3e}; against the |q| scale median {:.3e}, 99th {:.3e}",
        rel[m / 2],
        rel[m * 99 / 100],
        scaled[m / 2],
        scaled[m * 99 / 100]
    );
    assert!(
        scaled[m * 99 / 100] < 1e-2,
        "99th percentile of the scaled error {}",
        scaled[m * 99 / 100]
    );
    assert!(rel[m / 2] < 5e-2, "median relative error {}", rel[m / 2]);
    assert!(
        (u_bh - u_direct).abs() < 1e-12 * u_direct.abs(),
        "below DIRECT_POTENTIAL_MAX both energies are direct"
    );
}
