//! The `[[hair]]` table (physics.md §6): roots on a scalp or a line, strands, their springs
//! and the path the roots follow.

use sprung::{Curl, HairDesc, Scalp, SpringFamily};

use crate::reader::{Item, Res, Table};
use crate::soft::{HairSpec, LimitSpec, families};
use crate::values::{DEFAULT_RADIUS, MAX_PARTICLES, count, name};

const HAIR_KEYS: [&str; 14] = [
    "name",
    "scalp",
    "line",
    "strands",
    "segments",
    "length",
    "particle_mass",
    "radius",
    "structural",
    "bending",
    "curl",
    "follow",
    "keyframes",
    "pins",
];

pub(crate) fn hair(
    t: &Table,
    k: usize,
    colliders: &[sprung::Collider],
    limits: &mut Vec<LimitSpec>,
) -> Res<HairSpec> {
    t.check_keys(&HAIR_KEYS)?;
    let body = name(t, format!("hair{k}"))?;
    let scalp = match (t.opt("scalp"), t.opt("line")) {
        (Some(_), Some(l)) => return Err(l.err("give either scalp (a sphere) or line, not both")),
        (None, None) => {
            return Err(t.err(format!(
                "missing key 'scalp' or 'line' in {} (where the roots are)",
                t.name()
            )));
        }
        (Some(s), None) => {
            let s = s.table()?;
            s.check_keys(&["center", "radius", "cap"])?;
            Scalp::Sphere {
                center: s.get("center", Item::vec3)?,
                radius: s.get("radius", Item::positive)?,
                cap_deg: s.or("cap", 90.0, |i| {
                    let c = i.positive()?;
                    if c <= 180.0 {
                        Ok(c)
                    } else {
                        Err(i.err(format!("must be in (0, 180] degrees, found {c}")))
                    }
                })?,
            }
        }
        (None, Some(l)) => {
            let l = l.table()?;
            l.check_keys(&["start", "end", "direction"])?;
            Scalp::Line {
                start: l.get("start", Item::vec3)?,
                end: l.get("end", Item::vec3)?,
                direction: l.or("direction", [0.0, -1.0, 0.0], |i| {
                    let d = i.vec3()?;
                    if d == [0.0; 3] {
                        Err(i.err("must be a non-zero direction"))
                    } else {
                        Ok(d)
                    }
                })?,
            }
        }
    };
    if let Some(p) = t.opt("pins") {
        return Err(p.err("hair roots are always pinned; release them with [[attachments]]"));
    }
    let p = families(
        t,
        &body,
        &[
            ("structural", SpringFamily::Structural),
            ("bending", SpringFamily::Bending),
        ],
        limits,
    )?;
    let structural = p[0].ok_or_else(|| {
        t.err(format!(
            "missing key 'structural' in {} (the strand springs)",
            t.name()
        ))
    })?;
    let curl = t.maybe("curl", |i| {
        let c = i.table()?;
        c.check_keys(&["radius", "turns"])?;
        Ok(Curl {
            radius: c.get("radius", Item::non_negative)?,
            turns: c.get("turns", Item::number)?,
        })
    })?;
    let path = match (t.opt("follow"), t.opt("keyframes")) {
        (Some(_), Some(k)) => {
            return Err(k.err("give either follow (a collider) or keyframes, not both"));
        }
        (Some(f), None) => {
            let n = f.str()?;
            let Some(c) = colliders.iter().find(|c| c.name == n) else {
                let known: Vec<&str> = colliders.iter().map(|c| c.name.as_str()).collect();
                return Err(f.err(format!(
                    "unknown collider '{n}'; expected one of: {}",
                    if known.is_empty() {
                        "(none: the scene has no colliders)".to_string()
                    } else {
                        known.join(", ")
                    }
                )));
            };
            Some(if c.keyframes.is_empty() {
                vec![(0.0, [0.0; 3])]
            } else {
                c.keyframes.clone()
            })
        }
        (None, Some(k)) => Some(crate::contact::keyframes(&k)?),
        (None, None) => None,
    };
    let desc = HairDesc {
        name: body,
        scalp,
        strands: t.get("strands", |i| count(i, 1))?,
        segments: t.get("segments", |i| count(i, 1))?,
        length: t.get("length", Item::positive)?,
        particle_mass: t.get("particle_mass", Item::positive)?,
        radius: t.or("radius", DEFAULT_RADIUS, Item::non_negative)?,
        structural,
        bending: p[1],
        curl,
    };
    if desc
        .strands
        .checked_mul(desc.segments + 1)
        .is_none_or(|n| n > MAX_PARTICLES)
    {
        return Err(t.err(format!(
            "{} strands of {} segments is more than {MAX_PARTICLES} particles",
            desc.strands, desc.segments
        )));
    }
    Ok(HairSpec { desc, path })
}
