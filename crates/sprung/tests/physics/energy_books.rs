//! The energy books summed inside the force pass (physics.md §7; forces/springs/books.rs):
//! the fused step of symplectic Euler and Euler sums the springs' potential and damping
//! power with their forces, and the world books the half step at the end of each step when
//! the next pass (or a report) gives the power there. What these tests hold it to:
//! - the books change no position or velocity, fused or generic;
//! - the dissipated energy is the trapezoid rule on the damping power Σ k_D·(d̂·(v_b − v_a))²
//!   (computed here spring by spring in f64 from the states the world went through), plus
//!   the exact loss of the velocity damping factor;
//! - the books are the same whether a report is asked for every step or only at the end,
//!   and for 1 or 2 threads (bit for bit);
//! - the balance total + dissipated holds on a damped cloth.
//!
//! The cloth is 130 × 130 (three chunks of particles, in parallel), as in fused_step.rs.

use crate::common::cloth;
use sprung::{IntegratorKind, Real, StepSettings, Vector3, VelocityDamping, World};

const SIDE: usize = 130;
const DT: f64 = 1.0 / 600.0;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn world<R: Real>(kind: IntegratorKind, energy: bool, fused: bool) -> World<R> {
    let mut w = cloth::<R>(SIDE, SIDE, vec![(0, 0), (SIDE - 1, 0)], kind, DT);
    w.set_settings(StepSettings {
        energy_tracking: energy,
        fused,
        damping: VelocityDamping::Exact(0.05),
        ..w.settings()
    })
    .unwrap();
    w
}

fn state_bits<R: Real>(w: &mut World<R>) -> Vec<u64> {
    let v = w.velocities();
    w.positions()
        .iter()
        .chain(&v)
        .flat_map(|p| p.to_array())
        .map(|c| c.as_f64().to_bits())
        .collect()
}

/// Σ k_D·(d̂·(v_b − v_a))² over the model's springs, in f64.
fn damping_power<R: Real>(w: &mut World<R>) -> f64 {
    let v = w.velocities();
    let (m, x) = (w.model(), w.positions());
    let sp = &m.springs;
    (0..sp.len())
        .map(|s| {
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            let d = sprung::real::to_f64::<R>(x[b] - x[a]);
            let u = sprung::real::to_f64::<R>(v[b] - v[a]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let rate = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / len;
            sp.damping[s].as_f64() * rate * rate
        })
        .sum()
}

/// ½·Σ m|v|² over the moving particles.
fn kinetic<R: Real>(w: &mut World<R>) -> f64 {
    let v = w.velocities();
    let m = w.model();
    (0..v.len())
        .filter(|&i| m.inv_mass[i] != R::zero())
        .map(|i| 0.5 * m.mass[i].as_f64() * v[i].length_squared().as_f64())
        .sum()
}

#[test]
fn the_books_change_no_position_or_velocity() {
    for kind in [IntegratorKind::SymplecticEuler, IntegratorKind::Euler] {
        let run = |energy: bool, fused: bool| {
            let mut w = world::<f32>(kind, energy, fused);
            w.step_n(60).unwrap();
            state_bits(&mut w)
        };
        let off = run(false, true);
        assert!(off == run(true, true), "{kind}: fused, books on vs off");
        assert!(
            off == run(true, false),
            "{kind}: generic with books vs fused without"
        );
    }
}

#[test]
fn dissipated_energy_is_the_trapezoid_rule_on_the_damping_power() {
    let mut w = world::<f64>(IntegratorKind::SymplecticEuler, true, true);
    let c = VelocityDamping::Exact(0.05).factor(DT);
    let (mut want, mut d0) = (0.0, damping_power(&mut w));
    for _ in 0..100 {
        w.step().unwrap();
        let d1 = damping_power(&mut w);
        // The velocity damping factor c removes KE_after·(1/c² − 1) exactly.
        want += 0.5 * DT * (d0 + d1) + kinetic(&mut w) * (1.0 / (c * c) - 1.0);
        d0 = d1;
    }
    // Only now is a report asked for: the last half step was booked by no pass yet.
    let got = w.energy().dissipated;
    assert!(want > 1e-6, "the cloth dissipates ({want} J)");
    assert!(
        (got - want).abs() <= 1e-9 * want,
        "dissipated {got} J, trapezoid rule {want} J"
    );
}

#[test]
fn the_books_do_not_depend_on_when_they_are_read_or_on_the_thread_count() {
    let books = |threads: usize, every_step: bool| {
        in_pool(threads, || {
            let mut w = world::<f32>(IntegratorKind::SymplecticEuler, true, true);
            let mut rows = Vec::new();
            for step in 1..=40 {
                w.step().unwrap();
                if every_step || step % 20 == 0 {
                    let e = w.energy();
                    if step % 20 == 0 {
                        rows.push([e.kinetic, e.total, e.dissipated].map(f64::to_bits));
                    }
                }
            }
            rows
        })
    };
    let base = books(2, false);
    assert_eq!(base, books(2, true), "reports every step or every 20");
    assert_eq!(base, books(1, false), "1 thread or 2");
}

#[test]
fn total_plus_dissipated_holds_on_a_damped_cloth() {
    let mut w = world::<f64>(IntegratorKind::SymplecticEuler, true, true);
    let e0 = w.energy();
    let mut worst: f64 = 0.0;
    for _ in 0..6 {
        w.step_n(25).unwrap();
        let e = w.energy();
        worst = worst.max((e.total + e.dissipated - e0.total).abs());
    }
    let e = w.energy();
    let scale = e
        .kinetic
        .max(e0.potential_term("gravity").unwrap() - e.potential_term("gravity").unwrap());
    assert!(e.dissipated > 1e-3 * scale, "it dissipates: {e:?}");
    // Symplectic Euler's own energy error is O(ω·dt) of the energy moved; the books close
    // to well within it.
    assert!(
        worst <= 0.02 * scale,
        "balance error {worst} J against {scale} J"
    );
}
