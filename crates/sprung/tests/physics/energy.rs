//! Energy over long runs (physics.md §2 facts and §7).
//!
//! The undamped unit oscillator (ω = 1, A = 1, m = 1, E₀ = ½) is run 100,000 steps at
//! ω·dt = 0.1 and `World::energy().total` is sampled every step. Forward Euler gains energy
//! by exactly (1 + ω²dt²) per step and RK4 loses it by exactly |R(iωdt)|² per step (both
//! maps are scaled rotations of (ωx, v)); the symplectic methods keep a bounded,
//! oscillating error that does not drift.

use crate::common::unit_oscillator;
use sprung::{EnergyMonitor, Error, IntegratorKind, World};

const STEPS: usize = 100_000;
const WINDOW: usize = 10_000;
const DT: f64 = 0.1; // ω·dt = 0.1

/// Relative energy errors (E_n − E₀)/E₀ for n = 1..=STEPS.
fn relative_errors(w: &mut World<f64>) -> Vec<f64> {
    let e0 = w.energy().total;
    assert!((e0 - 0.5).abs() < 1e-15, "E0 = {e0}");
    (0..STEPS)
        .map(|_| {
            w.step().expect("stable");
            (w.energy().total - e0) / e0
        })
        .collect()
}

fn max_abs(s: &[f64]) -> f64 {
    s.iter().fold(0.0, |m, e| m.max(e.abs()))
}

/// The symplectic methods: error within `bound` all along, and no drift: the largest
/// |error| over the last 10,000 steps is at most 1.1 times that over the first 10,000.
fn check_bounded(kind: IntegratorKind, bound: f64) {
    let mut w = unit_oscillator::<f64>(kind, DT);
    let e = relative_errors(&mut w);
    let all = max_abs(&e);
    assert!(
        all < bound,
        "{kind}: max relative energy error {all} >= {bound}"
    );
    let first = max_abs(&e[..WINDOW]);
    let last = max_abs(&e[STEPS - WINDOW..]);
    assert!(
        first > 0.0,
        "{kind}: no energy error at all is not plausible at ω·dt = 0.1"
    );
    assert!(
        last <= 1.1 * first,
        "{kind}: energy error drifts: first window {first}, last window {last}"
    );
}

