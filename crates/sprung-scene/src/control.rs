//! `[[forces]]` and `[[events]]`, and the particles they act on (`particles = [..]`, or
//! `body = ".."` with optional `indices` local to the body).

use sprung::Discontinuity;

use crate::format::{ControlSpec, EventSpec, ForceSpec, Target};
use crate::reader::{Item, Res, Table};
use crate::values::{EARTH_G, particle_index};

/// A rope or cloth as far as targets need it: its name and global particle range.
#[derive(Clone, Debug)]
pub(crate) struct BodyInfo {
    pub name: String,
    pub first: usize,
    pub count: usize,
    /// `(width, height)` of a cloth.
    pub grid: Option<(usize, usize)>,
}

/// Force types.
pub const FORCE_TYPES: [&str; 9] = [
    "gravity", "drag", "control", "nbody", "wind", "buoyancy", "electric", "magnetic", "air_drag",
];
/// Event types.
pub const EVENT_TYPES: [&str; 3] = ["impulse", "teleport", "explosion"];

/// The `type` of a force or event table, before its other keys are checked.
fn kind<'a>(t: &Table<'a>, what: &str, allowed: &[&str]) -> Res<&'a str> {
    match t.opt("type") {
        Some(i) => i.one_of(what, allowed),
        None => Err(t.err(format!(
            "missing key 'type' in {}; expected one of: {}",
            t.name(),
            allowed.join(", ")
        ))),
    }
}

/// Keys allowed with `type` plus `extra`, for the unknown-key check.
fn keys<'k>(extra: &[&'k str]) -> Vec<&'k str> {
    let mut k = vec!["type"];
    k.extend_from_slice(extra);
    k
}

pub(crate) fn parse_force(t: &Table, count: usize, bodies: &[BodyInfo]) -> Res<ForceSpec> {
    let ty = kind(t, "force type", &FORCE_TYPES)?;
    if let Some(spec) = crate::physics::parse(ty, t)? {
        return Ok(spec); // nbody, wind, buoyancy, electric, magnetic, air_drag
    }
    match ty {
        "gravity" => {
            t.check_keys(&keys(&["g"]))?;
            Ok(ForceSpec::Gravity {
                g: t.or("g", EARTH_G, Item::vec3)?,
            })
        }
        "drag" => {
            t.check_keys(&keys(&["linear", "quadratic"]))?;
            let linear = t.or("linear", 0.0, Item::non_negative)?;
            let quadratic = t.or("quadratic", 0.0, Item::non_negative)?;
            if linear == 0.0 && quadratic == 0.0 {
                return Err(t.err(
                    "drag needs linear > 0 or quadratic > 0 (f = −linear·v − quadratic·|v|·v)",
                ));
            }
            Ok(ForceSpec::Drag { linear, quadratic })
        }
        _ => {
            t.check_keys(&keys(&[
                "particles",
                "body",
                "indices",
                "force",
                "keyframes",
            ]))?;
            let target = target(t, count, bodies)?;
            let profile = match (t.opt("force"), t.opt("keyframes")) {
                (Some(_), Some(k)) => return Err(k.err("give either force or keyframes, not both")),
                (None, None) => {
                    return Err(t.err(format!(
                        "missing key 'force' or 'keyframes' in {} (a constant force [fx, fy, fz], or [[t, fx, fy, fz], ...])",
                        t.name()
                    )));
                }
                (Some(f), None) => ControlSpec::Constant(f.vec3()?),
                (None, Some(k)) => ControlSpec::Keyframes(keyframes(&k)?),
            };
            Ok(ForceSpec::Control { target, profile })
        }
    }
}

fn keyframes(i: &Item) -> Res<Vec<(f64, [f64; 3])>> {
    let mut keys: Vec<(f64, [f64; 3])> = Vec::new();
    for e in i.array()? {
        let [t, fx, fy, fz] = e.numbers::<4>("[t, fx, fy, fz]")?;
        if let Some(&(prev, _)) = keys.last().filter(|(prev, _)| t <= *prev) {
            return Err(e.err(format!(
                "keyframe times must increase strictly; {t} follows {prev}"
            )));
        }
        keys.push((t, [fx, fy, fz]));
    }
    if keys.is_empty() {
        return Err(i.err("need at least one keyframe [t, fx, fy, fz]"));
    }
    Ok(keys)
}

