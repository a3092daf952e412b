//! Property tests (proptest) over random worlds: particles anywhere, springs between any
//! two, any masses, stiffnesses, damping and velocities.
//!
//! - momentum: with no external force and no pin, Σ m·v stays where it was, to rounding,
//!   for every integrator (springs pull both ends equally; XPBD's projections are
//!   mass-weighted; implicit Euler takes out the residual's mean), 48 cases;
//! - energy: with velocity and spring damping, the symplectic integrators below their
//!   stability limit (ω·dt ≤ 0.2 from the stability module's ω, scaled for the most
//!   connected particle) never end with more energy than they started with, and never
//!   exceed it by more than their shadow energy's offset (ω·dt of it), 48 cases;
//! - threads: a random cloth of more than 16,384 particles (so that the loops run in
//!   parallel) steps to the same bits at 1 and 2 threads, 4 cases;
//! - snapshots: snapshot, step, restore, step gives the same bits twice, 48 cases.
//!
//! 148 cases in all, a few seconds in the test profile.

use proptest::prelude::*;
use sprung::{IntegratorKind, ModelBuilder, Particle, Real, SpringParams, VelocityDamping, World};

/// A random world's description.
#[derive(Clone, Debug)]
struct Desc {
    particles: Vec<([f64; 3], [f64; 3], f64)>,
    springs: Vec<(usize, usize, f64, f64, f64)>,
}

fn desc() -> impl Strategy<Value = Desc> {
    (2usize..12).prop_flat_map(|n| {
        let p = (
            prop::array::uniform3(-1.0f64..1.0),
            prop::array::uniform3(-1.0f64..1.0),
            0.2f64..3.0,
        );
        let s = (0..n, 0..n, 1.0f64..200.0, 0.0f64..0.5, 0.2f64..1.5);
        (
            prop::collection::vec(p, n),
            prop::collection::vec(s, 1..3 * n),
        )
            .prop_map(|(particles, springs)| Desc {
                particles,
                springs: springs.into_iter().filter(|s| s.0 != s.1).collect(),
            })
    })
}

/// The world, and a dt with ω·dt = `omega_dt` for the stiffest spring, scaled down by the
/// square root of the largest number of springs on one particle.
fn world<R: Real>(d: &Desc, kind: IntegratorKind, omega_dt: f64, spring_damping: bool) -> World<R> {
    let mut b = ModelBuilder::new();
    for &(x, v, m) in &d.particles {
        b.add_particle(Particle::at(x, m).with_velocity(v));
    }
    let mut degree = vec![0usize; d.particles.len()];
    for &(a, c, k, kd, l) in &d.springs {
        let kd = if spring_damping { kd } else { 0.0 };
        b.add_spring(a, c, SpringParams::new(k, kd), Some(l));
        degree[a] += 1;
        degree[c] += 1;
    }
    let (model, state) = b.finalize::<R>().expect("valid model");
    let deg = degree.iter().copied().max().unwrap_or(1).max(1) as f64;
    let dt = match sprung::stiffest_spring(&model, 1.0) {
        Some(r) => omega_dt / (r.omega * deg.sqrt()),
        None => 1e-3,
    };
    World::new(model, state, kind, dt).expect("valid world")
}

fn momentum<R: Real>(w: &mut World<R>) -> ([f64; 3], f64) {
    let v = w.velocities();
    let m = &w.model().mass;
    let (mut p, mut scale) = ([0.0; 3], 0.0);
    for (i, vi) in v.iter().enumerate() {
        let vi = sprung::real::to_f64::<R>(*vi);
        for c in 0..3 {
            p[c] += m[i].as_f64() * vi[c];
            scale += (m[i].as_f64() * vi[c]).abs();
        }
    }
    (p, scale)
}

fn kind() -> impl Strategy<Value = IntegratorKind> {
    prop::sample::select(IntegratorKind::ALL.to_vec())
}

