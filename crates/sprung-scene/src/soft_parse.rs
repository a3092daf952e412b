//! Parsing `[[soft_bodies]]` (lattice, mesh) and building soft bodies and hair (soft.rs has
//! their types and the spring-family keys; hair_parse.rs the `[[hair]]` table).

use std::path::Path;

use sprung::forces::Ambient;
use sprung::{BodyHandle, LatticeDesc, MeshDesc, ModelBuilder, SpringFamily};

use crate::reader::{Item, Res, Table};
use crate::soft::{
    LATTICE_FACES, PressureSpec, SOFT_BODY_TYPES, SoftBodies, SoftBodySpec, families,
};
use crate::spans::Loc;
use crate::values::{DEFAULT_RADIUS, MAX_PARTICLES, name};

const LATTICE_KEYS: [&str; 14] = [
    "type",
    "name",
    "origin",
    "size",
    "spacing",
    "particle_mass",
    "radius",
    "velocity",
    "structural",
    "shear",
    "bending",
    "jitter",
    "pins",
    "pressure",
];
const MESH_KEYS: [&str; 15] = [
    "type",
    "name",
    "path",
    "vertices",
    "triangles",
    "tetrahedra",
    "scale",
    "offset",
    "particle_mass",
    "radius",
    "velocity",
    "structural",
    "bending",
    "pressure",
    "pins",
];

fn pressure(i: &Item) -> Res<PressureSpec> {
    let t = i.table()?;
    t.check_keys(&["nrt", "ambient"])?;
    let nrt = t.get("nrt", Item::positive)?;
    let ambient = match t.opt("ambient") {
        None => Ambient::Pascals(0.0),
        Some(a) if a.str().is_ok() => {
            a.one_of("ambient", &["rest"])?;
            Ambient::Rest
        }
        Some(a) => Ambient::Pascals(a.non_negative()?),
    };
    Ok(PressureSpec { nrt, ambient })
}

/// A lattice's `pins`: named faces or local `[i, j, k]`, as local indices.
fn lattice_pins(i: &Item, size: [usize; 3]) -> Res<Vec<usize>> {
    let [nx, ny, nz] = size;
    let entries = if i.str().is_ok() {
        vec![i.clone()]
    } else {
        i.array()?
    };
    let mut out = Vec::new();
    for e in entries {
        if e.str().is_ok() {
            let face = e.one_of("lattice face", &LATTICE_FACES)?;
            for k in 0..nz {
                for j in 0..ny {
                    for ii in 0..nx {
                        let on = match face {
                            "x_min" => ii == 0,
                            "x_max" => ii == nx - 1,
                            "y_min" => j == 0,
                            "y_max" => j == ny - 1,
                            "z_min" => k == 0,
                            _ => k == nz - 1,
                        };
                        if on {
                            out.push((k * ny + j) * nx + ii);
                        }
                    }
                }
            }
            continue;
        }
        let [a, b, c] = e.numbers::<3>("[i, j, k]")?.map(|v| v as i64);
        if a < 0 || b < 0 || c < 0 || a as usize >= nx || b as usize >= ny || c as usize >= nz {
            return Err(e.err(format!(
                "[{a}, {b}, {c}] is outside the {nx} x {ny} x {nz} lattice"
            )));
        }
        out.push((c as usize * ny + b as usize) * nx + a as usize);
    }
    Ok(out)
}

/// The vertices, surface triangles and tetrahedra of a `mesh` soft body: from `path` (an OBJ
/// surface, or a TetGen `.node`/`.ele` pair), or written inline as `vertices` with
/// `triangles` and/or `tetrahedra`.
type Geometry = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[u32; 4]>);