pub(crate) fn parse_event(t: &Table, count: usize, bodies: &[BodyInfo]) -> Res<EventSpec> {
    let ty = kind(t, "event type", &EVENT_TYPES)?;
    let vector = if ty == "impulse" { "impulse" } else { "offset" };
    t.check_keys(&keys(&["time", "particles", "body", "indices", vector]))?;
    let time = t.get("time", Item::non_negative)?;
    let target = target(t, count, bodies)?;
    let d = t.get(vector, Item::vec3)?;
    let what = if ty == "impulse" {
        Discontinuity::Impulse(d)
    } else {
        Discontinuity::Teleport(d)
    };
    Ok(EventSpec { time, target, what })
}

fn list_preview(p: &[usize]) -> String {
    let shown: Vec<String> = p.iter().take(8).map(ToString::to_string).collect();
    let more = if p.len() > 8 {
        format!(", … ({} in all)", p.len())
    } else {
        String::new()
    };
    format!("[{}{more}]", shown.join(", "))
}

/// `particles = [..]` (global), or `body = ".."` (all its particles), or `body` + `indices`
/// (local: an integer, or `[i, j]` on a cloth).
pub(crate) fn target(t: &Table, count: usize, bodies: &[BodyInfo]) -> Res<Target> {
    let (particles, description) = match (t.opt("particles"), t.opt("body")) {
        (Some(_), Some(b)) => return Err(b.err("give either particles or body, not both")),
        (None, None) => {
            return Err(t.err(format!(
                "missing key 'particles' or 'body' in {} (global particle indices, or the name of a rope or cloth)",
                t.name()
            )));
        }
        (Some(p), None) => {
            if let Some(ix) = t.opt("indices") {
                return Err(ix.err(
                    "indices are local to a body: give body = \"..\" with them, or use particles",
                ));
            }
            let list = p
                .array()?
                .iter()
                .map(|i| particle_index(i, count))
                .collect::<Res<Vec<_>>>()?;
            if list.is_empty() {
                return Err(p.err("must name at least one particle"));
            }
            let d = format!("particles {}", list_preview(&list));
            (list, d)
        }
        (None, Some(b)) => {
            let name = b.str()?;
            let Some(body) = bodies.iter().find(|x| x.name == name) else {
                let known: Vec<&str> = bodies.iter().map(|x| x.name.as_str()).collect();
                let msg = if known.is_empty() {
                    format!("unknown body '{name}'; the scene has no bodies (ropes or cloths)")
                } else {
                    format!(
                        "unknown body '{name}'; expected one of: {}",
                        known.join(", ")
                    )
                };
                return Err(b.err(msg));
            };
            match t.opt("indices") {
                None => (
                    (body.first..body.first + body.count).collect(),
                    format!("body '{name}' ({} particles)", body.count),
                ),
                Some(ix) => {
                    let mut local = Vec::new();
                    for e in ix.array()? {
                        local.push(local_index(&e, body)?);
                    }
                    if local.is_empty() {
                        return Err(ix.err("must name at least one particle"));
                    }
                    let d = format!("body '{name}' indices {}", list_preview(&local));
                    (local.iter().map(|l| body.first + l).collect(), d)
                }
            }
        }
    };
    // Indices are below MAX_PARTICLES, which fits in u32.
    Ok(Target {
        particles: particles.into_iter().map(|p| p as u32).collect(),
        description,
    })
}

/// A particle of `body`: a local index, or `[i, j]` on a cloth grid.
fn local_index(e: &Item, body: &BodyInfo) -> Res<usize> {
    if let Ok(ij) = e.array() {
        let Some((w, h)) = body.grid else {
            return Err(e.err(format!(
                "body '{}' is a rope: give a local index 0..={}, not [i, j]",
                body.name,
                body.count - 1
            )));
        };
        if ij.len() != 2 {
            return Err(e.err(format!(
                "expected a grid position [i, j] (2 integers), found {} element(s)",
                ij.len()
            )));
        }
        let (i, j) = (ij[0].count(0)?, ij[1].count(0)?);
        if i >= w || j >= h {
            return Err(e.err(format!(
                "[{i}, {j}] is outside the {w} x {h} grid of cloth '{}' (i in 0..={}, j in 0..={})",
                body.name,
                w - 1,
                h - 1
            )));
        }
        return Ok(j * w + i);
    }
    let l = e.count(0)?;
    if l >= body.count {
        return Err(e.err(format!(
            "index {l} is outside body '{}', which has {} particles (0..={})",
            body.name,
            body.count,
            body.count - 1
        )));
    }
    Ok(l)
}
