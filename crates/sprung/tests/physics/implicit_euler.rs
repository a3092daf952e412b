//! Implicit Euler (integrators/implicit_euler.rs): stable for stiff springs where the explicit
//! methods blow up, first order, at rest at the static closed form, deterministic across
//! thread counts, with the solver's iterations and residual reported and the energy it
//! removes counted as dissipated.

use crate::common::{assert_order, cloth, oscillator, oscillator_error, run_to};
use sprung::forces::Gravity;
use sprung::integrators::SolverSettings;
use sprung::parallel::PARALLEL_THRESHOLD;
use sprung::{Error, IntegratorKind, ModelBuilder, Particle, Real, SpringParams, Vector3, World};

const IE: IntegratorKind = IntegratorKind::ImplicitEuler;

#[test]
fn a_spring_at_omega_dt_50_stays_bounded_and_loses_energy_at_the_closed_form_rate() {
    // ω = 50 rad/s, dt = 1 s. On x'' = −ω²x (zero rest length: the Jacobian is exactly k·I,
    // so the one Newton step is the exact backward Euler step) each step multiplies
    // ω²x² + v² by 1/(1 + ω²dt²) exactly.
    let (omega, dt) = (50.0, 1.0);
    let mut w = oscillator::<f64>(IE, omega, 1.0, 1.0, dt);
    let e0 = w.energy().total;
    let factor = 1.0 / (1.0 + omega * omega * dt * dt);
    let mut expected = e0;
    for step in 1..=5 {
        w.step().unwrap();
        expected *= factor;
        let e = w.energy();
        assert!(
            (e.total - expected).abs() <= 1e-9 * expected,
            "step {step}: energy {} against (1 + ω²dt²)^-n·E₀ = {expected}",
            e.total
        );
        // The balance holds: what the step lost is counted as dissipated.
        let balance = e.total + e.dissipated - e.injected - e0;
        assert!(
            balance.abs() <= 1e-12 * e0,
            "step {step}: balance {balance}"
        );
        assert!(w.positions()[1].length() <= 1.0);
    }
    assert!((w.numerical_dissipated() - (e0 - expected)).abs() <= 1e-9 * e0);

    // Symplectic Euler on the same spring and dt blows up: either the world stops with an
    // instability error or the energy grows by orders of magnitude.
    let mut s = oscillator::<f64>(IntegratorKind::SymplecticEuler, omega, 1.0, 1.0, dt);
    let blew_up = match s.step_n(200) {
        Err(Error::Unstable { .. } | Error::Runaway { .. }) => true,
        Err(e) => panic!("unexpected error {e}"),
        Ok(()) => s.energy().total > 1e10 * e0,
    };
    assert!(blew_up, "symplectic Euler stayed bounded at ω·dt = 50");
}

#[test]
fn implicit_euler_is_first_order_on_the_oscillator() {
    // Phase-space error at t = 2 s against A·cos(ωt), at dt, dt/2, dt/4.
    for (omega, amplitude, mass) in [(1.0, 1.0, 1.0), (3.0, 0.4, 2.5)] {
        let errors: Vec<f64> = [0.01, 0.005, 0.0025]
            .into_iter()
            .map(|dt| {
                let dt = dt / omega;
                let mut w = oscillator::<f64>(IE, omega, amplitude, mass, dt);
                run_to(&mut w, 2.0 / omega);
                oscillator_error(&mut w, omega, amplitude)
            })
            .collect();
        assert!(errors[2] > 1e-8, "errors {errors:?} too small to measure");
        assert_order("implicit_euler", &errors, 1.0, 0.3);
    }
}

/// A vertical chain of `n` particles of mass `m` hanging from a pinned anchor at the origin,
/// springs of stiffness `k`, rest length `rest`, built at rest length (so it starts moving).
fn hanging_chain(n: usize, m: f64, k: f64, rest: f64, kind: IntegratorKind, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.0, 0.0, 0.0], m).pinned());
    for i in 1..=n {
        // A small sideways offset so that the motion is not along one line.
        let x = 0.01 * (i as f64).sin();
        b.add_particle(Particle::at([x, -rest * i as f64, 0.0], m));
        b.add_spring(i - 1, i, SpringParams::new(k, 0.0), Some(rest));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, dt).unwrap();
    w.add_force(Box::new(Gravity::new([0.0, -9.81, 0.0])));
    w
}

#[test]
fn a_hanging_spring_and_chain_come_to_rest_at_the_static_closed_form_at_a_large_dt() {
    let (m, k, rest, g) = (0.1, 1000.0, 0.1, 9.81);
    // ω = sqrt(k/m) = 100 rad/s: ω·dt = 5 (a single spring), up to ≈ 10 (the chain's
    // fastest mode), well past the explicit limit of 2.
    let dt = 0.05;
    for n in [1, 5] {
        let mut w = hanging_chain(n, m, k, rest, IE, dt);
        w.step_n(2_000).unwrap();
        // Spring j (from the top, 0-based) carries the n − j particles below it: extension
        // (n − j)·m·g/k. The static chain is vertical.
        let x = w.positions().to_vec();
        let mut y = 0.0;
        for (i, xi) in x.iter().enumerate().skip(1).take(n) {
            let stretch = (n - (i - 1)) as f64 * m * g / k;
            y -= rest + stretch;
            let p = xi.to_array();
            assert!(
                (p[1] - y).abs() <= 1e-6 * stretch && p[0].abs() <= 1e-6 * stretch,
                "n = {n}, particle {i}: at {p:?}, static closed form y = {y}"
            );
        }
        let v = w.velocities();
        assert!(v.iter().all(|v| v.length() < 1e-6), "not at rest: {v:?}");
        // And it was stiff: symplectic Euler at this dt blows up on the same chain.
        let mut s = hanging_chain(n, m, k, rest, IntegratorKind::SymplecticEuler, dt);
        let blew_up = match s.step_n(2_000) {
            Err(Error::Unstable { .. } | Error::Runaway { .. }) => true,
            Err(e) => panic!("unexpected error {e}"),
            Ok(()) => s.positions().iter().any(|p| p.length() > 1e3),
        };
        assert!(
            blew_up,
            "n = {n}: symplectic Euler stayed bounded at ω·dt = 5"
        );
    }
}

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