fn mesh_geometry(t: &Table, dir: Option<&Path>) -> Res<Geometry> {
    match (t.opt("path"), t.opt("vertices")) {
        (Some(_), Some(v)) => Err(v.err(
            "give either 'path' (a mesh file) or 'vertices' with 'triangles' or 'tetrahedra', not both",
        )),
        (Some(path), None) => {
            for k in ["triangles", "tetrahedra"] {
                if let Some(i) = t.opt(k) {
                    return Err(i.err(format!(
                        "'{k}' goes with 'vertices'; the mesh file that 'path' names has its own"
                    )));
                }
            }
            if crate::tet::is_tetgen(path.str()?) {
                let (v, tets) = crate::tet::read(&path, dir)?;
                Ok((v, Vec::new(), tets))
            } else {
                let (v, tris) = crate::obj::read(&path, dir)?;
                Ok((v, tris, Vec::new()))
            }
        }
        (None, Some(vi)) => {
            let vertices = vi
                .array()?
                .iter()
                .map(Item::vec3)
                .collect::<Res<Vec<_>>>()?;
            if vertices.len() > MAX_PARTICLES {
                return Err(vi.err(format!("more than {MAX_PARTICLES} vertices")));
            }
            let n = vertices.len();
            let tris = t.or("triangles", Vec::new(), |i| {
                crate::tet::inline_elements::<3>(i, n, "triangle")
            })?;
            let tets = t.or("tetrahedra", Vec::new(), |i| {
                crate::tet::inline_elements::<4>(i, n, "tetrahedron")
            })?;
            if tris.is_empty() && tets.is_empty() {
                return Err(vi.err(
                    "the vertices need 'triangles' (a surface) or 'tetrahedra' (a volume) to join them",
                ));
            }
            Ok((vertices, tris, tets))
        }
        (None, None) => Err(t.err(format!(
            "missing key 'path' in {} (an OBJ surface, or a TetGen .node/.ele mesh), or 'vertices' with 'triangles' or 'tetrahedra'",
            t.name()
        ))),
    }
}

/// Registers a body (table, name, particles, cloth grid) and returns its first particle.
pub(crate) type AddBody<'a> =
    dyn FnMut(&Table, &str, usize, Option<(usize, usize)>) -> Res<usize> + 'a;

