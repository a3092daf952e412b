//! Time reversibility (physics.md §2: "Leapfrog and Verlet are time-reversible: flip the
//! velocities, run the same number of steps, and the start state comes back (up to
//! rounding). Forward Euler does not." and "Reversing time means flipping the whole-step
//! velocity and rebuilding each integrator's stored state from it").
//!
//! Scene: a free 20-particle spring chain (no pins, no gravity, no damping), masses and
//! velocities from a fixed formula. 10,000 steps forward, `World::reverse()`, 10,000 steps
//! back. The error is measured relative to how far the particles moved in between.

use crate::common::{chain, max_distance};
use sprung::{IntegratorKind, World};

const N: usize = 20;
const STEPS: u64 = 10_000;
const DT: f64 = 1e-3;

fn scene(kind: IntegratorKind) -> World<f64> {
    // Spacing 0.1 m, k = 100 N/m (ω·dt ≈ 0.02 for the fastest mode), speeds ~0.05 m/s.
    // Faster chains (0.3 m/s and up) are chaotic enough over 10 s that rounding errors are
    // amplified past 1e-9 whatever the integrator; this one is not.
    chain::<f64>(N, 0.1, 100.0, 0.05, kind, DT)
}

/// (return error, distance moved): max |x_back − x₀| and max |x_forward − x₀|.
fn round_trip(kind: IntegratorKind) -> (f64, f64, World<f64>) {
    let mut w = scene(kind);
    let x0 = w.positions().to_vec();
    w.step_n(STEPS).unwrap();
    let moved = max_distance::<f64>(w.positions(), &x0);
    w.reverse();
    w.step_n(STEPS).unwrap();
    let back = max_distance::<f64>(w.positions(), &x0);
    (back, moved, w)
}

fn check_reversible(kind: IntegratorKind) {
    let v0: Vec<_> = scene(kind).velocities();
    let (back, moved, mut w) = round_trip(kind);
    assert!(
        moved > 0.2,
        "{kind}: the chain should have moved (max {moved} m)"
    );
    assert!(
        back <= 1e-9 * moved,
        "{kind}: returned within {back} m of the start after moving {moved} m"
    );
    // The velocities come back reversed too. Verlet's velocity is a difference of positions
    // over dt, so its rounding is that of the positions divided by dt: allow 1e-6.
    let tol = if kind == IntegratorKind::Verlet {
        1e-6
    } else {
        1e-9
    };
    let v = w.velocities();
    let dv = v
        .iter()
        .zip(&v0)
        .map(|(a, b)| (*a + *b).length())
        .fold(0.0, f64::max);
    let scale = v0.iter().map(|a| a.length()).fold(0.0, f64::max);
    assert!(
        dv <= tol * scale,
        "{kind}: velocities came back off by {dv} (scale {scale})"
    );
    // And the time is 2·STEPS·dt on the clock (reversal flips velocities, not the clock).
    assert!((w.time() - 2.0 * STEPS as f64 * DT).abs() < 1e-9);
}

#[test]
fn leapfrog_is_time_reversible() {
    check_reversible(IntegratorKind::Leapfrog);
}

#[test]
fn verlet_is_time_reversible() {
    check_reversible(IntegratorKind::Verlet);
}

#[test]
fn velocity_verlet_is_time_reversible() {
    // Velocity Verlet generates the same positions as leapfrog, so it is reversible too.
    check_reversible(IntegratorKind::VelocityVerlet);
}

#[test]
fn forward_euler_is_not_time_reversible() {
    let (euler, moved, _) = round_trip(IntegratorKind::Euler);
    let (leapfrog, _, _) = round_trip(IntegratorKind::Leapfrog);
    // Euler's error is O(dt) of the distance covered, not rounding.
    assert!(
        euler > 1e-6 * moved,
        "euler returned within {euler} m after moving {moved} m"
    );
    assert!(
        euler > 1e4 * leapfrog,
        "euler {euler} vs leapfrog {leapfrog}"
    );
}

#[test]
fn reverse_twice_is_the_identity_on_whole_step_velocities() {
    // Flipping twice must give back the same whole-step velocity for every integrator (a
    // reversal that negated leapfrog's staggered array, instead of the whole-step velocity,
    // would be off by a·dt).
    for kind in IntegratorKind::ALL {
        let mut w = scene(kind);
        w.step_n(100).unwrap();
        let v = w.velocities();
        w.reverse();
        let flipped = w.velocities();
        w.reverse();
        let back = w.velocities();
        // Verlet rebuilds p_old = p − v·dt + a·dt²/2, rounded to the ulp of p: its velocity
        // resolution is ulp(p)/dt.
        let xmax = w.positions().iter().map(|p| p.length()).fold(0.0, f64::max);
        let floor = 4.0 * f64::EPSILON * xmax / DT;
        for i in 0..N {
            let tol = 1e-12 * v[i].length() + floor;
            assert!(
                (flipped[i] + v[i]).length() <= tol,
                "{kind}: flip of particle {i}"
            );
            assert!(
                (back[i] - v[i]).length() <= tol,
                "{kind}: double flip of particle {i}"
            );
        }
    }
}
