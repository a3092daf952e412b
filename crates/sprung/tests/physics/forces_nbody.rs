//! N-body gravity (physics.md §4): Kepler orbits with the direct sum, Barnes–Hut against
//! direct summation, and the potential energy of both methods.

use sprung::forces::{Force, ForceContext, NBodyGravity, NBodyMethod, NBodyParams};
use sprung::{IntegratorKind, Model, ModelBuilder, Particle, Vec3, World};
use std::f64::consts::TAU;

/// A fixed simple PRNG (splitmix64), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) as f64 / (1u64 << 32) as f64 / (1u64 << 32) as f64
    }
}

/// Two bodies (masses m1, m2, G = 1) on their relative orbit with separation `r0` at
/// periapsis and relative speed `v0` perpendicular to it, centre of mass at rest.
fn two_body(m1: f64, m2: f64, r0: f64, v0: f64, dt: f64) -> World<f64> {
    let m = m1 + m2;
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([-r0 * m2 / m, 0.0, 0.0], m1).with_velocity([
        0.0,
        -v0 * m2 / m,
        0.0,
    ]));
    b.add_particle(Particle::at([r0 * m1 / m, 0.0, 0.0], m2).with_velocity([
        0.0,
        v0 * m1 / m,
        0.0,
    ]));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, dt).unwrap();
    let g = NBodyGravity::<f64>::new(NBodyParams::new(1.0, 0.0, NBodyMethod::Direct)).unwrap();
    w.add_force(Box::new(g));
    w
}

fn separation(w: &World<f64>) -> Vec3<f64> {
    w.positions()[1] - w.positions()[0]
}

#[test]
fn circular_orbit_returns_to_its_start_after_one_period() {
    // ω² a³ = G·M: 10,000 leapfrog steps per period; leapfrog's phase error per orbit is
    // about 2π·(ω·dt)²/24 ≈ 1e-7 rad.
    let (m1, m2, a) = (1.0f64, 1e-3, 1.0);
    let omega = ((m1 + m2) / (a * a * a)).sqrt();
    let period = TAU / omega;
    let mut w = two_body(m1, m2, a, omega * a, period / 10_000.0);
    let start = w.positions().to_vec();
    let mut worst_radius: f64 = 0.0;
    for _ in 0..100 {
        w.step_n(100).unwrap();
        worst_radius = worst_radius.max((separation(&w).length() - a).abs());
    }
    let err = (0..2)
        .map(|i| (w.positions()[i] - start[i]).length())
        .fold(0.0, f64::max);
    println!("circular orbit: return error {err:.3e}·a, radius error {worst_radius:.3e}·a");
    assert!(
        err < 1e-6 * a,
        "after one period the bodies are {err} from their start"
    );
    assert!(
        worst_radius < 1e-6 * a,
        "the radius strayed by {worst_radius}"
    );
}

#[test]
fn elliptic_orbit_period_obeys_keplers_third_law() {
    // e = 0.5, a = 1: start at periapsis r_p = a(1 − e) with v_p = sqrt(G·M·(1 + e)/r_p);
    // T = 2π·sqrt(a³/(G·M)). The period is the time the separation takes to turn by 2π.
    let (m1, m2, a, e) = (1.0f64, 0.3, 1.0, 0.5);
    let m = m1 + m2;
    let rp = a * (1.0 - e);
    let vp = (m * (1.0 + e) / rp).sqrt();
    let kepler = TAU * (a * a * a / m).sqrt();
    let dt = kepler / 20_000.0;
    let mut w = two_body(m1, m2, rp, vp, dt);
    let (mut turned, mut prev) = (0.0, 0.0f64);
    let mut period = None;
    for _ in 0..30_000 {
        w.step().unwrap();
        let d = separation(&w);
        let angle = d.y.atan2(d.x);
        let mut step = angle - prev;
        if step < -std::f64::consts::PI {
            step += TAU;
        }
        if turned + step >= TAU {
            // Linear interpolation inside the step that completes the turn.
            let frac = (TAU - turned) / step;
            period = Some(w.time() - dt + frac * dt);
            break;
        }
        turned += step;
        prev = angle;
    }
    let period = period.expect("the orbit closes");
    let rel = (period / kepler - 1.0).abs();
    println!("elliptic orbit: period {period} vs Kepler {kepler}: relative error {rel:.3e}");
    assert!(
        rel < 1e-4,
        "period {period}, Kepler's third law gives {kepler}"
    );
}