/// Parses `[[soft_bodies]]` and `[[hair]]`; `add_body` registers each body's particles.
pub(crate) fn parse(
    root: &Table,
    dir: Option<&Path>,
    colliders: &[sprung::Collider],
    add_body: &mut AddBody,
) -> Res<SoftBodies> {
    let mut s = SoftBodies::default();
    let fam3 = [
        ("structural", SpringFamily::Structural),
        ("shear", SpringFamily::Shear),
        ("bending", SpringFamily::Bending),
    ];
    for (k, t) in root.tables("soft_bodies")?.iter().enumerate() {
        let ty = match t.opt("type") {
            Some(i) => i.one_of("soft body type", &SOFT_BODY_TYPES)?,
            None => {
                return Err(t.err(format!(
                    "missing key 'type' in {}; expected one of: lattice, mesh",
                    t.name()
                )));
            }
        };
        let body = name(t, format!("soft{k}"))?;
        let mass = t.get("particle_mass", Item::positive)?;
        let radius = t.or("radius", DEFAULT_RADIUS, Item::non_negative)?;
        let velocity = t.or("velocity", [0.0; 3], Item::vec3)?;
        let (spec, pins) = if ty == "lattice" {
            t.check_keys(&LATTICE_KEYS)?;
            if let Some(p) = t.opt("pressure") {
                return Err(p.err("pressure needs a closed mesh: use type = \"mesh\""));
            }
            let size = t.get("size", |i| {
                let v = i.numbers::<3>("[nx, ny, nz]")?;
                if v.iter()
                    .any(|&c| c < 1.0 || c.fract() != 0.0 || c > MAX_PARTICLES as f64)
                {
                    return Err(i.err(format!(
                        "each count must be a whole number >= 1, found {v:?}"
                    )));
                }
                let n = v.iter().product::<f64>();
                if n > MAX_PARTICLES as f64 {
                    return Err(i.err(format!(
                        "a lattice of {n} particles is more than {MAX_PARTICLES}"
                    )));
                }
                Ok(v.map(|c| c as usize))
            })?;
            let p = families(t, &body, &fam3, &mut s.limits)?;
            let jitter = t.or("jitter", 0.0, |i| {
                let j = i.non_negative()?;
                if j < 0.5 {
                    Ok(j)
                } else {
                    Err(i.err(format!(
                        "must be in [0, 0.5) (a fraction of the spacing), found {j}"
                    )))
                }
            })?;
            if p[0].is_none() && (p[1].is_some() || p[2].is_some()) {
                return Err(t.err(format!(
                    "{} has shear or bending springs but no structural springs",
                    t.name()
                )));
            }
            let d = LatticeDesc {
                name: body.clone(),
                origin: t.get("origin", Item::vec3)?,
                size,
                spacing: t.get("spacing", Item::positive)?,
                particle_mass: mass,
                radius,
                velocity,
                structural: p[0],
                shear: p[1],
                bending: p[2],
                jitter,
            };
            let pins = t.or("pins", Vec::new(), |i| lattice_pins(i, size))?;
            (SoftBodySpec::Lattice(d), pins)
        } else {
            t.check_keys(&MESH_KEYS)?;
            if let Some(p) = t.opt("pins") {
                return Err(p.err("pins are for lattices; pin mesh vertices with [[attachments]]"));
            }
            let scale = t.or("scale", 1.0, Item::positive)?;
            let offset = t.or("offset", [0.0; 3], Item::vec3)?;
            let (mut vertices, triangles, tetrahedra) = mesh_geometry(t, dir)?;
            for v in &mut vertices {
                *v = [0, 1, 2].map(|c| v[c] * scale + offset[c]);
            }
            let p = families(
                t,
                &body,
                &[
                    ("structural", SpringFamily::Structural),
                    ("bending", SpringFamily::Bending),
                ],
                &mut s.limits,
            )?;
            let structural = p[0].ok_or_else(|| {
                t.err(format!(
                    "missing key 'structural' in {} (the edge springs)",
                    t.name()
                ))
            })?;
            let d = MeshDesc {
                name: body.clone(),
                vertices,
                triangles,
                tetrahedra,
                particle_mass: mass,
                radius,
                velocity,
                structural,
                bending: p[1],
            };
            (
                SoftBodySpec::Mesh(d, t.maybe("pressure", pressure)?),
                Vec::new(),
            )
        };
        let first = add_body(t, &body, spec.particle_count(), None)?;
        s.pins.extend(pins.into_iter().map(|p| first + p));
        s.soft_bodies.push(spec);
        s.locs.push(t.loc());
    }
    for (k, t) in root.tables("hair")?.iter().enumerate() {
        let h = crate::hair_parse::hair(t, k, colliders, &mut s.limits)?;
        add_body(
            t,
            &h.desc.name,
            h.desc.strands * (h.desc.segments + 1),
            None,
        )?;
        s.hair.push(h);
        s.hair_locs.push(t.loc());
    }
    Ok(s)
}

/// Adds the soft bodies and hair to `b` (after the cloths), pins, and every body's limits;
/// `named` are the (name, springs) of the ropes and cloths. Returns the hair handles.
pub(crate) fn build(
    s: &SoftBodies,
    b: &mut ModelBuilder,
    mut named: Vec<(String, std::ops::Range<usize>)>,
    at: &dyn Fn(&Loc, &sprung::Error) -> crate::SceneError,
) -> Result<Vec<BodyHandle>, crate::SceneError> {
    for (spec, loc) in s.soft_bodies.iter().zip(&s.locs) {
        let h = match spec {
            SoftBodySpec::Lattice(d) => b.lattice(d),
            SoftBodySpec::Mesh(d, _) => b.mesh(d),
        }
        .map_err(|e| at(loc, &e))?;
        named.push((spec.name().to_string(), h.springs));
    }
    let mut hair = Vec::new();
    for (h, loc) in s.hair.iter().zip(&s.hair_locs) {
        let handle = b.hair(&h.desc).map_err(|e| at(loc, &e))?;
        named.push((h.desc.name.clone(), handle.springs.clone()));
        hair.push(handle);
    }
    for &p in &s.pins {
        b.pin(p);
    }
    for l in &s.limits {
        if let Some((_, r)) = named.iter().find(|(n, _)| *n == l.body) {
            b.set_spring_limits(r.clone(), Some(l.family), l.limits)
                .map_err(|e| crate::SceneError::file_level("", e.to_string()))?;
        }
    }
    Ok(hair)
}