fn symplectic() -> impl Strategy<Value = IntegratorKind> {
    prop::sample::select(
        IntegratorKind::ALL
            .into_iter()
            .filter(|k| k.is_symplectic())
            .collect::<Vec<_>>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn an_isolated_system_keeps_its_momentum(d in desc(), kind in kind()) {
        let mut w = world::<f64>(&d, kind, 0.3, true);
        let (p0, s0) = momentum(&mut w);
        let mut worst: f64 = 0.0;
        for _ in 0..40 {
            w.step().unwrap();
            let (p, s) = momentum(&mut w);
            let scale = s0.max(s).max(1e-12);
            for c in 0..3 {
                worst = worst.max((p[c] - p0[c]).abs() / scale);
            }
        }
        // Rounding only: a few ulps per step and particle.
        prop_assert!(worst < 1e-11, "{kind}: momentum moved by {worst:e} of its scale");
    }

    #[test]
    fn damped_symplectic_integrators_never_gain_energy(d in desc(), kind in symplectic()) {
        let omega_dt = 0.2;
        let mut w = world::<f64>(&d, kind, omega_dt, true);
        w.set_damping(VelocityDamping::Exact(0.5)).unwrap();
        let e0 = w.energy().total;
        let mut high = e0;
        for _ in 0..200 {
            w.step().unwrap();
            high = high.max(w.energy().total);
        }
        let end = w.energy().total;
        prop_assert!(end <= e0, "{kind}: energy went from {e0} to {end}");
        prop_assert!(
            high <= e0 * (1.0 + omega_dt),
            "{kind}: energy reached {high} from {e0} (more than its shadow's offset)"
        );
    }

    #[test]
    fn snapshot_restore_step_equals_step(
        d in desc(),
        kind in kind(),
        before in 0u64..20,
        after in 1u64..20,
    ) {
        let mut w = world::<f64>(&d, kind, 0.3, true);
        w.step_n(before).unwrap();
        let s = w.snapshot();
        w.step_n(after).unwrap();
        let once = w.snapshot();
        w.restore(&s).unwrap();
        prop_assert!(w.snapshot() == s);
        w.step_n(after).unwrap();
        prop_assert!(w.snapshot() == once, "{kind}: replay differs");
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    #[test]
    fn a_large_random_cloth_gives_the_same_bits_at_1_and_2_threads(
        w in 130usize..=140,
        h in 127usize..=135,
        kind in kind(),
        seed in any::<u64>(),
    ) {
        let run = || {
            let mut b = ModelBuilder::new();
            b.cloth(&sprung::ClothDesc {
                name: "cloth".into(),
                origin: [0.0; 3],
                u: [1.0, 0.0, 0.0],
                v: [0.0, 0.0, 1.0],
                width: w,
                height: h,
                spacing: 0.01,
                particle_mass: 0.001,
                radius: 0.0,
                structural: SpringParams::new(10.0, 0.001),
                shear: Some(SpringParams::new(2.0, 0.0)),
                bending: None,
                pins: vec![(0, 0), (w - 1, 0)],
            })
            .unwrap();
            // Random extra springs across the cloth (crossing the plan's chunks).
            let n = w * h;
            let mut s = seed | 1;
            for _ in 0..64 {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let (a, c) = ((s % n as u64) as usize, ((s >> 32) % n as u64) as usize);
                if a != c {
                    b.add_spring(a, c, SpringParams::new(0.01, 0.0), None);
                }
            }
            let (model, state) = b.finalize::<f64>().unwrap();
            let mut world = World::new(model, state, kind, 1e-3).unwrap();
            world.add_force(Box::new(sprung::forces::Gravity::earth()));
            world.step_n(4).unwrap();
            world.snapshot()
        };
        let one = in_pool(1, run);
        let two = in_pool(2, run);
        prop_assert!(one == two, "{kind}: 1 and 2 threads differ");
    }
}
