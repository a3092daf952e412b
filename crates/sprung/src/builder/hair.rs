//! Hair (physics.md §6, rope / hair): many strands rooted on a scalp — a spherical cap or a
//! line — with neighbour springs, and bending springs i–i+2 and i–i+3 whose rest lengths
//! come from the built (curled) shape, so that a strand keeps its curl. Each root is pinned
//! (kinematic); attach the roots to a path (`World::attach`) to make the hair follow a head.

use super::{BodyHandle, ModelBuilder, Particle};
use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::model::{BodyKind, SpringFamily, SpringParams};

/// Where the roots are.
#[derive(Clone, Debug, PartialEq)]
pub enum Scalp {
    /// A spherical cap around +y: roots on a Fibonacci spiral within `cap_deg` degrees of the
    /// top, strands growing along the outward normal.
    Sphere {
        /// Centre, metres.
        center: [f64; 3],
        /// Radius, metres (> 0).
        radius: f64,
        /// Half-angle of the cap, degrees in (0, 180].
        cap_deg: f64,
    },
    /// Roots evenly along a segment, strands growing along `direction`.
    Line {
        /// First end, metres.
        start: [f64; 3],
        /// Last end, metres.
        end: [f64; 3],
        /// Direction of growth (normalised by the builder).
        direction: [f64; 3],
    },
}

/// A helical curl about the strand's axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curl {
    /// Radius of the helix, metres.
    pub radius: f64,
    /// Turns over the strand's length.
    pub turns: f64,
}

/// A head of hair: `strands` strands of `segments` segments each.
#[derive(Clone, Debug, PartialEq)]
pub struct HairDesc {
    /// Body name.
    pub name: String,
    /// Where the roots are.
    pub scalp: Scalp,
    /// Number of strands (>= 1).
    pub strands: usize,
    /// Springs per strand along its length (>= 1).
    pub segments: usize,
    /// Length of a strand along its axis, metres.
    pub length: f64,
    /// Mass of each particle, kilograms.
    pub particle_mass: f64,
    /// Radius of each particle, metres (collisions).
    pub radius: f64,
    /// Neighbour springs.
    pub structural: SpringParams,
    /// Bending springs i–i+2 and i–i+3 (keep the curl).
    pub bending: Option<SpringParams>,
    /// Optional curl.
    pub curl: Option<Curl>,
}

impl HairDesc {
    /// Global indices of the roots of the strands of a hair body.
    #[must_use]
    pub fn roots(&self, handle: &BodyHandle) -> Vec<usize> {
        let per = self.segments + 1;
        (0..self.strands)
            .map(|k| handle.particles.start + k * per)
            .collect()
    }
}

fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l > 0.0 && l.is_finite()).then(|| v.map(|c| c / l))
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Root position and growth direction of each strand.
fn roots(d: &HairDesc) -> Result<Vec<([f64; 3], [f64; 3])>> {
    let what = |k: &str| format!("hair '{}' {k}", d.name);
    let n = d.strands;
    match d.scalp {
        Scalp::Sphere {
            center,
            radius,
            cap_deg,
        } => {
            finite3(what("scalp center"), center)?;
            positive(what("scalp radius"), radius)?;
            if !(cap_deg > 0.0 && cap_deg <= 180.0) {
                return Err(Error::invalid(
                    what("cap"),
                    format!("must be in (0, 180] degrees, got {cap_deg}"),
                ));
            }
            let lowest = cap_deg.to_radians().cos();
            let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
            Ok((0..n)
                .map(|k| {
                    let y = 1.0 - (1.0 - lowest) * (k as f64 + 0.5) / n as f64;
                    let r = (1.0 - y * y).max(0.0).sqrt();
                    let phi = golden * k as f64;
                    let nrm = [r * phi.cos(), y, r * phi.sin()];
                    let at = [0, 1, 2].map(|c| center[c] + nrm[c] * (radius + d.radius));
                    (at, nrm)
                })
                .collect())
        }
        Scalp::Line {
            start,
            end,
            direction,
        } => {
            finite3(what("line start"), start)?;
            finite3(what("line end"), end)?;
            let dir = unit(direction)
                .ok_or_else(|| Error::invalid(what("direction"), "must be a non-zero direction"))?;
            Ok((0..n)
                .map(|k| {
                    let s = (k as f64 + 0.5) / n as f64;
                    ([0, 1, 2].map(|c| start[c] + (end[c] - start[c]) * s), dir)
                })
                .collect())
        }
    }
}

impl ModelBuilder {
    /// Adds hair (physics.md §6): per strand, `segments + 1` particles from its root, root
    /// pinned, neighbour springs (structural) and bending springs i–i+2, i–i+3.
    pub fn hair(&mut self, d: &HairDesc) -> Result<BodyHandle> {
        let what = |k: &str| format!("hair '{}' {k}", d.name);
        if d.strands < 1 || d.segments < 1 {
            let m = format!(
                "strands and segments must be at least 1, got {} and {}",
                d.strands, d.segments
            );
            return Err(Error::invalid(what("size"), m));
        }
        positive(what("length"), d.length)?;
        positive(what("particle_mass"), d.particle_mass)?;
        non_negative(what("radius"), d.radius)?;
        if let Some(c) = d.curl {
            non_negative(what("curl radius"), c.radius)?;
            if !c.turns.is_finite() {
                return Err(Error::invalid(
                    what("curl turns"),
                    format!("must be finite, got {}", c.turns),
                ));
            }
        }
        let roots = roots(d)?;
        let start = self.begin_body();
        let per = d.segments + 1;
        for (k, &(root, dir)) in roots.iter().enumerate() {
            // A perpendicular basis (e1, e2) about the strand's axis, varied per strand.
            let helper = if dir[1].abs() < 0.9 {
                [0.0, 1.0, 0.0]
            } else {
                [1.0, 0.0, 0.0]
            };
            let e1 = unit(cross(dir, helper)).unwrap_or([1.0, 0.0, 0.0]);
            let e2 = cross(dir, e1);
            let phase = k as f64 * 2.399_963;
            let first = self.particles.len();
            for i in 0..per {
                let s = d.length * i as f64 / d.segments as f64;
                let (c, t) = match d.curl {
                    Some(curl) => (
                        curl.radius,
                        std::f64::consts::TAU * curl.turns * s / d.length,
                    ),
                    None => (0.0, 0.0),
                };
                let (u, w) = (
                    (t + phase).cos() - phase.cos(),
                    (t + phase).sin() - phase.sin(),
                );
                let x = [0, 1, 2].map(|m| root[m] + dir[m] * s + c * (u * e1[m] + w * e2[m]));
                let mut p = Particle::at(x, d.particle_mass);
                p.radius = d.radius;
                p.pinned = i == 0;
                self.add_particle(p);
            }
            for i in 0..per - 1 {
                self.add_spring_of(
                    first + i,
                    first + i + 1,
                    d.structural,
                    None,
                    SpringFamily::Structural,
                );
            }
            if let Some(bend) = d.bending {
                for gap in [2, 3] {
                    for i in 0..per.saturating_sub(gap) {
                        self.add_spring_of(
                            first + i,
                            first + i + gap,
                            bend,
                            None,
                            SpringFamily::Bending,
                        );
                    }
                }
            }
        }
        let kind = BodyKind::Hair {
            strands: d.strands,
            per_strand: per,
        };
        Ok(self.end_body(&d.name, kind, start))
    }
}
