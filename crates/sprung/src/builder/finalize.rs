//! [`ModelBuilder::finalize`]: every check, then the model packed column by column, each
//! builder column dropped once converted (so a large cloth never holds two full copies of
//! its springs), and the initial state.

use super::ModelBuilder;
use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::model::{Model, Springs};
use crate::real::{Real, vec3_from};
use crate::state::State;

impl ModelBuilder {
    /// Checks everything and packs the model and the initial state (whole-step velocities).
    pub fn finalize<R: Real>(self) -> Result<(Model<R>, State<R>)> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let n = self.particles.len();
        if n > u32::MAX as usize / 2 {
            return Err(Error::invalid(
                "particles",
                format!("at most {} are supported, got {n}", u32::MAX / 2),
            ));
        }
        // Checks first (particles, then charges, then springs), building an error message
        // only for what fails.
        for (i, p) in self.particles.iter().enumerate() {
            let ok = p.mass.is_finite()
                && p.mass > 0.0
                && p.radius.is_finite()
                && p.radius >= 0.0
                && p.x.iter().chain(&p.v).all(|c| c.is_finite());
            if !ok {
                positive(format!("particle {i} mass"), p.mass)?;
                non_negative(format!("particle {i} radius"), p.radius)?;
                finite3(format!("particle {i} position"), p.x)?;
                finite3(format!("particle {i} velocity"), p.v)?;
            }
        }
        let mut charge = vec![R::zero(); n];
        for &(i, q) in &self.charges {
            if i >= n {
                return Err(Error::OutOfRange {
                    what: "charge".into(),
                    index: i,
                    count: n,
                });
            }
            if !q.is_finite() {
                return Err(Error::invalid(
                    format!("particle {i} charge"),
                    format!("must be finite, got {q}"),
                ));
            }
            charge[i] = R::lit(q);
        }
        for (k, p) in self.params.iter().enumerate() {
            if !(p.stiffness.is_finite()
                && p.stiffness >= 0.0
                && p.damping.is_finite()
                && p.damping >= 0.0)
            {
                let s = self
                    .spring_params
                    .iter()
                    .position(|&q| q as usize == k)
                    .unwrap_or(0);
                non_negative(format!("spring {s} stiffness"), p.stiffness)?;
                non_negative(format!("spring {s} damping"), p.damping)?;
            }
        }
        // Springs, one column at a time, each builder column dropped once converted, so that
        // a large cloth never holds two full copies of its springs.
        let s_count = self.spring_ends.len();
        let mut rest_length = Vec::with_capacity(s_count);
        let mut given_rest = self.spring_rest.iter().peekable();
        for (s, &[a, b]) in self.spring_ends.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            crate::model::check_spring_ends(s, a, b, n)?;
            let rest = match given_rest.next_if(|&&(i, _)| i as usize == s) {
                Some(&(_, r)) => r,
                None => {
                    let (pa, pb) = (self.particles[a].x, self.particles[b].x);
                    ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2))
                        .sqrt()
                }
            };
            if !(rest.is_finite() && rest >= 0.0) {
                non_negative(format!("spring {s} rest_length"), rest)?;
            }
            rest_length.push(R::lit(rest));
        }
        drop(self.spring_rest);
        // Particles next (the builder's f64 particles are the largest column left), then
        // the spring ends and parameters.
        let p = &self.particles;
        let mass = p.iter().map(|p| R::lit(p.mass)).collect();
        let inv_mass = p
            .iter()
            .map(|p| {
                if p.pinned {
                    R::zero()
                } else {
                    R::lit(1.0 / p.mass)
                }
            })
            .collect();
        let radius = p.iter().map(|p| R::lit(p.radius)).collect();
        let x = p.iter().map(|p| vec3_from::<R>(p.x)).collect();
        let v = p
            .iter()
            .map(|p| vec3_from::<R>(if p.pinned { [0.0; 3] } else { p.v }))
            .collect();
        drop(self.particles);
        let a: Vec<u32> = self.spring_ends.iter().map(|e| e[0]).collect();
        let b: Vec<u32> = self.spring_ends.iter().map(|e| e[1]).collect();
        drop(self.spring_ends);
        let stiffness = self
            .spring_params
            .iter()
            .map(|&k| R::lit(self.params[k as usize].stiffness))
            .collect();
        let damping = self
            .spring_params
            .iter()
            .map(|&k| R::lit(self.params[k as usize].damping))
            .collect();
        drop(self.spring_params);
        let mut springs = Springs::<R> {
            a,
            b,
            rest_length,
            stiffness,
            damping,
            family: self.spring_family,
            limits: Vec::new(),
            rest_length0: Vec::new(),
            id: Vec::new(),
        };
        (springs.limits, springs.rest_length0) =
            crate::plasticity::pack_limits(s_count, &self.spring_limits, &springs.rest_length);
        let model = Model::from_parts(
            mass,
            inv_mass,
            radius,
            charge,
            springs,
            self.triangles,
            self.bodies,
        )?;
        Ok((model, State::new(x, v)))
    }
}