#[test]
fn one_and_two_threads_give_the_same_bits() {
    // 130 × 130 = 16,900 particles, above the parallel threshold: the spring blocks, the
    // gathers and the dot products run in parallel tasks.
    fn run<R: Real>() -> (Vec<u64>, u32, u64) {
        let side = 130;
        let mut w = cloth::<R>(side, side, vec![(0, 0), (side - 1, 0)], IE, 1.0 / 60.0);
        assert!(w.model().particle_count() > PARALLEL_THRESHOLD);
        w.step_n(2).unwrap();
        let r = w.solver_report().unwrap();
        let e = w.energy();
        (bits(&mut w), r.iterations, e.dissipated.to_bits())
    }
    let one = in_pool(1, run::<f64>);
    let two = in_pool(2, run::<f64>);
    assert!(one.1 > 1, "the solve took {} iterations", one.1);
    assert!(one == two, "f64: 1 and 2 threads differ");
    let one = in_pool(1, run::<f32>);
    let two = in_pool(2, run::<f32>);
    assert!(one == two, "f32: 1 and 2 threads differ");
}

#[test]
fn the_solver_reports_its_iterations_and_a_residual_below_the_tolerance() {
    // A 20 × 20 cloth pinned at two corners, at 60 Hz.
    let mut w = cloth::<f64>(20, 20, vec![(0, 0), (19, 0)], IE, 1.0 / 60.0);
    assert_eq!(w.solver_settings(), SolverSettings::default());
    // At the first step the flat cloth is at rest length, where a spring has no transverse
    // stiffness: the vertical system is M alone, solved in one iteration. Once it bends
    // the springs couple the particles.
    w.step().unwrap();
    assert_eq!(w.solver_report().unwrap().iterations, 1);
    w.step_n(5).unwrap();
    for _ in 0..10 {
        w.step().unwrap();
        let r = w.solver_report().unwrap();
        assert!(r.converged, "{r:?}");
        assert!(r.residual <= 1e-6 && r.residual > 0.0, "{r:?}");
        assert!(r.iterations > 1 && r.iterations <= 200, "{r:?}");
    }
    let loose = w.solver_report().unwrap();
    // A tighter tolerance takes more iterations and reaches it.
    let tight = SolverSettings {
        tolerance: 1e-12,
        max_iterations: 1000,
    };
    w.set_solver_settings(tight).unwrap();
    w.step().unwrap();
    let r = w.solver_report().unwrap();
    assert!(r.converged && r.residual <= 1e-12, "{r:?}");
    assert!(r.iterations > loose.iterations, "{r:?} against {loose:?}");
    // A cap of one iteration stops there, unconverged, and says so.
    w.set_solver_settings(SolverSettings {
        tolerance: 1e-6,
        max_iterations: 1,
    })
    .unwrap();
    w.step().unwrap();
    let r = w.solver_report().unwrap();
    assert!(
        r.iterations == 1 && !r.converged && r.residual > 1e-6,
        "{r:?}"
    );
    // The settings are kept across a change of integrator.
    w.set_integrator(IntegratorKind::Leapfrog);
    assert_eq!(w.solver_report(), None);
    w.set_integrator(IE);
    w.step().unwrap();
    assert_eq!(w.solver_report().unwrap().iterations, 1);
}

#[test]
fn bad_solver_settings_are_rejected_with_what_is_allowed() {
    let mut w = cloth::<f64>(4, 4, vec![], IE, 1.0 / 60.0);
    let bad = |tolerance, max_iterations| SolverSettings {
        tolerance,
        max_iterations,
    };
    for tol in [0.0, -1.0, 1.0, f64::NAN] {
        let e = w.set_solver_settings(bad(tol, 10)).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("solver tolerance: must be a relative residual in (0, 1), got {tol}")
        );
    }
    let e = w.set_solver_settings(bad(1e-6, 0)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "solver max_iterations: must be at least 1, got 0"
    );
    assert_eq!(w.solver_settings(), SolverSettings::default());
}

#[test]
fn the_energy_balance_holds_on_a_falling_damped_cloth() {
    // Spring damping (counted by the dissipation power) and implicit Euler's own loss
    // (measured) together: total + dissipated − injected stays E₀.
    let mut w = cloth::<f64>(16, 16, vec![(0, 0), (15, 0)], IE, 1.0 / 60.0);
    let e0 = w.energy().total;
    w.step_n(120).unwrap();
    let e = w.energy();
    let scale = e0.abs().max(e.dissipated);
    assert!(e.dissipated > 0.0 && w.numerical_dissipated() > 0.0);
    let balance = e.total + e.dissipated - e.injected - e0;
    assert!(
        balance.abs() <= 1e-9 * scale,
        "balance {balance} of {scale}"
    );
    // The cloth fell (the test is not vacuous).
    let low = w.positions().iter().map(|p| p.y).fold(0.0, f64::min);
    assert!(low < -0.1, "lowest y {low}");
}

#[test]
fn implicit_euler_is_listed_by_name() {
    assert_eq!(IntegratorKind::from_name("implicit_euler").unwrap(), IE);
    assert_eq!(IE.order(), 1);
    assert!(!IE.is_symplectic());
    assert!(IntegratorKind::names().contains(&"implicit_euler"));
}
