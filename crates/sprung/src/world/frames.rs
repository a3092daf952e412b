//! Frames of a game loop: the steps one frame calls for, and the positions between the last
//! two states for drawing.

use super::World;
use crate::error::{Error, Result};
use crate::fixed_step::{FixedStepLoop, FrameSteps};
use crate::real::{Real, Vec3};

impl<R: Real> World<R> {
    /// Runs the steps one frame of `frame_time` seconds calls for, keeping the positions
    /// before the last step for [`interpolated_positions`](Self::interpolated_positions).
    pub fn advance_frame(&mut self, lp: &mut FixedStepLoop, frame_time: f64) -> Result<FrameSteps> {
        if (lp.dt - self.dt).abs() > 1e-15 * self.dt {
            return Err(Error::invalid(
                "fixed-step loop",
                format!("its dt {} differs from the world's dt {}", lp.dt, self.dt),
            ));
        }
        let frame = lp.try_advance(frame_time)?;
        for k in 0..frame.steps {
            if k + 1 == frame.steps {
                self.x_before.clone_from(&self.state.x);
            }
            self.step()?;
        }
        if self.x_before.len() != self.state.len() {
            self.x_before.clone_from(&self.state.x);
        }
        Ok(frame)
    }

    /// Positions between the last two states, x_before + alpha·(x − x_before), for drawing.
    pub fn interpolated_positions(&self, alpha: f64, out: &mut Vec<Vec3<R>>) {
        let a = R::lit(alpha.clamp(0.0, 1.0));
        out.clear();
        if self.x_before.len() != self.state.len() {
            out.extend_from_slice(&self.state.x);
            return;
        }
        out.extend(
            self.x_before
                .iter()
                .zip(&self.state.x)
                .map(|(&p, &q)| p + (q - p) * a),
        );
    }
}
