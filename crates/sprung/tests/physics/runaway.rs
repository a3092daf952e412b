//! Failing safely: a run that diverges while its numbers are still finite stops with
//! `Error::Runaway` (energy grown far beyond its start with nothing putting energy in, or a
//! particle far beyond the scene), the up-front stability check (stability.rs), and a
//! blow-up that reaches the contact stage reported as `Error::Unstable`, never a panic.

use crate::common::unit_oscillator;
use sprung::forces::Gravity;
use sprung::stability::{self, StabilityVerdict};
use sprung::{
    Collider, Error, IntegratorKind, Material, ModelBuilder, Particle, RopeDesc, RunawayCheck,
    Shape, SpringParams, World,
};

fn rope(
    start: [f64; 3],
    end: [f64; 3],
    segments: usize,
    particle_mass: f64,
    stretch: SpringParams,
    radius: f64,
) -> RopeDesc {
    RopeDesc {
        name: "rope".into(),
        start,
        end,
        segments,
        particle_mass,
        radius,
        stretch,
        bending: None,
        pin_start: false,
        pin_end: false,
    }
}

fn run_to_error(w: &mut World<f64>, max: u64) -> Error {
    for _ in 0..max {
        if let Err(e) = w.step() {
            return e;
        }
    }
    panic!("no error after {max} steps");
}

#[test]
fn forward_euler_runs_away_at_the_first_check_past_a_thousandfold_growth() {
    // E_n = E₀·(1 + h²)^n (physics.md §2). E₀ = ½ J, the scale is max(½ J, 1 J/kg · 1 kg) =
    // 1 J, so the check trips at the first multiple of 64 steps with E_n − E₀ > 1e3 J.
    let h = 0.1;
    let mut w = unit_oscillator::<f64>(IntegratorKind::Euler, h);
    let check = RunawayCheck::default();
    let e0 = w.energy().total;
    assert!((e0 - 0.5).abs() < 1e-12);
    let mut n = 0u64;
    while e0 * ((1.0 + h * h).powf(n as f64) - 1.0) <= check.energy_factor * 1.0 {
        n += check.interval;
    }
    let err = run_to_error(&mut w, 100_000);
    let Error::Runaway {
        step,
        particle,
        ref cause,
        ..
    } = err
    else {
        panic!("expected Error::Runaway, got {err:?}");
    };
    assert_eq!(step, n, "{err}");
    assert_eq!(particle, 1, "the bob, the only particle that moves");
    let text = err.to_string();
    for part in [
        &format!("step {n}"),
        "particle 1",
        "energy grew from 5.000e-1 J",
        "with nothing putting energy in",
        "forward Euler gains energy every step",
        "ω·dt = 0.100",
    ] {
        assert!(text.contains(part), "{part:?} missing from: {text}");
    }
    // The energy it names is the closed form's.
    let grown = e0 * (1.0 + h * h).powf(n as f64);
    assert!(cause.contains(&format!("to {grown:.3e} J")), "{cause}");
}

#[test]
fn a_symplectic_blow_up_names_the_stiffest_spring_and_a_stable_dt() {
    // ω·dt = 2.1: |x| grows by 1.877 per step, far past 1e3 in energy by step 64, and still
    // finite there (the overflow comes near step 548).
    let mut w = unit_oscillator::<f64>(IntegratorKind::SymplecticEuler, 2.1);
    let err = run_to_error(&mut w, 10_000);
    assert!(matches!(err, Error::Runaway { step: 64, .. }), "{err:?}");
    let text = err.to_string();
    for part in [
        "too large for the stiffest spring",
        "ω·dt = 2.100",
        "spring 0 (particles 0–1",
        "dt <= 1.500e0 s",
        "2 substeps",
    ] {
        assert!(text.contains(part), "{part:?} missing from: {text}");
    }
}

#[test]
fn a_particle_flying_a_million_scene_sizes_away_is_a_runaway() {
    // No force, no spring: particle 1 flies at 1e5 m/s from a scene 2 m across, centred at
    // the origin. Energy is conserved exactly, so only the distance can trip. The limit is
    // 1e6 · 2 m: after step 1 it is 1e5 m away, after step 64 it is 6.4e6 m away, and the
    // checks are at step 1 and every 64 steps.
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([-1.0, 0.0, 0.0], 1.0));
    b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0).with_velocity([0.0, 1e5, 0.0]));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1.0).unwrap();
    let err = run_to_error(&mut w, 1_000);
    let Error::Runaway { step, particle, .. } = err.clone() else {
        panic!("expected Error::Runaway, got {err:?}");
    };
    assert_eq!((step, particle), (64, 1), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("6.400e6 m from the scene's centre")
            && text.contains("1e6 times the scene's size (2.000e0 m)"),
        "{text}"
    );
    // Off, the same run goes on.
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([-1.0, 0.0, 0.0], 1.0));
    b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0).with_velocity([0.0, 1e5, 0.0]));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1.0).unwrap();
    w.set_runaway_check(None).unwrap();
    w.step_n(1_000).expect("no check, no error");
}

