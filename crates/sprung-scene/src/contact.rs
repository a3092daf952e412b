//! `[[colliders]]`, `[collisions]` and `[[attachments]]` (physics.md §5, pins and
//! attachments): their tables and checks (contact_apply.rs adds them to a world).

use sprung::{AttachTarget, Collider, Material, ParticleCollisions, Shape};

use crate::control::{BodyInfo, target};
use crate::format::{AttachSpec, Contact};
use crate::reader::{Item, Res, Table};
use crate::spans::{Loc, SceneError};
use crate::values::particle_index;

/// Collider types.
pub const COLLIDER_TYPES: [&str; 4] = ["plane", "sphere", "box", "capsule"];
/// Attachment types.
pub const ATTACHMENT_TYPES: [&str; 3] = ["point", "particle", "path"];

const COMMON: [&str; 5] = ["type", "name", "restitution", "friction", "keyframes"];
const COLLISION_KEYS: [&str; 5] = [
    "particles",
    "thickness",
    "restitution",
    "friction",
    "iterations",
];

/// `[[t, dx, dy, dz], ...]`, times strictly increasing.
pub(crate) fn keyframes(i: &Item) -> Res<Vec<(f64, [f64; 3])>> {
    let mut keys: Vec<(f64, [f64; 3])> = Vec::new();
    for e in i.array()? {
        let [t, x, y, z] = e.numbers::<4>("[t, dx, dy, dz]")?;
        if let Some(&(prev, _)) = keys.last().filter(|(prev, _)| t <= *prev) {
            return Err(e.err(format!(
                "keyframe times must increase strictly; {t} follows {prev}"
            )));
        }
        keys.push((t, [x, y, z]));
    }
    if keys.is_empty() {
        return Err(i.err("need at least one keyframe [t, dx, dy, dz]"));
    }
    Ok(keys)
}

/// `restitution` and `friction` (a number, or `{ static, dynamic }`) of a table.
fn material(t: &Table) -> Res<Material> {
    let e = t.or("restitution", 0.0, |i| {
        let e = i.number()?;
        if (0.0..=1.0).contains(&e) {
            Ok(e)
        } else {
            Err(i.err(format!(
                "must be in [0, 1] (0: no bounce, 1: elastic), found {e}"
            )))
        }
    })?;
    let m = Material::new(e, 0.0);
    match t.opt("friction") {
        None => Ok(m),
        Some(f) if f.table().is_ok() => {
            let f = f.table()?;
            f.check_keys(&["static", "dynamic"])?;
            let s = f.get("static", Item::non_negative)?;
            Ok(m.with_friction(s, f.or("dynamic", s, Item::non_negative)?))
        }
        Some(f) => {
            let mu = f.non_negative()?;
            Ok(m.with_friction(mu, mu))
        }
    }
}

fn shape_err(i: &Item, e: sprung::Error) -> SceneError {
    i.err(crate::values::core_message(&e))
}

fn collider(t: &Table, k: usize) -> Res<Collider> {
    let ty = match t.opt("type") {
        Some(i) => i.one_of("collider type", &COLLIDER_TYPES)?,
        None => {
            return Err(t.err(format!(
                "missing key 'type' in {}; expected one of: {}",
                t.name(),
                COLLIDER_TYPES.join(", ")
            )));
        }
    };
    let extra: &[&str] = match ty {
        "plane" => &["point", "normal"],
        "sphere" => &["center", "radius"],
        "box" => &["center", "half_extents", "rotation"],
        _ => &["a", "b", "radius"],
    };
    let mut allowed = COMMON.to_vec();
    allowed.extend_from_slice(extra);
    t.check_keys(&allowed)?;
    let at = t.req("type")?;
    let shape = match ty {
        "plane" => {
            let n = t.or("normal", [0.0, 1.0, 0.0], |i| {
                let n = i.vec3()?;
                if n == [0.0; 3] {
                    Err(i.err("must be a non-zero direction"))
                } else {
                    Ok(n)
                }
            })?;
            Shape::plane(t.or("point", [0.0; 3], Item::vec3)?, n)
        }
        "sphere" => Shape::sphere(
            t.get("center", Item::vec3)?,
            t.get("radius", Item::positive)?,
        ),
        "box" => {
            let h = t.get("half_extents", |i| {
                let h = i.vec3()?;
                if h.iter().all(|&c| c > 0.0) {
                    Ok(h)
                } else {
                    Err(i.err(format!("each half extent must be > 0, found {h:?}")))
                }
            })?;
            Shape::oriented_box(
                t.get("center", Item::vec3)?,
                h,
                t.or("rotation", [0.0; 3], Item::vec3)?,
            )
        }
        _ => {
            let a = t.get("a", Item::vec3)?;
            let b = t.get("b", Item::vec3)?;
            Shape::capsule(a, b, t.get("radius", Item::positive)?)
        }
    }
    .map_err(|e| shape_err(&at, e))?;
    let name = t.or("name", format!("collider{k}"), |i| Ok(i.str()?.to_string()))?;
    let c = Collider::new(name, shape).with_material(material(t)?);
    match t.opt("keyframes") {
        None => Ok(c),
        Some(k) => c
            .with_keyframes(keyframes(&k)?)
            .map_err(|e| shape_err(&k, e)),
    }
}

