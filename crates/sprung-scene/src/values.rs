//! Limits and small readers that every section of a scene file shares (particle counts and
//! indices, body names, engine messages). A leaf of the crate's order: spans → reader →
//! values → the format's types → the readers of each section → parse → build.

use crate::reader::{Item, Res, Table};

/// The most particles a scene may make (a guard against a typo allocating gigabytes).
pub const MAX_PARTICLES: usize = 2_000_000;
/// The most steps a run may have.
pub const MAX_STEPS: u64 = 1_000_000_000_000;
/// Default particle radius, metres.
pub const DEFAULT_RADIUS: f64 = 0.01;

/// Earth's gravity, the default `g`.
pub const EARTH_G: [f64; 3] = [0.0, -9.81, 0.0];

/// The message of an engine error, without its "what" prefix when the key already says it.
pub(crate) fn core_message(e: &sprung::Error) -> String {
    match e {
        sprung::Error::InvalidParameter { message, .. } => message.clone(),
        other => other.to_string(),
    }
}

/// A particle index that must be below `count`.
pub(crate) fn particle_index(i: &Item, count: usize) -> Res<usize> {
    let p = i.count(0)?;
    if p < count {
        return Ok(p);
    }
    let has = match count {
        0 => "the scene has no particles".to_string(),
        1 => "the scene has 1 particle (0)".to_string(),
        n => format!("the scene has {n} particles (0..={})", n - 1),
    };
    Err(i.err(format!("particle {p} does not exist; {has}")))
}

/// A body's `name`, or `default`; never empty.
pub(crate) fn name(t: &Table, default: String) -> Res<String> {
    t.or("name", default, |i| {
        let s = i.str()?;
        if s.trim().is_empty() {
            Err(i.err("a body name must not be empty"))
        } else {
            Ok(s.to_string())
        }
    })
}

pub(crate) fn count(i: &Item, min: usize) -> Res<usize> {
    let n = i.count(min)?;
    if n > MAX_PARTICLES {
        return Err(i.err(format!("must be at most {MAX_PARTICLES}, found {n}")));
    }
    Ok(n)
}
