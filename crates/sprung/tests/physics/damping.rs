//! Velocity damping and drag (physics.md §3: "per step v ← v·(1 − drag)^dt (exact: loses the
//! fraction `drag` of speed per second of simulated time), or the linear form
//! v ← v·(1 − dt·drag)"; "Drag as a force: f = −b·v (linear) or f = −c·|v|·v"), and the
//! energy they remove, reported as `EnergyReport::dissipated` (§7).

use crate::common;
use crate::common::{oscillator, v3};
use sprung::forces::Drag;
use sprung::{IntegratorKind, ModelBuilder, Particle, VelocityDamping, World};

const V0: [f64; 3] = [0.8, -0.6, 0.3];

/// A free 1.5 kg particle (no forces) moving at V0, started so that its positions stay
/// near the origin (which keeps verlet's position differences precise).
fn free_particle(kind: IntegratorKind, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at(V0.map(|c| -0.35 * c), 1.5).with_velocity(V0));
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

fn speed(w: &mut World<f64>) -> f64 {
    w.velocities()[0].length()
}

#[test]
fn exact_damping_removes_the_fraction_drag_of_speed_per_second_at_any_dt() {
    let drag = 0.4;
    let s0 = v3::<f64>(V0).length();
    for kind in IntegratorKind::ALL {
        for (dt, n) in [(0.1, 10), (0.01, 100), (0.001, 1_000)] {
            let mut w = free_particle(kind, dt);
            w.set_damping(VelocityDamping::Exact(drag)).unwrap();
            w.step_n(n).unwrap();
            assert!((w.time() - 1.0).abs() < 1e-12);
            let s = speed(&mut w);
            let rel = (s / (s0 * (1.0 - drag)) - 1.0).abs();
            assert!(
                rel < 1e-12,
                "{kind}, dt {dt}: speed {s}, expected {}: rel {rel}",
                s0 * 0.6
            );
            // Only the speed changes, not the direction.
            let dir = w.velocities()[0] / s;
            assert!(
                (dir - v3::<f64>(V0) / s0).length() < 1e-12,
                "{kind}, dt {dt}"
            );
        }
    }
}

#[test]
fn linear_damping_gives_one_minus_dt_drag_to_the_power_one_over_dt() {
    let drag = 0.4;
    let s0 = v3::<f64>(V0).length();
    for kind in IntegratorKind::ALL {
        for (dt, n) in [(0.1, 10), (0.01, 100), (0.001, 1_000)] {
            let mut w = free_particle(kind, dt);
            w.set_damping(VelocityDamping::Linear(drag)).unwrap();
            w.step_n(n).unwrap();
            let expected = s0 * (1.0 - dt * drag).powi(n as i32);
            let s = speed(&mut w);
            assert!(
                (s / expected - 1.0).abs() < 1e-12,
                "{kind}, dt {dt}: {s} vs {expected}"
            );
        }
    }
    // Unlike the exact model, the linear one depends on dt: (1 − 0.04)^10 ≠ (1 − 0.0004)^1000.
    assert!((0.96f64.powi(10) - 0.9996f64.powi(1_000)).abs() > 1e-3);
}

