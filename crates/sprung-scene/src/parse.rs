//! Scene text → [`Scene`]: the top level, `[simulation]`, particles, springs, ropes, cloths.
//! Forces and events are in `control.rs`.

use std::path::{Path, PathBuf};

use sprung::{IntegratorKind, Particle, SpringParams, VelocityDamping};
use toml::de::DeTable;

use crate::bodies::{cloth, rope};
use crate::control::{BodyInfo, parse_event, parse_force};
use crate::format::{Locs, Precision, Scene, Simulation, SpringSpec};
use crate::reader::{Item, Res, Table};
use crate::spans::{SceneError, Source, line_col};
use crate::values::{DEFAULT_RADIUS, MAX_PARTICLES, MAX_STEPS, core_message, particle_index};

const TOP_KEYS: [&str; 14] = [
    "name",
    "simulation",
    "particles",
    "springs",
    "ropes",
    "cloths",
    "forces",
    "events",
    "soft_bodies",
    "hair",
    "colliders",
    "collisions",
    "attachments",
    "rigid_clusters",
];
const SIM_KEYS: [&str; 13] = [
    "integrator",
    "dt",
    "duration",
    "steps",
    "record_every",
    "precision",
    "damping",
    "solver",
    "substeps",
    "iterations",
    "tethers",
    "chains",
    "energy",
];
/// The values of `[simulation] energy`.
pub const ENERGY_NAMES: [&str; 2] = ["on", "off"];
const PARTICLE_KEYS: [&str; 6] = ["x", "v", "mass", "radius", "pinned", "charge"];
const SPRING_KEYS: [&str; 6] = [
    "a",
    "b",
    "stiffness",
    "damping",
    "rest_length",
    "compliance",
];
/// Parses and checks a scene.
pub(crate) fn parse(text: &str, origin: &str, source: Option<PathBuf>) -> Res<Scene> {
    let src = Source { text, origin };
    let doc = DeTable::parse(text).map_err(|e| {
        let (line, column) = match e.span() {
            Some(s) => {
                let (l, c) = line_col(text, s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        SceneError {
            file: origin.to_string(),
            line,
            column,
            key: None,
            message: format!("TOML syntax error: {}", e.message()),
        }
    })?;
    let root = Table::root(src, &doc);
    root.check_keys(&TOP_KEYS)?;
    let stem = Path::new(origin)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scene");
    let name = root.or("name", stem.to_string(), |i| Ok(i.str()?.to_string()))?;
    let mut locs = Locs::default();
    let simulation = simulation(&root.get("simulation", Item::table)?, &mut locs)?;

    let mut particles = Vec::new();
    let mut charges = Vec::new();
    for t in root.tables("particles")? {
        particles.push(particle(&t)?);
        charges.push(t.or("charge", 0.0, Item::number)?);
        locs.particles.push(t.loc());
    }
    if particles.len() > MAX_PARTICLES {
        return Err(root.err(format!("the scene has more than {MAX_PARTICLES} particles")));
    }
    let mut count = particles.len();
    let mut bodies: Vec<BodyInfo> = Vec::new();
    let colliders = crate::contact::colliders(&root)?;
    let mut add_body =
        |t: &Table, name: &str, n: usize, grid: Option<(usize, usize)>| -> Res<usize> {
            if bodies.iter().any(|b| b.name == name) {
                return Err(t.err(format!(
                    "a body called '{name}' already exists; body names must be unique"
                )));
            }
            if n > MAX_PARTICLES - count {
                return Err(t.err(format!(
                    "the scene would have more than {MAX_PARTICLES} particles"
                )));
            }
            bodies.push(BodyInfo {
                name: name.to_string(),
                first: count,
                count: n,
                grid,
            });
            count += n;
            Ok(count - n)
        };
    let mut ropes = Vec::new();
    for (k, t) in root.tables("ropes")?.iter().enumerate() {
        let r = rope(t, k)?;
        add_body(t, &r.name, r.segments + 1, None)?;
        ropes.push(r);
        locs.ropes.push(t.loc());
    }
    let mut cloths = Vec::new();
    for (k, t) in root.tables("cloths")?.iter().enumerate() {
        let c = cloth(t, k)?;
        add_body(t, &c.name, c.width * c.height, Some((c.width, c.height)))?;
        cloths.push(c);
        locs.cloths.push(t.loc());
    }

    // Soft bodies and hair come after the cloths (soft.rs); limits of every body's springs.
    let dir = source.as_deref().and_then(Path::parent);
    let mut soft = crate::soft_parse::parse(&root, dir, &colliders.0, &mut add_body)?;
    let names: Vec<String> = ropes
        .iter()
        .map(|r: &sprung::RopeDesc| r.name.clone())
        .chain(cloths.iter().map(|c: &sprung::ClothDesc| c.name.clone()))
        .collect();
    crate::soft::rope_and_cloth_limits(&root, &names, &mut soft.limits)?;
    let all_names: Vec<String> = names
        .iter()
        .cloned()
        .chain(soft.soft_bodies.iter().map(|b| b.name().to_string()))
        .chain(soft.hair.iter().map(|h| h.desc.name.clone()))
        .collect();
    let compliance = crate::xpbd::compliances(&root, &all_names)?;
    let mut springs = Vec::new();
    for t in root.tables("springs")? {
        springs.push(spring(&t, count)?);
        locs.springs.push(t.loc());
    }
    let mut forces = Vec::new();
    for t in root.tables("forces")? {
        forces.push(parse_force(&t, count, &bodies)?);
        locs.forces.push(t.loc());
    }
    let mut events = Vec::new();
    let mut explosions = Vec::new();
    for t in root.tables("events")? {
        if crate::physics::is_explosion(&t) {
            explosions.push(crate::physics::explosion(&t)?);
            locs.explosions.push(t.loc());
            continue;
        }
        events.push(parse_event(&t, count, &bodies)?);
        locs.events.push(t.loc());
    }
    let contact = crate::contact::parse(&root, colliders, count, &bodies)?;
    let rigid_clusters = crate::rigid::parse(&root, count, &bodies)?;
    Ok(Scene {
        soft,
        compliance,
        contact,
        rigid_clusters,
        name,
        source,
        simulation,
        particles,
        charges,
        springs,
        ropes,
        cloths,
        forces,
        events,
        explosions,
        origin: origin.to_string(),
        locs,
    })
}

/// `duration / dt` as a whole number of steps: rounded when within rounding of an
/// integer, else rounded up (the run covers at least `duration`).
fn steps_for(duration: f64, dt: f64) -> Option<u64> {
    let n = duration / dt;
    let r = n.round();
    let steps = if (n - r).abs() <= 1e-9 * n.max(1.0) {
        r
    } else {
        n.ceil()
    };
    (steps.is_finite() && steps <= MAX_STEPS as f64).then_some((steps as u64).max(1))
}

fn simulation(t: &Table, locs: &mut Locs) -> Res<Simulation> {
    t.check_keys(&SIM_KEYS)?;
    locs.simulation = t.loc();
    // `solver` is another name for `integrator` (XPBD is a solver more than an integrator).
    let item = match (t.opt("integrator"), t.opt("solver")) {
        (Some(_), Some(s)) => return Err(s.err("give either integrator or solver, not both")),
        (Some(i), None) | (None, Some(i)) => i,
        (None, None) => t.req("integrator")?,
    };
    let integrator = item.choice::<IntegratorKind>()?;
    let xpbd = crate::xpbd::settings(t, integrator)?;
    let dt_item = t.req("dt")?;
    let dt = dt_item.positive()?;
    locs.dt = dt_item.loc();
    let steps = match (t.opt("duration"), t.opt("steps")) {
        (Some(_), Some(s)) => return Err(s.err("give either duration or steps, not both")),
        (None, None) => {
            return Err(t.err("missing key 'duration' or 'steps' in simulation (give exactly one: seconds, or a number of steps)"));
        }
        (Some(d), None) => {
            let duration = d.positive()?;
            steps_for(duration, dt)
                .ok_or_else(|| d.err(format!("duration / dt gives more than {MAX_STEPS} steps")))?
        }
        (None, Some(s)) => {
            let n = s.count(1)? as u64;
            if n > MAX_STEPS {
                return Err(s.err(format!(
                    "at most {MAX_STEPS} steps are supported, found {n}"
                )));
            }
            n
        }
    };
    let record_every = t.or("record_every", 1, |i| i.count(1))? as u64;
    let precision = t.or("precision", Precision::F64, Item::choice::<Precision>)?;
    let damping = match t.opt("damping") {
        None => VelocityDamping::None,
        Some(d) => {
            locs.damping = d.loc();
            let d = d.table()?;
            d.check_keys(&["drag", "model"])?;
            let model = d.or("model", "exact", |i| {
                i.one_of("damping model", &VelocityDamping::MODELS)
            })?;
            let drag = d.req("drag")?;
            let damping = VelocityDamping::from_name(model, drag.number()?)
                .map_err(|e| drag.err(core_message(&e)))?;
            if let VelocityDamping::Linear(c) = linear_too_strong(damping, dt) {
                return Err(drag.err(format!(
                    "the linear model v ← v·(1 − dt·drag) needs dt·drag <= 1, here {}; use model = \"exact\"",
                    c * dt
                )));
            }
            damping
        }
    };
    let energy_tracking = t.or("energy", true, |i| {
        Ok(i.one_of("energy setting", &ENERGY_NAMES)? == "on")
    })?;
    Ok(Simulation {
        integrator,
        xpbd,
        dt,
        steps,
        record_every,
        precision,
        damping,
        energy_tracking,
    })
}

/// `damping` when it is linear with dt·drag > 1 (the factor would clamp to 0), else `VelocityDamping::None`.
fn linear_too_strong(damping: VelocityDamping, dt: f64) -> VelocityDamping {
    match damping {
        VelocityDamping::Linear(c) if c * dt > 1.0 => damping,
        _ => VelocityDamping::None,
    }
}

fn particle(t: &Table) -> Res<Particle> {
    t.check_keys(&PARTICLE_KEYS)?;
    Ok(Particle {
        x: t.get("x", Item::vec3)?,
        v: t.or("v", [0.0; 3], Item::vec3)?,
        mass: t.get("mass", Item::positive)?,
        radius: t.or("radius", DEFAULT_RADIUS, Item::non_negative)?,
        pinned: t.or("pinned", false, Item::bool)?,
    })
}

fn spring(t: &Table, count: usize) -> Res<SpringSpec> {
    t.check_keys(&SPRING_KEYS)?;
    let a = t.get("a", |i| particle_index(i, count))?;
    let b = t.get("b", |i| {
        let b = particle_index(i, count)?;
        if b == a {
            Err(i.err(format!("a spring cannot join particle {a} to itself")))
        } else {
            Ok(b)
        }
    })?;
    Ok(SpringSpec {
        a,
        b,
        params: SpringParams::new(
            t.get("stiffness", Item::non_negative)?,
            t.or("damping", 0.0, Item::non_negative)?,
        ),
        rest_length: t.maybe("rest_length", Item::non_negative)?,
        compliance: crate::xpbd::compliance_of(t)?,
    })
}
