//! The fixed-step loop (physics.md §1: "A game-loop helper takes variable frame times,
//! accumulates them and runs whole fixed steps (sub-stepping), so the physics never sees a
//! variable dt"), its cap per frame, dropped time, and drawing between the last two states.

use crate::common::{oscillator, v3};
use sprung::{FixedStepLoop, IntegratorKind, ModelBuilder, Particle, World};

const DT: f64 = 1.0 / 60.0;

#[test]
fn runs_the_right_number_of_steps_caps_them_and_reports_dropped_time() {
    let mut lp = FixedStepLoop::new(DT, 5).unwrap();
    // (frame time, steps, dropped, alpha)
    let frames = [
        (1.0 / 30.0, 2, 0.0, 0.0),  // two whole steps
        (1.0 / 120.0, 0, 0.0, 0.5), // half a step pending
        (1.0 / 120.0, 1, 0.0, 0.0), // the two halves make one step
        (0.5, 5, 25.0 / 60.0, 0.0), // 30 steps due, capped at 5: 25 steps' time dropped
        (0.025, 1, 0.0, 0.5),       // 1.5 steps
        (0.0, 0, 0.0, 0.5),         // nothing new
        (1.0 / 120.0, 1, 0.0, 0.0),
    ];
    let mut fed = 0.0;
    let (mut stepped, mut dropped_total) = (0u32, 0.0);
    for (k, &(frame, steps, dropped, alpha)) in frames.iter().enumerate() {
        let f = lp.advance(frame);
        fed += frame;
        stepped += f.steps;
        dropped_total += f.dropped;
        assert_eq!(f.steps, steps, "frame {k} ({frame} s)");
        assert!(
            (f.dropped - dropped).abs() < 1e-12,
            "frame {k}: dropped {}",
            f.dropped
        );
        assert!(
            (0.0..1.0).contains(&f.alpha),
            "frame {k}: alpha {} not in [0, 1)",
            f.alpha
        );
        assert!(
            (f.alpha - alpha).abs() < 1e-9,
            "frame {k}: alpha {} vs {alpha}",
            f.alpha
        );
        // alpha is the leftover time in units of dt.
        assert!((f.alpha - lp.pending() / DT).abs() < 1e-12, "frame {k}");
        // Time is conserved: fed = stepped + dropped + pending.
        let books = f64::from(stepped) * DT + dropped_total + lp.pending();
        assert!((books - fed).abs() < 1e-12, "frame {k}: {books} vs {fed}");
    }
}

#[test]
fn many_irregular_frames_keep_the_simulation_on_real_time() {
    // 10,000 frames between 5 and 25 ms (never over the cap): the simulated time stays
    // within one step of the real time, and alpha always matches the leftover.
    let mut lp = FixedStepLoop::new(DT, 8).unwrap();
    let (mut real, mut steps) = (0.0, 0u64);
    for k in 0..10_000 {
        let frame = 0.005 + 0.02 * (0.5 + 0.5 * (k as f64 * 1.37).sin());
        real += frame;
        let f = lp.advance(frame);
        assert_eq!(f.dropped, 0.0);
        steps += u64::from(f.steps);
        let sim = steps as f64 * DT;
        assert!(
            sim <= real + 1e-9 && real - sim < DT,
            "frame {k}: sim {sim}, real {real}"
        );
        assert!(((real - sim) / DT - f.alpha).abs() < 1e-6, "frame {k}");
    }
}

#[test]
fn a_frame_that_is_a_whole_number_of_steps_despite_rounding_gives_that_number() {
    // Three frames of dt/3 are one step, and 60 frames of 1/60 s are 60 steps.
    let mut lp = FixedStepLoop::new(DT, 4).unwrap();
    let total: u32 = (0..3).map(|_| lp.advance(DT / 3.0).steps).sum();
    assert_eq!(total, 1);
    let mut lp = FixedStepLoop::new(0.1, 4).unwrap();
    let total: u32 = (0..30).map(|_| lp.advance(0.1).steps).sum();
    assert_eq!(total, 30);
}

/// A particle moving at constant velocity (no forces).
fn drifting(dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.0; 3], 1.0).with_velocity([1.2, -0.4, 0.3]));
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, IntegratorKind::Leapfrog, dt).unwrap()
}

#[test]
fn advance_frame_draws_between_the_last_two_states() {
    // A drifting particle: the drawn position at alpha is the exact position at the time
    // t_now − dt + alpha·dt (drawing lags one step, never extrapolates).
    let mut w = drifting(DT);
    let mut lp = FixedStepLoop::new(DT, 5).unwrap();
    let v = v3::<f64>([1.2, -0.4, 0.3]);
    let mut out = Vec::new();
    for &frame in &[0.02, 0.011, 0.005, 0.04, 0.5, 0.013] {
        let f = w.advance_frame(&mut lp, frame).unwrap();
        w.interpolated_positions(f.alpha, &mut out);
        let t_draw = w.time() - DT + f.alpha * DT;
        let expected = v * t_draw;
        assert!(
            (out[0] - expected).length() < 1e-12,
            "frame {frame}: {:?} vs {expected:?}",
            out[0]
        );
    }
}

#[test]
fn interpolated_positions_lie_between_the_last_two_states_of_an_oscillator() {
    // A twin world stepped one step at a time gives the last two states independently.
    let mut w = oscillator::<f64>(IntegratorKind::VelocityVerlet, 4.0, 0.3, 1.0, DT);
    let mut twin = oscillator::<f64>(IntegratorKind::VelocityVerlet, 4.0, 0.3, 1.0, DT);
    let mut lp = FixedStepLoop::new(DT, 5).unwrap();
    let mut out = Vec::new();
    let mut prev = twin.positions()[1];
    for k in 0..200 {
        let frame = 0.004 + 0.03 * (0.5 + 0.5 * (k as f64 * 0.77).cos());
        let f = w.advance_frame(&mut lp, frame).unwrap();
        for _ in 0..f.steps {
            prev = twin.positions()[1];
            twin.step().unwrap();
        }
        let now = twin.positions()[1];
        assert_eq!(w.positions()[1], now, "the loop and the twin must agree");
        w.interpolated_positions(f.alpha, &mut out);
        let p = out[1];
        // p = prev + alpha·(now − prev): on the segment, at fraction alpha.
        let expected = prev + (now - prev) * f.alpha;
        assert!((p - expected).length() < 1e-14, "frame {k}");
        for c in 0..3 {
            let (lo, hi) = (prev[c].min(now[c]), prev[c].max(now[c]));
            assert!(
                p[c] >= lo - 1e-15 && p[c] <= hi + 1e-15,
                "frame {k}: outside the segment"
            );
        }
        // The pinned anchor is drawn where it is.
        assert_eq!(out[0], w.positions()[0]);
    }
}

#[test]
fn advance_frame_rejects_a_loop_with_another_dt() {
    let mut w = drifting(DT);
    let mut lp = FixedStepLoop::new(0.01, 5).unwrap();
    let err = w.advance_frame(&mut lp, 0.1).unwrap_err().to_string();
    assert!(err.contains("dt"), "{err}");
    assert_eq!(w.steps(), 0);
}