#[test]
fn energy_removed_by_velocity_damping_is_reported_as_dissipated() {
    // Free particle: all the kinetic energy lost is dissipated, exactly.
    for kind in IntegratorKind::ALL {
        let mut w = free_particle(kind, 0.01);
        w.set_damping(VelocityDamping::Exact(0.5)).unwrap();
        let e0 = w.energy().total;
        w.step_n(200).unwrap();
        let e = w.energy();
        // Speed ×(1 − 0.5)² over 2 s, so KE ×(1 − 0.5)⁴.
        assert!((e.total - 0.0625 * e0).abs() < 1e-12 * e0, "{kind}: {e:?}");
        assert!(
            (e.total + e.dissipated - e0).abs() < 1e-12 * e0,
            "{kind}: {e:?}"
        );
    }
    // Oscillator (ω = 2, m = 1.3): the balance holds to the step's accuracy.
    for kind in IntegratorKind::ALL {
        let (lost, balance) = damped_oscillator_balance(kind, 1e-3);
        assert!(
            lost > 0.5,
            "{kind}: 3 s of damping removed only {lost} of the energy"
        );
        // Forward Euler also gains ω²dt² of the energy per step (≈ ω²·dt·∫E dt ≈ 0.8 % of
        // E₀ here). The methods that damp a velocity other than the final whole-step one
        // (symplectic Euler damps v_n before the kick, leapfrog and verlet the half-step
        // velocity) are accounted from the whole-step velocity after the step: O(dt).
        let tol = match kind {
            IntegratorKind::Euler => 1.2e-2,
            IntegratorKind::SymplecticEuler
            | IntegratorKind::Leapfrog
            | IntegratorKind::Verlet
            | IntegratorKind::Boris
            | IntegratorKind::ReversibleLeapfrog => 1e-3,
            IntegratorKind::VelocityVerlet => 1e-5,
            // Implicit Euler's own loss is measured per step: its balance is exact.
            IntegratorKind::Rk4 | IntegratorKind::ImplicitEuler | IntegratorKind::Xpbd => 1e-10,
        };
        assert!(
            balance.abs() < tol,
            "{kind}: (total + dissipated − E₀)/E₀ = {balance}"
        );
    }
}

/// (fraction of E₀ lost, (total + dissipated − E₀)/E₀) after 3 s of exact damping 0.3 on
/// the oscillator ω = 2 rad/s, A = 0.5 m, m = 1.3 kg.
fn damped_oscillator_balance(kind: IntegratorKind, dt: f64) -> (f64, f64) {
    let mut w = oscillator::<f64>(kind, 2.0, 0.5, 1.3, dt);
    w.set_damping(VelocityDamping::Exact(0.3)).unwrap();
    let e0 = w.energy().total;
    w.step_n((3.0 / dt).round() as u64).unwrap();
    let e = w.energy();
    (1.0 - e.total / e0, (e.total + e.dissipated - e0) / e0)
}

#[test]
fn velocity_damping_energy_balance_converges_as_dt_goes_to_zero() {
    // The balance error is a discretisation error: halving dt halves it (first order) for
    // the methods above, and quarters it for velocity Verlet.
    for kind in IntegratorKind::ALL {
        if kind == IntegratorKind::Rk4
            || kind == IntegratorKind::ImplicitEuler
            || kind == IntegratorKind::Xpbd
        {
            // (xpbd books what its step lost)
            continue; // exact to rounding already
        }
        let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
            .into_iter()
            .map(|dt| damped_oscillator_balance(kind, dt).1.abs())
            .collect();
        let order = if kind == IntegratorKind::VelocityVerlet {
            2.0
        } else {
            1.0
        };
        common::assert_order(kind.name(), &errors, order, 0.3);
    }
}

#[test]
fn damping_an_oscillator_decays_its_energy_as_one_minus_drag_squared_per_second() {
    // Light damping of a fast oscillator: the speed factor (1 − drag) per second acts on the
    // amplitude at the rate −ln(1 − drag)/2 (half of it, as only the kinetic half is damped),
    // so the period-averaged energy goes as (1 − drag)^t.
    let (omega, drag) = (20.0, 0.2);
    for kind in [
        IntegratorKind::Leapfrog,
        IntegratorKind::Verlet,
        IntegratorKind::Rk4,
    ] {
        let mut w = oscillator::<f64>(kind, omega, 0.5, 1.0, 1e-4);
        w.set_damping(VelocityDamping::Exact(drag)).unwrap();
        let e0 = w.energy().total;
        w.step_n(20_000).unwrap(); // 2 s
        let e = w.energy().total;
        let expected = e0 * (1.0 - drag).powf(2.0);
        assert!(
            (e / expected - 1.0).abs() < 0.02,
            "{kind}: E = {e}, expected ≈ {expected}"
        );
    }
}

