//! Soft bodies and hair as a scene holds them (physics.md §6), and the plasticity and
//! breaking keys of every spring family. Parsing: soft_parse.rs and hair_parse.rs.

use sprung::forces::Ambient;
use sprung::{
    HairDesc, LatticeDesc, MeshDesc, ModelBuilder, SpringFamily, SpringLimits, SpringParams,
};

use crate::reader::{Item, Res, Table};
use crate::spans::Loc;

/// Keys of a spring family table.
pub const FAMILY_KEYS: [&str; 7] = [
    "stiffness",
    "damping",
    "yield_strain",
    "creep_rate",
    "max_plastic_strain",
    "break_strain",
    "compliance",
];
/// The limit keys, also allowed at the top of a rope (for its neighbour springs).
pub(crate) const LIMIT_KEYS: [&str; 4] = [
    "yield_strain",
    "creep_rate",
    "max_plastic_strain",
    "break_strain",
];
/// Soft body types.
pub const SOFT_BODY_TYPES: [&str; 2] = ["lattice", "mesh"];
/// Named faces of a lattice for `pins`.
pub const LATTICE_FACES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// The pressure model of a closed mesh: nRT (J) against an ambient pressure.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureSpec {
    /// n·R·T, joules.
    pub nrt: f64,
    /// Ambient pressure.
    pub ambient: Ambient,
}

/// One `[[soft_bodies]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub enum SoftBodySpec {
    /// A lattice box.
    Lattice(LatticeDesc),
    /// A mesh read from an OBJ file, with an optional pressure model.
    Mesh(MeshDesc, Option<PressureSpec>),
}

impl SoftBodySpec {
    /// The body's name.
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            SoftBodySpec::Lattice(d) => &d.name,
            SoftBodySpec::Mesh(d, _) => &d.name,
        }
    }
    /// Number of particles.
    #[must_use]
    pub fn particle_count(&self) -> usize {
        match self {
            SoftBodySpec::Lattice(d) => d.size.iter().product(),
            SoftBodySpec::Mesh(d, _) => d.vertices.len(),
        }
    }
}

/// One `[[hair]]` entry: the strands and the path their roots follow.
#[derive(Clone, Debug, PartialEq)]
pub struct HairSpec {
    /// The strands.
    pub desc: HairDesc,
    /// `(t, offset)` keys the roots follow (from `follow` or `keyframes`), if any.
    pub path: Option<Vec<(f64, [f64; 3])>>,
}

/// Yield, creep and break limits of one family of one body.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitSpec {
    /// The body's name.
    pub body: String,
    /// The family.
    pub family: SpringFamily,
    /// The limits.
    pub limits: SpringLimits,
}

/// The soft bodies, hair and spring limits of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SoftBodies {
    /// `[[soft_bodies]]`, in file order (global particles after the cloths).
    pub soft_bodies: Vec<SoftBodySpec>,
    /// `[[hair]]`, in file order (after the soft bodies).
    pub hair: Vec<HairSpec>,
    /// Limits of every body's families that have any.
    pub limits: Vec<LimitSpec>,
    /// Pinned particles, global indices.
    pub pins: Vec<usize>,
    pub(crate) locs: Vec<Loc>,
    pub(crate) hair_locs: Vec<Loc>,
}

impl SoftBodies {
    /// Particles of the soft bodies and hair.
    #[must_use]
    pub fn particle_count(&self) -> usize {
        self.soft_bodies
            .iter()
            .map(SoftBodySpec::particle_count)
            .sum::<usize>()
            + self
                .hair
                .iter()
                .map(|h| h.desc.strands * (h.desc.segments + 1))
                .sum::<usize>()
    }

    /// Pinned particles: lattice pins and hair roots.
    #[must_use]
    pub fn pinned_count(&self) -> usize {
        let mut p = self.pins.clone();
        p.sort_unstable();
        p.dedup();
        p.len() + self.hair.iter().map(|h| h.desc.strands).sum::<usize>()
    }

    /// Springs of the soft bodies and hair by family (structural, shear, bending), counted
    /// by building them.
    #[must_use]
    pub fn springs_by_family(&self) -> (usize, usize, usize) {
        let mut b = ModelBuilder::new();
        for s in &self.soft_bodies {
            let _ = match s {
                SoftBodySpec::Lattice(d) => b.lattice(d),
                SoftBodySpec::Mesh(d, _) => b.mesh(d),
            };
        }
        for h in &self.hair {
            let _ = b.hair(&h.desc);
        }
        let Ok((m, _)) = b.finalize::<f64>() else {
            return (0, 0, 0);
        };
        let n = |f: SpringFamily| m.springs.family.iter().filter(|&&x| x == f).count();
        (
            n(SpringFamily::Structural),
            n(SpringFamily::Shear),
            n(SpringFamily::Bending),
        )
    }
}

