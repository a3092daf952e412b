//! The fused step (springs summed and particles updated chunk by chunk in one pass, used by
//! symplectic Euler and Euler) against the generic path (every force into an array, then the
//! update): the same bits, for any thread count, with and without forces other than springs
//! and gravity, and the same error when a run blows up.
//!
//! The cloth is 130 × 130 = 16,900 particles, three chunks of `sprung::spring_plan::PLAN_CHUNK`
//! and above `sprung::parallel::PARALLEL_THRESHOLD`, so the chunks run in parallel and a few
//! thousand springs cross between chunks.

use crate::common::cloth;
use sprung::forces::Drag;
use sprung::parallel::PARALLEL_THRESHOLD;
use sprung::spring_plan::PLAN_CHUNK;
use sprung::{Error, IntegratorKind, Real, Vector3, World};

const SIDE: usize = 130;

fn bits<R: Real>(w: &mut World<R>) -> Vec<u64> {
    let v = w.velocities();
    w.positions()
        .iter()
        .chain(&v)
        .flat_map(|p| p.to_array())
        .map(|c| c.as_f64().to_bits())
        .collect()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Positions and velocities (as bits) after 150 steps of 1/600 s.
fn run<R: Real>(kind: IntegratorKind, fused: bool, drag: bool) -> Vec<u64> {
    let mut w = cloth::<R>(SIDE, SIDE, vec![(0, 0), (SIDE - 1, 0)], kind, 1.0 / 600.0);
    assert!(w.model().particle_count() > PARALLEL_THRESHOLD);
    assert!(w.model().spring_plan().chunks() >= 3);
    assert!(!w.model().spring_plan().crossing().is_empty());
    if drag {
        w.add_force(Box::new(Drag::new(0.05, 0.01)));
    }
    w.set_fused_step(fused);
    w.set_energy_tracking(false);
    w.step_n(150).unwrap();
    // The run did something: the free edge fell.
    let low = w
        .positions()
        .iter()
        .map(|p| p.to_array()[1].as_f64())
        .fold(0.0, f64::min);
    assert!(low < -0.1, "the cloth did not fall: lowest y = {low}");
    bits(&mut w)
}

fn same<R: Real>(kind: IntegratorKind, drag: bool) {
    let generic = in_pool(1, || run::<R>(kind, false, drag));
    let fused1 = in_pool(1, || run::<R>(kind, true, drag));
    let fused2 = in_pool(2, || run::<R>(kind, true, drag));
    let differ = generic.iter().zip(&fused1).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ, 0,
        "{kind} drag={drag}: fused differs from generic in {differ} values"
    );
    assert!(
        fused1 == fused2,
        "{kind} drag={drag}: fused 1 vs 2 threads differ"
    );
}

#[test]
fn symplectic_euler_fused_equals_generic_f32() {
    same::<f32>(IntegratorKind::SymplecticEuler, false);
    same::<f32>(IntegratorKind::SymplecticEuler, true);
}

#[test]
fn symplectic_euler_fused_equals_generic_f64() {
    same::<f64>(IntegratorKind::SymplecticEuler, false);
    same::<f64>(IntegratorKind::SymplecticEuler, true);
}

#[test]
fn euler_fused_equals_generic() {
    same::<f64>(IntegratorKind::Euler, true);
    same::<f32>(IntegratorKind::Euler, false);
}

#[test]
fn fused_and_generic_report_the_same_blow_up() {
    // Stiff springs at a step far beyond 2/ω: the run must fail, at the same step and
    // particle either way.
    let fail = |fused: bool| {
        let mut w = cloth::<f64>(SIDE, 3, vec![(0, 0)], IntegratorKind::SymplecticEuler, 0.05);
        assert!(w.model().particle_count() < PLAN_CHUNK);
        w.set_fused_step(fused);
        // Followed to its overflow: the runaway check, which stops it earlier, is off.
        w.set_runaway_check(None).unwrap();
        match w.step_n(10_000) {
            Err(Error::Unstable {
                step,
                particle,
                quantity,
                ..
            }) => (step, particle, quantity),
            other => panic!("expected a blow-up, got {other:?}"),
        }
    };
    let (a, b) = (fail(true), fail(false));
    assert_eq!(a, b);
    assert!(a.0 > 1, "it blew up at step {}", a.0);
}
