//! Pins and attachments (positional constraints, physics.md §1 and §6): a particle held at a
//! fixed point, following a keyframed path, or joined to another particle, each optionally
//! released at a given time. Applied as a stage of `World::step` before the contacts.
//!
//! - `Point` and `Path` make the particle kinematic while attached (w = 0: forces do not
//!   move it, its velocity is zero); it moves only by teleports, each step, to where it
//!   belongs. The energy those moves put into the springs is counted as injected. On release
//!   it is free again (w = 1/m); a `Path` particle keeps the path's velocity then.
//! - `Particle` joins i to j at a fixed offset o (p_i = p_j + o): each step the error is
//!   shared in proportion to the inverse masses, and both take the common, momentum-
//!   conserving velocity; the kinetic energy that removes, ½·|v_i − v_j|²/(w_i + w_j), is
//!   counted as dissipated (a perfectly inelastic join).

/// What a particle is attached to.
#[derive(Clone, Debug, PartialEq)]
pub enum AttachTarget {
    /// A fixed point, metres.
    Point([f64; 3]),
    /// Another particle, at `offset` metres (`None`: the offset when attached).
    Particle {
        /// The other particle.
        other: usize,
        /// p_i − p_j to keep, metres.
        offset: Option<[f64; 3]>,
    },
    /// A path: `(time, offset)` keys, offsets in metres from where the particle is when
    /// attached; times strictly increasing, linear in between, held outside.
    Path(Vec<(f64, [f64; 3])>),
}

/// A pin or attachment of one particle.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// The attached particle.
    pub particle: usize,
    /// What it is attached to.
    pub target: AttachTarget,
    /// When it lets go, seconds (`None`: never). Applied at the end of the first step that
    /// reaches it.
    pub release: Option<f64>,
}

impl Attachment {
    /// Pins particle `i` at `point`.
    #[must_use]
    pub fn point(i: usize, point: [f64; 3]) -> Self {
        Self {
            particle: i,
            target: AttachTarget::Point(point),
            release: None,
        }
    }

    /// Joins particle `i` to particle `j` at their present offset.
    #[must_use]
    pub fn to_particle(i: usize, j: usize) -> Self {
        Self {
            particle: i,
            target: AttachTarget::Particle {
                other: j,
                offset: None,
            },
            release: None,
        }
    }

    /// Moves particle `i` along `keys` (time, offset from where it is now).
    #[must_use]
    pub fn path(i: usize, keys: Vec<(f64, [f64; 3])>) -> Self {
        Self {
            particle: i,
            target: AttachTarget::Path(keys),
            release: None,
        }
    }

    /// The same attachment, released at time `t` seconds.
    #[must_use]
    pub fn released_at(mut self, t: f64) -> Self {
        self.release = Some(t);
        self
    }

    /// `point`, `particle` or `path`.
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match self.target {
            AttachTarget::Point(_) => "point",
            AttachTarget::Particle { .. } => "particle",
            AttachTarget::Path(_) => "path",
        }
    }

    /// Whether the particle is kinematic (w = 0) while attached.
    #[must_use]
    pub fn is_kinematic(&self) -> bool {
        !matches!(self.target, AttachTarget::Particle { .. })
    }
}