impl SoftBodies {
    /// One description per soft body and head of hair, for `sprung check`.
    #[must_use]
    pub fn describe(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .soft_bodies
            .iter()
            .map(|s| match s {
                SoftBodySpec::Lattice(d) if d.structural.is_none() => {
                    format!(
                        "particle block '{}' ({} x {} x {}, no springs)",
                        d.name, d.size[0], d.size[1], d.size[2]
                    )
                }
                SoftBodySpec::Lattice(d) => format!(
                    "lattice '{}' ({} x {} x {})",
                    d.name, d.size[0], d.size[1], d.size[2]
                ),
                SoftBodySpec::Mesh(d, p) => {
                    let gas = p
                        .as_ref()
                        .map_or(String::new(), |p| format!(", pressure nRT = {} J", p.nrt));
                    format!(
                        "mesh '{}' ({} vertices, {} triangles{gas})",
                        d.name,
                        d.vertices.len(),
                        d.triangles.len()
                    )
                }
            })
            .collect();
        out.extend(self.hair.iter().map(|h| {
            let moving = if h.path.is_some() {
                ", roots on a path"
            } else {
                ""
            };
            format!(
                "hair '{}' ({} strands x {} segments{moving})",
                h.desc.name, h.desc.strands, h.desc.segments
            )
        }));
        out
    }

    /// One line per family with yield or break limits.
    #[must_use]
    pub fn describe_limits(&self) -> Vec<String> {
        self.limits
            .iter()
            .map(|l| {
                let m = &l.limits;
                let mut parts = Vec::new();
                if m.yield_strain.is_finite() {
                    parts.push(format!(
                        "yield strain {}, creep rate {} /s, max plastic strain {}",
                        m.yield_strain, m.creep_rate, m.max_plastic_strain
                    ));
                }
                if m.break_strain.is_finite() {
                    parts.push(format!("break strain {}", m.break_strain));
                }
                format!(
                    "{} springs of '{}': {}",
                    l.family.name(),
                    l.body,
                    parts.join(", ")
                )
            })
            .collect()
    }
}

/// Reads a family table `{ stiffness, damping, yield_strain, … }`.
pub(crate) fn family(i: &Item) -> Res<(SpringParams, Option<SpringLimits>)> {
    let t = i.table()?;
    t.check_keys(&FAMILY_KEYS)?;
    let p = SpringParams::new(
        t.get("stiffness", Item::non_negative)?,
        t.or("damping", 0.0, Item::non_negative)?,
    );
    Ok((p, limits_of(&t)?))
}

/// The limit keys of a table, `None` when it has none. Missing ones: no yield, creep at
/// once (∞), no cap (∞), no breaking.
pub(crate) fn limits_of(t: &Table) -> Res<Option<SpringLimits>> {
    if !LIMIT_KEYS.iter().any(|k| t.has(k)) {
        return Ok(None);
    }
    let l = SpringLimits {
        yield_strain: t.or("yield_strain", f64::INFINITY, Item::non_negative)?,
        creep_rate: t.or("creep_rate", f64::INFINITY, Item::non_negative)?,
        max_plastic_strain: t.or("max_plastic_strain", f64::INFINITY, Item::non_negative)?,
        break_strain: t.or("break_strain", f64::INFINITY, Item::positive)?,
    };
    if let (Some(c), false) = (t.opt("creep_rate"), t.has("yield_strain")) {
        return Err(
            c.err("creep_rate needs yield_strain (the strain beyond which the spring creeps)")
        );
    }
    Ok(Some(l))
}

/// The families of a body table: (key, family) with their parameters and limits.
pub(crate) fn families(
    t: &Table,
    body: &str,
    keys: &[(&str, SpringFamily)],
    out: &mut Vec<LimitSpec>,
) -> Res<Vec<Option<SpringParams>>> {
    let mut params = Vec::new();
    for &(key, fam) in keys {
        let got = t.maybe(key, family)?;
        if let Some((_, Some(limits))) = got {
            out.push(LimitSpec {
                body: body.to_string(),
                family: fam,
                limits,
            });
        }
        params.push(got.map(|g| g.0));
    }
    Ok(params)
}

/// The limits written in rope and cloth tables (their parameters are read in bodies.rs).
pub(crate) fn rope_and_cloth_limits(
    root: &Table,
    names: &[String],
    out: &mut Vec<LimitSpec>,
) -> Res<()> {
    let tables = root
        .tables("ropes")?
        .into_iter()
        .chain(root.tables("cloths")?);
    for (t, name) in tables.zip(names) {
        let is_rope = t.path.starts_with("ropes");
        if is_rope {
            if let Some(l) = limits_of(&t)? {
                out.push(LimitSpec {
                    body: name.clone(),
                    family: SpringFamily::Structural,
                    limits: l,
                });
            }
            families(&t, name, &[("bending", SpringFamily::Bending)], out)?;
        } else {
            let keys = [
                ("structural", SpringFamily::Structural),
                ("shear", SpringFamily::Shear),
                ("bending", SpringFamily::Bending),
            ];
            families(&t, name, &keys, out)?;
        }
    }
    Ok(())
}