/// `n` bodies in the unit cube with masses in [0.5, 1.5], at rest.
fn random_bodies(n: usize, seed: u64) -> (Model<f64>, Vec<Vec3<f64>>) {
    let mut rng = Rng(seed);
    let mut b = ModelBuilder::new();
    for _ in 0..n {
        let x = [rng.next(), rng.next(), rng.next()];
        b.add_particle(Particle::at(x, 0.5 + rng.next()));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    (model, state.x)
}

fn forces(model: &Model<f64>, x: &[Vec3<f64>], method: NBodyMethod) -> Vec<Vec3<f64>> {
    let mut g = NBodyGravity::<f64>::new(NBodyParams::new(1.0, 1e-3, method)).unwrap();
    let v = vec![Vec3::<f64>::ZERO; x.len()];
    let ctx = ForceContext {
        model,
        t: 0.0,
        x,
        v: &v,
    };
    let mut f = vec![Vec3::<f64>::ZERO; x.len()];
    g.accumulate(&ctx, &mut f);
    f
}

#[test]
fn barnes_hut_matches_direct_summation_on_ten_thousand_bodies() {
    let n = 10_000;
    let (model, x) = random_bodies(n, 7);
    let direct = forces(&model, &x, NBodyMethod::Direct);
    let bh = forces(&model, &x, NBodyMethod::BarnesHut { theta: 0.5 });
    let mut rel: Vec<f64> = (0..n)
        .map(|i| (bh[i] - direct[i]).length() / direct[i].length())
        .collect();
    rel.sort_by(f64::total_cmp);
    let (median, p99) = (rel[n / 2], rel[n * 99 / 100]);
    println!(
        "barnes_hut θ = 0.5: median relative error {median:.3e}, 99th percentile {p99:.3e}, max {:.3e}",
        rel[n - 1]
    );
    assert!(median < 5e-3, "median relative force error {median}");
    assert!(
        p99 < 3e-2,
        "99th percentile of the relative force error {p99}"
    );

    // θ = 0 opens every node: the direct sum in another order, equal to rounding.
    let exact = forces(&model, &x, NBodyMethod::BarnesHut { theta: 0.0 });
    let worst = (0..n)
        .map(|i| (exact[i] - direct[i]).length() / direct[i].length())
        .fold(0.0, f64::max);
    println!("barnes_hut θ = 0: largest relative difference from direct {worst:.3e}");
    assert!(worst < 1e-12, "θ = 0 differs from direct by {worst}");
}

#[test]
fn both_methods_report_the_pairwise_potential_energy() {
    // U = −Σ_{i<j} G m_i m_j / sqrt(r² + ε²), summed here by hand.
    let n = 300;
    let (model, x) = random_bodies(n, 11);
    let v = vec![Vec3::<f64>::ZERO; n];
    let ctx = ForceContext {
        model: &model,
        t: 0.0,
        x: &x,
        v: &v,
    };
    let mut expected = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            let r2 = (x[j] - x[i]).length_squared() + 1e-6;
            expected -= 2.0 * model.mass[i] * model.mass[j] / r2.sqrt();
        }
    }
    for method in [NBodyMethod::Direct, NBodyMethod::BarnesHut { theta: 0.5 }] {
        let g = NBodyGravity::<f64>::new(NBodyParams::new(2.0, 1e-3, method)).unwrap();
        let u = g.potential_energy(&ctx).unwrap();
        assert!(
            (u / expected - 1.0).abs() < 1e-12,
            "{}: U = {u}, expected {expected}",
            method.name()
        );
    }
}

#[test]
fn barnes_hut_energy_tree_agrees_with_the_direct_energy_on_many_bodies() {
    // Above DIRECT_POTENTIAL_MAX sources the Barnes–Hut potential comes from the tree.
    let n = sprung::forces::DIRECT_POTENTIAL_MAX + 500;
    let (model, x) = random_bodies(n, 3);
    let v = vec![Vec3::<f64>::ZERO; n];
    let ctx = ForceContext {
        model: &model,
        t: 0.0,
        x: &x,
        v: &v,
    };
    let u = |method| {
        NBodyGravity::<f64>::new(NBodyParams::new(1.0, 1e-3, method))
            .unwrap()
            .potential_energy(&ctx)
            .unwrap()
    };
    let (direct, tree) = (
        u(NBodyMethod::Direct),
        u(NBodyMethod::BarnesHut { theta: 0.5 }),
    );
    let rel = (tree / direct - 1.0).abs();
    println!("potential energy: tree vs direct relative difference {rel:.3e}");
    assert!(rel < 1e-3, "tree {tree} vs direct {direct}");
}
