//! The fixed-step loop for games (physics.md §1): feed it variable frame times, it runs
//! whole fixed steps, caps them per frame so one slow frame cannot make the next slower
//! (the "spiral of death"), and gives the factor for drawing between the last two states.

use crate::error::{Error, Result, positive};

/// Accumulates frame time into whole fixed steps.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedStepLoop {
    /// The fixed step, seconds.
    pub dt: f64,
    /// The most steps one frame may run; time beyond it is dropped.
    pub max_steps_per_frame: u32,
    accumulator: f64,
}

/// What one frame did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSteps {
    /// Whole steps to run for this frame.
    pub steps: u32,
    /// Time dropped by the cap, seconds (the simulation runs slower than real time).
    pub dropped: f64,
    /// Where the frame lies between the last two states, in [0, 1): draw
    /// x_prev + alpha·(x − x_prev).
    pub alpha: f64,
}

impl FixedStepLoop {
    /// A loop of fixed steps `dt` with at most `max_steps_per_frame` steps per frame.
    pub fn new(dt: f64, max_steps_per_frame: u32) -> Result<Self> {
        positive("dt", dt)?;
        if max_steps_per_frame == 0 {
            return Err(Error::invalid("max_steps_per_frame", "must be at least 1"));
        }
        Ok(Self {
            dt,
            max_steps_per_frame,
            accumulator: 0.0,
        })
    }

    /// Time accumulated and not yet stepped, seconds.
    #[must_use]
    pub fn pending(&self) -> f64 {
        self.accumulator
    }

    /// Takes a frame's duration (seconds), refusing one that is negative or not finite: the
    /// check a game loop wants, since a NaN or negative frame time is a bug in the caller.
    pub fn try_advance(&mut self, frame_time: f64) -> Result<FrameSteps> {
        if !(frame_time.is_finite() && frame_time >= 0.0) {
            return Err(Error::invalid(
                "frame_time",
                format!("must be a finite number of seconds >= 0, got {frame_time}"),
            ));
        }
        Ok(self.advance(frame_time))
    }

    /// Takes a frame's duration (seconds, >= 0; non-finite or negative counts as 0, see
    /// [`FixedStepLoop::try_advance`] for the checked form).
    pub fn advance(&mut self, frame_time: f64) -> FrameSteps {
        let frame_time = if frame_time.is_finite() && frame_time > 0.0 {
            frame_time
        } else {
            0.0
        };
        self.accumulator += frame_time;
        // A frame time that is a whole number of steps must give that number despite
        // rounding (three frames of dt/3 are one step): allow 1e-9 of a step.
        let whole = ((self.accumulator / self.dt) + 1e-9).floor();
        let mut steps = whole as u64;
        let mut dropped = 0.0;
        if steps > u64::from(self.max_steps_per_frame) {
            dropped = (steps - u64::from(self.max_steps_per_frame)) as f64 * self.dt;
            steps = u64::from(self.max_steps_per_frame);
        }
        self.accumulator = (self.accumulator - steps as f64 * self.dt - dropped).max(0.0);
        if self.accumulator < 1e-9 * self.dt {
            self.accumulator = 0.0;
        }
        FrameSteps {
            steps: steps as u32,
            dropped,
            alpha: (self.accumulator / self.dt).min(1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::FixedStepLoop;

    #[test]
    fn try_advance_refuses_nan_infinite_and_negative_frame_times() {
        let mut lp = FixedStepLoop::new(0.01, 8).unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -1e-300] {
            let e = lp.try_advance(bad).unwrap_err().to_string();
            assert!(
                e.starts_with("frame_time: must be a finite number of seconds >= 0, got "),
                "{e}"
            );
            assert_eq!(
                lp.pending(),
                0.0,
                "a refused frame leaves the loop as it was"
            );
        }
        let f = lp.try_advance(0.025).unwrap();
        assert_eq!(f.steps, 2);
        assert!((f.alpha - 0.5).abs() < 1e-9, "{}", f.alpha);
        assert_eq!(lp.try_advance(0.0).unwrap().steps, 0);
    }
}
