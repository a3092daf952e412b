//! Ropes and cloths: their tables, spring parameters and pins.

use sprung::{ClothDesc, RopeDesc, SpringParams};

use crate::reader::{Item, Res, Table};
use crate::values::{DEFAULT_RADIUS, MAX_PARTICLES, name};

const ROPE_KEYS: [&str; 15] = [
    "name",
    "start",
    "end",
    "segments",
    "particle_mass",
    "radius",
    "stiffness",
    "damping",
    "bending",
    "pin",
    "yield_strain",
    "creep_rate",
    "max_plastic_strain",
    "break_strain",
    "compliance",
];
const CLOTH_KEYS: [&str; 14] = [
    "name",
    "origin",
    "plane",
    "u",
    "v",
    "width",
    "height",
    "spacing",
    "particle_mass",
    "radius",
    "structural",
    "shear",
    "bending",
    "pins",
];
/// Named sets of cloth pins.
pub const PIN_SETS: [&str; 3] = ["corners_first_row", "first_row", "corners"];

/// `{ stiffness = .., damping = .. }`.
fn spring_params(i: &Item) -> Res<SpringParams> {
    let t = i.table()?;
    // The plasticity and breaking keys are read by soft.rs.
    t.check_keys(&crate::soft::FAMILY_KEYS)?;
    Ok(SpringParams::new(
        t.get("stiffness", Item::non_negative)?,
        t.or("damping", 0.0, Item::non_negative)?,
    ))
}

/// A whole count >= min and small enough to allocate.
fn size(i: &Item, min: usize) -> Res<usize> {
    let n = i.count(min)?;
    if n > MAX_PARTICLES {
        return Err(i.err(format!("must be at most {MAX_PARTICLES}, found {n}")));
    }
    Ok(n)
}

pub(crate) fn rope(t: &Table, k: usize) -> Res<RopeDesc> {
    t.check_keys(&ROPE_KEYS)?;
    let name = name(t, format!("rope{k}"))?;
    let start = t.get("start", Item::vec3)?;
    let end = t.get("end", |i| {
        let e = i.vec3()?;
        if e == start {
            Err(i.err("the rope's end must differ from its start"))
        } else {
            Ok(e)
        }
    })?;
    let (mut pin_start, mut pin_end) = (false, false);
    if let Some(p) = t.opt("pin") {
        let names = if p.str().is_ok() { vec![p] } else { p.array()? };
        for n in names {
            match n.one_of("pin", &["start", "end"])? {
                "start" => pin_start = true,
                _ => pin_end = true,
            }
        }
    }
    Ok(RopeDesc {
        name,
        start,
        end,
        segments: t.get("segments", |i| size(i, 1))?,
        particle_mass: t.get("particle_mass", Item::positive)?,
        radius: t.or("radius", DEFAULT_RADIUS, Item::non_negative)?,
        stretch: SpringParams::new(
            t.get("stiffness", Item::non_negative)?,
            t.or("damping", 0.0, Item::non_negative)?,
        ),
        bending: t.maybe("bending", spring_params)?,
        pin_start,
        pin_end,
    })
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

pub(crate) fn cloth(t: &Table, k: usize) -> Res<ClothDesc> {
    t.check_keys(&CLOTH_KEYS)?;
    let name = name(t, format!("cloth{k}"))?;
    let origin = t.get("origin", Item::vec3)?;
    let (u, v) = match (t.opt("plane"), t.has("u") || t.has("v")) {
        (Some(p), true) => return Err(p.err("give either plane or both u and v, not both")),
        (Some(p), false) => match p.one_of("plane", &["xz", "xy"])? {
            "xz" => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            _ => ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
        },
        (None, false) => {
            return Err(t.err(format!(
                "missing key 'plane' in {} (give plane = \"xz\" or \"xy\", or both u and v)",
                t.name()
            )));
        }
        (None, true) => {
            let u = t.get("u", |i| {
                let u = i.vec3()?;
                if norm(u) > 0.0 {
                    Ok(u)
                } else {
                    Err(i.err("must be a non-zero direction"))
                }
            })?;
            let v = t.get("v", |i| {
                let v = i.vec3()?;
                if norm(v) == 0.0 {
                    Err(i.err("must be a non-zero direction"))
                } else if norm(cross(u, v)) <= 1e-9 * norm(u) * norm(v) {
                    Err(i.err("u and v must not be parallel"))
                } else {
                    Ok(v)
                }
            })?;
            (u, v)
        }
    };
    let width = t.get("width", |i| size(i, 2))?;
    let height = t.get("height", |i| size(i, 2))?;
    if width.checked_mul(height).is_none_or(|n| n > MAX_PARTICLES) {
        return Err(t.err(format!(
            "a {width} x {height} cloth has more than {MAX_PARTICLES} particles"
        )));
    }
    let pins = t.or("pins", Vec::new(), |i| pins(i, width, height))?;
    Ok(ClothDesc {
        name,
        origin,
        u,
        v,
        width,
        height,
        spacing: t.get("spacing", Item::positive)?,
        particle_mass: t.get("particle_mass", Item::positive)?,
        radius: t.or("radius", DEFAULT_RADIUS, Item::non_negative)?,
        structural: t.get("structural", spring_params)?,
        shear: t.maybe("shear", spring_params)?,
        bending: t.maybe("bending", spring_params)?,
        pins,
    })
}

/// `pins`: a named set, or an array of `[i, j]` and named sets.
fn pins(i: &Item, w: usize, h: usize) -> Res<Vec<(usize, usize)>> {
    let entries = if i.str().is_ok() {
        vec![i.clone()]
    } else {
        i.array()?
    };
    let mut out = Vec::new();
    for e in entries {
        if e.str().is_ok() {
            match e.one_of("pin set", &PIN_SETS)? {
                "corners_first_row" => out.extend([(0, 0), (w - 1, 0)]),
                "first_row" => out.extend((0..w).map(|c| (c, 0))),
                _ => out.extend([(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)]),
            }
            continue;
        }
        let ij = e.array().map_err(|_| {
            e.err(format!(
                "expected a pin [i, j] or one of: {}",
                PIN_SETS.join(", ")
            ))
        })?;
        if ij.len() != 2 {
            return Err(e.err(format!(
                "expected a pin [i, j] (2 integers), found {} element(s)",
                ij.len()
            )));
        }
        let (pi, pj) = (ij[0].count(0)?, ij[1].count(0)?);
        if pi >= w || pj >= h {
            return Err(e.err(format!(
                "pin ({pi}, {pj}) is outside the {w} x {h} grid (i in 0..={}, j in 0..={})",
                w - 1,
                h - 1
            )));
        }
        out.push((pi, pj));
    }
    Ok(out)
}