#[test]
fn linear_drag_force_matches_exponential_decay_and_is_accounted() {
    // m·v' = −b·v: v(t) = v₀·e^(−b t/m). The power b|v|² is integrated into `dissipated`.
    let (b, m) = (0.9, 1.5);
    let mut w = free_particle(IntegratorKind::Rk4, 0.01);
    w.add_force(Box::new(Drag::new(b, 0.0)));
    let e0 = w.energy().total;
    w.step_n(200).unwrap();
    let t = w.time();
    let v = w.velocities()[0];
    let exact = v3::<f64>(V0) * (-b * t / m).exp();
    assert!((v - exact).length() < 1e-10, "{v:?} vs {exact:?}");
    // The trapezoid rule on P ∝ e^(−2bt/m) errs by dt²/12·(2b/m)²·E_dissipated ≈ 1.1e-5·E₀.
    let e = w.energy();
    assert!(
        (e.total + e.dissipated - e0).abs() < 3e-5 * e0,
        "{e:?} vs {e0}"
    );
    assert!(e.injected == 0.0);
}

#[test]
fn quadratic_drag_force_matches_its_closed_form() {
    // m·v' = −c·|v|·v along a fixed direction: |v|(t) = |v₀| / (1 + c·|v₀|·t/m).
    let (c, m) = (0.7, 1.5);
    let s0 = v3::<f64>(V0).length();
    for kind in [IntegratorKind::Rk4, IntegratorKind::VelocityVerlet] {
        let mut w = free_particle(kind, 1e-3);
        w.add_force(Box::new(Drag::new(0.0, c)));
        let e0 = w.energy().total;
        w.step_n(2_000).unwrap();
        let exact = s0 / (1.0 + c * s0 * w.time() / m);
        let s = speed(&mut w);
        let tol = if kind == IntegratorKind::Rk4 {
            1e-10
        } else {
            1e-5
        };
        assert!(
            (s - exact).abs() < tol,
            "{kind}: |v| = {s}, closed form {exact}"
        );
        let e = w.energy();
        assert!(
            (e.total + e.dissipated - e0).abs() < 1e-4 * e0,
            "{kind}: {e:?}"
        );
    }
}

#[test]
fn drag_energy_accounting_is_second_order_in_dt() {
    // The dissipated energy is a trapezoid rule on the dissipated power: halving dt divides
    // the error of total + dissipated − E₀ by about 4 (RK4 makes the state itself exact).
    let balance_error = |dt: f64| {
        let mut w = oscillator::<f64>(IntegratorKind::Rk4, 3.0, 0.5, 1.0, dt);
        w.add_force(Box::new(Drag::new(0.8, 0.0)));
        let e0 = w.energy().total;
        w.step_n((2.0 / dt).round() as u64).unwrap();
        let e = w.energy();
        (e.total + e.dissipated - e0).abs() / e0
    };
    let errors: Vec<f64> = [0.01, 0.005, 0.0025]
        .into_iter()
        .map(balance_error)
        .collect();
    common::assert_order("drag accounting", &errors, 2.0, 0.3);
}

#[test]
fn spring_damping_energy_shows_up_in_dissipated() {
    // The oscillator with spring damping k_D between anchor and bob, for every integrator.
    for kind in IntegratorKind::ALL {
        let mut b = ModelBuilder::new();
        b.add_particle(Particle::at([0.0; 3], 1.0).pinned());
        b.add_particle(Particle::at([1.3, 0.0, 0.0], 1.0));
        b.add_spring(0, 1, sprung::SpringParams::new(25.0, 0.5), Some(1.0));
        let (model, state) = b.finalize::<f64>().unwrap();
        let mut w = World::new(model, state, kind, 1e-3).unwrap();
        let e0 = w.energy().total;
        w.step_n(4_000).unwrap();
        let e = w.energy();
        assert!(
            e.dissipated > 0.5 * e0,
            "{kind}: dissipated only {}",
            e.dissipated
        );
        let tol = if kind == IntegratorKind::Euler {
            5e-2
        } else {
            5e-3
        };
        assert!(
            (e.total + e.dissipated - e0).abs() < tol * e0,
            "{kind}: {e:?} vs {e0}"
        );
    }
}