/// Parses `[[colliders]]` (before the bodies: hair may follow one).
pub(crate) fn colliders(root: &Table) -> Res<(Vec<Collider>, Vec<Loc>)> {
    let mut out: Vec<Collider> = Vec::new();
    let mut locs = Vec::new();
    for (k, t) in root.tables("colliders")?.iter().enumerate() {
        let c = collider(t, k)?;
        if out.iter().any(|o| o.name == c.name) {
            return Err(t.err(format!(
                "a collider called '{}' already exists; collider names must be unique",
                c.name
            )));
        }
        out.push(c);
        locs.push(t.loc());
    }
    Ok((out, locs))
}

/// Parses `[collisions]` and `[[attachments]]` (after every body).
pub(crate) fn parse(
    root: &Table,
    colliders: (Vec<Collider>, Vec<Loc>),
    count: usize,
    bodies: &[BodyInfo],
) -> Res<Contact> {
    let mut c = Contact {
        colliders: colliders.0,
        collider_locs: colliders.1,
        ..Contact::default()
    };
    if let Some(t) = root.opt("collisions") {
        let t = t.table()?;
        t.check_keys(&COLLISION_KEYS)?;
        c.collisions_loc = t.loc();
        if t.or("particles", false, Item::bool)? {
            c.collisions = Some(ParticleCollisions {
                thickness: t.or("thickness", 0.0, Item::non_negative)?,
                material: material(&t)?,
                iterations: t.or("iterations", 2, |i| {
                    let n = i.count(1)?;
                    if n <= 64 {
                        Ok(n)
                    } else {
                        Err(i.err(format!("must be in 1..=64, found {n}")))
                    }
                })?,
            });
        }
    }
    for t in root.tables("attachments")? {
        c.attachments
            .push(attachment(&t, count, bodies, &c.colliders)?);
        c.attachment_locs.push(t.loc());
    }
    Ok(c)
}

fn attachment(
    t: &Table,
    count: usize,
    bodies: &[BodyInfo],
    colliders: &[Collider],
) -> Res<AttachSpec> {
    let ty = match t.opt("type") {
        Some(i) => i.one_of("attachment type", &ATTACHMENT_TYPES)?,
        None => {
            return Err(t.err(format!(
                "missing key 'type' in {}; expected one of: {}",
                t.name(),
                ATTACHMENT_TYPES.join(", ")
            )));
        }
    };
    let mut allowed = vec!["type", "particles", "body", "indices", "release"];
    allowed.extend_from_slice(match ty {
        "point" => &["point"],
        "particle" => &["to"][..],
        _ => &["keyframes", "follow"],
    });
    t.check_keys(&allowed)?;
    let target = target(t, count, bodies)?;
    let release = t.maybe("release", Item::non_negative)?;
    let what = match ty {
        "point" => match t.opt("point") {
            Some(p) if target.particles.len() > 1 => return Err(p.err(
                "one point cannot hold several particles; leave point out to pin each where it is",
            )),
            Some(p) => AttachTarget::Point(p.vec3()?),
            None => AttachTarget::Point([f64::NAN; 3]),
        },
        "particle" => {
            let to = t.get("to", |i| particle_index(i, count))?;
            if target.particles.contains(&(to as u32)) {
                return Err(t
                    .req("to")?
                    .err(format!("particle {to} cannot be attached to itself")));
            }
            AttachTarget::Particle {
                other: to,
                offset: None,
            }
        }
        _ => match (t.opt("keyframes"), t.opt("follow")) {
            (Some(_), Some(f)) => {
                return Err(f.err("give either keyframes or follow (a collider), not both"));
            }
            (None, None) => {
                return Err(t.err(format!(
                    "missing key 'keyframes' or 'follow' in {}",
                    t.name()
                )));
            }
            (Some(k), None) => AttachTarget::Path(keyframes(&k)?),
            (None, Some(f)) => {
                let n = f.str()?;
                match colliders.iter().find(|c| c.name == n) {
                    Some(c) if !c.keyframes.is_empty() => AttachTarget::Path(c.keyframes.clone()),
                    Some(_) => AttachTarget::Path(vec![(0.0, [0.0; 3])]),
                    None => {
                        return Err(f.err(format!(
                            "unknown collider '{n}'; expected one of: {}",
                            colliders
                                .iter()
                                .map(|c| c.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )));
                    }
                }
            }
        },
    };
    Ok(AttachSpec {
        target,
        what,
        release,
    })
}