#[test]
fn a_stable_damped_rope_under_gravity_never_trips() {
    // Potential energy turns into kinetic energy (the rope falls from horizontal): the
    // total stays put, so 20,000 steps run with the check on.
    let mut b = ModelBuilder::new();
    let mut d = rope(
        [0.0, 2.0, 0.0],
        [1.5, 2.0, 0.0],
        30,
        0.01,
        SpringParams::new(400.0, 0.2),
        0.0,
    );
    d.pin_start = true;
    b.rope(&d).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.step_n(20_000).expect("a stable rope is no runaway");
}

#[test]
fn the_stability_check_finds_the_stiffest_spring_in_closed_form() {
    // ω = sqrt(k·(w_a + w_b)): 100 N/m between 1 kg and 3 kg → sqrt(100·4/3); 400 N/m from a
    // pinned particle to 1 kg → 20 rad/s, the largest.
    let mut b = ModelBuilder::new();
    let p0 = b.add_particle(Particle::at([0.0; 3], 1.0));
    let p1 = b.add_particle(Particle::at([1.0, 0.0, 0.0], 3.0));
    let p2 = b.add_particle(Particle::at([2.0, 0.0, 0.0], 5.0).pinned());
    let p3 = b.add_particle(Particle::at([3.0, 0.0, 0.0], 1.0));
    b.add_spring(p0, p1, SpringParams::new(100.0, 0.0), None);
    b.add_spring(p2, p3, SpringParams::new(400.0, 0.0), None);
    let (model, _) = b.finalize::<f64>().unwrap();
    let dt = 0.09;
    let r = stability::check(&model, IntegratorKind::Leapfrog, dt).unwrap();
    assert_eq!((r.spring, r.a, r.b), (1, 2, 3));
    assert!((r.omega - 20.0).abs() < 1e-12, "{}", r.omega);
    assert!((r.omega_dt - 1.8).abs() < 1e-12);
    assert_eq!(r.verdict(), StabilityVerdict::Marginal);
    assert!((r.stable_dt() - 0.075).abs() < 1e-15);
    assert_eq!(r.substeps(), 2, "ceil(1.8 / 1.5)");
    let r = stability::check(&model, IntegratorKind::Rk4, 0.05).unwrap();
    assert_eq!(r.verdict(), StabilityVerdict::Stable, "ω·dt = 1");
    let r = stability::check(&model, IntegratorKind::Euler, 0.1).unwrap();
    assert_eq!(r.verdict(), StabilityVerdict::Unstable, "ω·dt = 2");
    assert!(r.to_string().contains("largest ω·dt = 2.000"), "{r}");
    // A spring between two pinned particles cannot vibrate; no spring, no limit.
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0; 3], 1.0).pinned());
    let c = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0).pinned());
    b.add_spring(a, c, SpringParams::new(1e9, 0.0), None);
    let (model, _) = b.finalize::<f64>().unwrap();
    assert!(stability::stiffest_spring(&model, 1.0).is_none());
    for kind in IntegratorKind::ALL {
        let stiff = matches!(kind, IntegratorKind::ImplicitEuler | IntegratorKind::Xpbd);
        assert_eq!(stability::is_explicit(kind), !stiff, "{kind}");
    }
}

#[test]
fn the_stability_check_names_the_body() {
    let mut b = ModelBuilder::new();
    b.rope(&rope(
        [0.0; 3],
        [1.0, 0.0, 0.0],
        10,
        0.01,
        SpringParams::new(1e9, 0.0),
        0.0,
    ))
    .unwrap();
    let (model, _) = b.finalize::<f64>().unwrap();
    let r = stability::check(&model, IntegratorKind::SymplecticEuler, 0.01).unwrap();
    // ω = sqrt(1e9 · 200) (two free 10 g ends) ≈ 4.47e5 rad/s: ω·dt ≈ 4472.
    assert!((r.omega - (1e9_f64 * 200.0).sqrt()).abs() < 1e-6 * r.omega);
    assert_eq!(r.verdict(), StabilityVerdict::Unstable);
    assert!(r.body.is_some(), "{r}");
    assert!(
        r.spring_name()
            .contains(&format!("body '{}'", r.body.as_ref().unwrap())),
        "{r}"
    );
    assert_eq!(r.substeps(), (r.omega_dt / 1.5).ceil() as u64);
}

#[test]
fn a_blow_up_on_a_collider_is_unstable_not_a_panic() {
    // A stiff rope resting on the ground at ω·dt far beyond 2 (the runaway check off): the
    // numbers overflow while particles are in contact; the contact stage used to panic in
    // `f64::clamp` on a NaN bound. It must end as Error::Unstable.
    for kind in [IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler] {
        let mut b = ModelBuilder::new();
        b.rope(&rope(
            [0.0, 0.01, 0.0],
            [1.0, 0.02, 0.0],
            20,
            0.005,
            SpringParams::new(600.0, 0.15),
            0.02,
        ))
        .unwrap();
        let (model, state) = b.finalize::<f64>().unwrap();
        let mut w = World::new(model, state, kind, 0.05).unwrap();
        w.add_force(Box::new(Gravity::earth()));
        w.add_collider(
            Collider::new("ground", Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).unwrap())
                .with_material(Material::new(0.4, 0.6)),
        )
        .unwrap();
        w.set_runaway_check(None).unwrap();
        let err = run_to_error(&mut w, 100_000);
        assert!(
            matches!(err, Error::Unstable { .. }),
            "{kind}: expected Error::Unstable, got {err:?}"
        );
    }
}