#[test]
fn forward_euler_gains_energy_by_one_plus_omega2_dt2_per_step() {
    // physics.md §2: amplification sqrt(1 + ω²dt²) per step, so E_n = E₀·(1 + ω²dt²)^n.
    let mut w = unit_oscillator::<f64>(IntegratorKind::Euler, DT);
    // Followed to its overflow: the runaway check, which stops it at ×1e3, is off.
    w.set_runaway_check(None).unwrap();
    let e0 = w.energy().total;
    w.step_n(1_000).unwrap();
    let expected = e0 * (1.0 + DT * DT).powi(1_000);
    let got = w.energy().total;
    assert!(
        (got / expected - 1.0).abs() < 1e-9,
        "after 1000 steps: {got} vs closed form {expected}"
    );
    // Over the full 100,000 steps it grows by far more than 10 %. In fact (1 + ω²dt²)^n
    // passes f64::MAX (~1.8e308) at n ≈ 71,300, where |x|² overflows; the run may then stop
    // with Error::Unstable, which is only acceptable once the energy has grown by 300 orders
    // of magnitude according to the closed form.
    let mut stopped_at = None;
    for n in 1_001..=STEPS {
        match w.step() {
            Ok(()) => {}
            Err(Error::Unstable { step, .. }) => {
                stopped_at = Some((n, step));
                break;
            }
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    match stopped_at {
        None => {
            let end = w.energy().total;
            assert!(
                end > 1.1 * e0,
                "forward Euler energy {end} did not grow by 10 % from {e0}"
            );
        }
        Some((n, step)) => {
            assert_eq!(step, n as u64, "Unstable must name the step it happened at");
            let growth_log10 = n as f64 * (1.0 + DT * DT).log10();
            assert!(
                growth_log10 > 300.0,
                "blew up at step {n}, energy grown by only 1e{growth_log10}"
            );
        }
    }
}

#[test]
fn symplectic_euler_energy_stays_within_6_percent_and_does_not_drift() {
    // The error oscillates with amplitude ~ω·dt/2 = 5 %.
    check_bounded(IntegratorKind::SymplecticEuler, 0.06);
}

#[test]
fn leapfrog_energy_stays_within_half_a_percent_and_does_not_drift() {
    check_bounded(IntegratorKind::Leapfrog, 0.005);
}

#[test]
fn velocity_verlet_energy_stays_within_half_a_percent_and_does_not_drift() {
    check_bounded(IntegratorKind::VelocityVerlet, 0.005);
}

#[test]
fn verlet_energy_stays_within_half_a_percent_and_does_not_drift() {
    // Energy from the whole-step velocity (p_now − p_old)/dt + a_now·dt/2 (physics.md §2).
    check_bounded(IntegratorKind::Verlet, 0.005);
}

#[test]
fn rk4_energy_within_one_percent_and_decays_as_its_amplification_factor() {
    let mut w = unit_oscillator::<f64>(IntegratorKind::Rk4, DT);
    let e = relative_errors(&mut w);
    let all = max_abs(&e);
    assert!(all < 0.01, "rk4: max relative energy error {all}");
    // |R(ih)|² = 1 − h⁶/72 + h⁸/576 for R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
    let h: f64 = DT;
    let per_step = 1.0 - h.powi(6) / 72.0 + h.powi(8) / 576.0;
    let expected = per_step.powi(STEPS as i32) - 1.0;
    let got = e[STEPS - 1];
    assert!(
        got < 0.0,
        "rk4 must lose energy on an oscillator, got {got}"
    );
    assert!(
        (got - expected).abs() < 1e-9,
        "rk4 energy change {got} vs closed form {expected}"
    );
}

#[test]
fn symplectic_euler_error_amplitude_is_about_half_omega_dt() {
    // The shadow energy of symplectic Euler, ½(v² + ω²x²) − ½ω²dt·x·v, is conserved; so the
    // true energy oscillates between about E₀(1 ± ω·dt/2).
    let mut w = unit_oscillator::<f64>(IntegratorKind::SymplecticEuler, DT);
    let e = relative_errors(&mut w);
    let amplitude = max_abs(&e[..WINDOW]);
    assert!(
        (amplitude - DT / 2.0).abs() < 0.2 * DT / 2.0,
        "amplitude {amplitude} vs ω·dt/2 = {}",
        DT / 2.0
    );
}

#[test]
fn energy_monitor_flags_forward_euler_and_not_leapfrog() {
    // Forward Euler: flagged, and early (its energy grows 1 % per step here).
    let mut w = unit_oscillator::<f64>(IntegratorKind::Euler, DT);
    let mut monitor = EnergyMonitor::default();
    monitor.observe(&w.energy());
    let mut flagged_at = None;
    for n in 1..=1_000 {
        w.step().unwrap();
        if let Some(g) = monitor.observe(&w.energy()) {
            assert!(g.growth > 0.0 && g.relative > monitor.tolerance, "{g:?}");
            let msg = g.to_string();
            assert!(msg.contains("energy grew"), "message: {msg}");
            flagged_at = Some(n);
            break;
        }
    }
    let n = flagged_at.expect("the monitor must flag forward Euler");
    assert!(n <= 20, "flagged only at step {n}");
    assert!(monitor.growth().is_some());

    // Leapfrog: a bounded error of ~0.25 % never exceeds the default 2 % tolerance.
    let mut w = unit_oscillator::<f64>(IntegratorKind::Leapfrog, DT);
    let mut monitor = EnergyMonitor::default();
    monitor.observe(&w.energy());
    for _ in 0..STEPS {
        w.step().unwrap();
        assert!(
            monitor.observe(&w.energy()).is_none(),
            "leapfrog flagged at t = {}",
            w.time()
        );
    }
    assert!(monitor.growth().is_none());
}

#[test]
fn energy_report_splits_kinetic_and_spring_potential() {
    // At t = 0 all energy is in the spring (½·k·A²); a quarter period later (leapfrog with a
    // small step) it is almost all kinetic.
    let dt = 1e-4;
    let mut w = unit_oscillator::<f64>(IntegratorKind::Leapfrog, dt);
    let r = w.energy();
    assert_eq!(r.kinetic, 0.0);
    assert!((r.potential_term("spring").unwrap() - 0.5).abs() < 1e-15);
    let quarter = (std::f64::consts::FRAC_PI_2 / dt).round() as u64;
    w.step_n(quarter).unwrap();
    let r = w.energy();
    assert!((r.kinetic - 0.5).abs() < 1e-6, "kinetic {}", r.kinetic);
    assert!(r.potential_term("spring").unwrap() < 1e-6);
    assert!((r.total - r.kinetic - r.potential_term("spring").unwrap()).abs() < 1e-15);
    assert_eq!(r.dissipated, 0.0);
    assert_eq!(r.injected, 0.0);
}
