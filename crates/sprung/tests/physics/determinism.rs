//! Determinism: "Results are bit-identical for any number of threads: forces are gathered
//! per particle in a fixed order and sums are taken over fixed chunks" (lib.rs).
//!
//! The cloth is 130 × 130 = 16,900 particles and ~100,000 springs, above
//! `sprung::parallel::PARALLEL_THRESHOLD` for both, so every per-particle loop, the
//! per-spring loop and the energy sums run in parallel; gravity, velocity damping and
//! spring damping are on.

use crate::common::cloth;
use sprung::parallel::PARALLEL_THRESHOLD;
use sprung::{IntegratorKind, Real, Vector3, VelocityDamping};

const SIDE: usize = 130;

/// Positions (as bits), total energy and dissipated energy (as bits) after 1/3 s: 200 steps
/// of 1/600 s (100 of 1/300 s for RK4, which evaluates the forces four times per step).
fn run<R: Real>(kind: IntegratorKind) -> (Vec<u64>, u64, u64) {
    let steps = if kind == IntegratorKind::Rk4 {
        100
    } else {
        200
    };
    let dt = 1.0 / (3.0 * steps as f64);
    let mut w = cloth::<R>(SIDE, SIDE, vec![(0, 0), (SIDE - 1, 0)], kind, dt);
    assert!(w.model().particle_count() > PARALLEL_THRESHOLD);
    assert!(w.model().springs.len() > PARALLEL_THRESHOLD);
    w.set_damping(VelocityDamping::Exact(0.2)).unwrap();
    w.step_n(steps).unwrap();
    let bits = w
        .positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(|c| c.as_f64().to_bits())
        .collect();
    // The run did something: the free edge fell (≈ g·t²/2 = 0.54 m at t = 1/3 s).
    let low = w
        .positions()
        .iter()
        .map(|p| p.to_array()[1].as_f64())
        .fold(0.0, f64::min);
    assert!(low < -0.2, "the cloth did not fall: lowest y = {low}");
    let e = w.energy();
    assert!(e.dissipated > 0.0);
    (bits, e.total.to_bits(), e.dissipated.to_bits())
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn same_scene_twice_gives_bit_identical_results() {
    let a = run::<f64>(IntegratorKind::Verlet);
    let b = run::<f64>(IntegratorKind::Verlet);
    assert!(a == b, "two identical runs differ");
}

#[test]
fn one_and_two_threads_give_bit_identical_results_f64() {
    let one = in_pool(1, || run::<f64>(IntegratorKind::Leapfrog));
    let two = in_pool(2, || run::<f64>(IntegratorKind::Leapfrog));
    let three = in_pool(3, || run::<f64>(IntegratorKind::Leapfrog));
    let differing = one.0.iter().zip(&two.0).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing, 0,
        "1 vs 2 threads: {differing} coordinates differ"
    );
    assert_eq!(one.1, two.1, "total energy differs");
    assert_eq!(one.2, two.2, "dissipated energy differs");
    assert!(one == three, "1 vs 3 threads differ");
}

#[test]
fn rk4_with_one_and_two_threads_is_bit_identical() {
    // RK4 uses the two- and three-array parallel loops as well.
    let one = in_pool(1, || run::<f64>(IntegratorKind::Rk4));
    let two = in_pool(2, || run::<f64>(IntegratorKind::Rk4));
    assert!(one == two, "rk4: 1 vs 2 threads differ");
}

#[test]
fn one_and_two_threads_give_bit_identical_results_f32() {
    let one = in_pool(1, || run::<f32>(IntegratorKind::SymplecticEuler));
    let two = in_pool(2, || run::<f32>(IntegratorKind::SymplecticEuler));
    assert!(one == two, "f32: 1 vs 2 threads differ");
}

/// A force that records the pool thread each of its evaluations ran on (`None`: a thread
/// outside rayon's pool), and adds nothing.
struct WhereItRuns(std::sync::Arc<std::sync::Mutex<Vec<Option<usize>>>>);

impl sprung::forces::Force<f64> for WhereItRuns {
    fn name(&self) -> &str {
        "where-it-runs"
    }
    fn accumulate(
        &mut self,
        _ctx: &sprung::forces::ForceContext<f64>,
        _f: &mut [sprung::Vec3<f64>],
    ) {
        self.0.lock().unwrap().push(rayon::current_thread_index());
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// The thread each of `steps` steps of a `side` × `side` cloth evaluated its forces on.
fn threads_of_steps(side: usize, steps: u64) -> Vec<Option<usize>> {
    let mut w = cloth::<f64>(
        side,
        side,
        vec![(0, 0)],
        IntegratorKind::SymplecticEuler,
        1e-3,
    );
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    w.add_force(Box::new(WhereItRuns(seen.clone())));
    w.step_n(steps).unwrap();
    w.step().unwrap();
    let seen = seen.lock().unwrap().clone();
    assert_eq!(seen.len() as u64, steps + 1, "one evaluation per step");
    seen
}

#[test]
fn a_large_world_steps_on_a_pool_thread_and_a_small_one_where_it_is_called() {
    // Above the threshold a step runs whole on a thread of the pool (its parallel loops are
    // then joined by work stealing); below it on the calling thread, which is none of the
    // pool's, with no hand-over per step.
    let threshold = sprung::parallel::threshold();
    assert!(rayon::current_thread_index().is_none());
    assert!(SIDE * SIDE >= threshold && 8 * 8 < threshold);
    assert!(threads_of_steps(SIDE, 3).iter().all(Option::is_some));
    assert!(threads_of_steps(8, 3).iter().all(Option::is_none));
}
