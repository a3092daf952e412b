//! The XPBD keys: `substeps`, `iterations` and `tethers` in `[simulation]` (only with
//! `integrator = "xpbd"`, also spelt `solver = "xpbd"`), and a `compliance` (m/N) per spring
//! family of ropes and cloths, which overrides α = 1/k under XPBD (explicit integrators
//! ignore it and use the stiffness).

use sprung::{IntegratorKind, Model, Real, SpringFamily, XpbdSettings};

use crate::reader::{Item, Res, Table};

/// The `[simulation]` keys of the XPBD solver.
pub(crate) const SIM_KEYS: [&str; 4] = ["substeps", "iterations", "tethers", "chains"];

/// Most substeps or iterations a scene may ask for.
pub const MAX_SUBSTEPS: usize = 10_000;

/// The compliance of one family of one body.
#[derive(Clone, Debug, PartialEq)]
pub struct ComplianceSpec {
    /// The body's name.
    pub body: String,
    /// The family.
    pub family: SpringFamily,
    /// Compliance α, m/N (0: inextensible).
    pub compliance: f64,
}

/// `substeps`, `iterations`, `tethers`, `chains` of `[simulation]` (errors when given for another
/// integrator).
pub(crate) fn settings(t: &Table, integrator: IntegratorKind) -> Res<XpbdSettings> {
    if integrator != IntegratorKind::Xpbd
        && let Some(key) = SIM_KEYS.iter().find(|k| t.has(k))
    {
        let item = t.req(key)?;
        return Err(item.err(format!(
            "'{key}' is a setting of the xpbd solver; the scene's integrator is '{integrator}' (set integrator = \"xpbd\" or remove it)"
        )));
    }
    let bounded = |i: &Item| -> Res<u32> {
        let n = i.count(1)?;
        if n > MAX_SUBSTEPS {
            return Err(i.err(format!("must be at most {MAX_SUBSTEPS}, found {n}")));
        }
        Ok(n as u32)
    };
    Ok(XpbdSettings {
        substeps: t.or("substeps", 1, bounded)?,
        iterations: t.or("iterations", 1, bounded)?,
        tethers: t.or("tethers", false, Item::bool)?,
        chains: t.or("chains", false, Item::bool)?,
        compliance: Vec::new(),
    })
}

/// The `compliance` of a family table (or of a rope's top level), if given.
pub(crate) fn compliance_of(t: &Table) -> Res<Option<f64>> {
    t.maybe("compliance", Item::non_negative)
}

/// The compliances written in the family tables of every body (`structural`, `shear`,
/// `bending`; a rope's top level for its neighbour springs), `names` the bodies' names in
/// the order ropes, cloths, soft bodies, hair.
pub(crate) fn compliances(root: &Table, names: &[String]) -> Res<Vec<ComplianceSpec>> {
    let mut out = Vec::new();
    let mut tables = Vec::new();
    for key in ["ropes", "cloths", "soft_bodies", "hair"] {
        tables.extend(root.tables(key)?);
    }
    let families = [
        ("structural", SpringFamily::Structural),
        ("shear", SpringFamily::Shear),
        ("bending", SpringFamily::Bending),
    ];
    for (t, name) in tables.iter().zip(names) {
        let mut push = |family, c: Option<f64>| {
            if let Some(compliance) = c {
                out.push(ComplianceSpec {
                    body: name.clone(),
                    family,
                    compliance,
                });
            }
        };
        if t.path.starts_with("ropes") {
            push(SpringFamily::Structural, compliance_of(t)?);
        }
        for (key, family) in families {
            if let Some(f) = t.opt(key)
                && let Ok(f) = f.table()
            {
                push(family, compliance_of(&f)?);
            }
        }
    }
    Ok(out)
}

/// The solver settings for `model`: those of `[simulation]` with the compliance of each
/// spring that a body family or a `[[springs]]` entry (`springs`: model springs 0.., in
/// order) sets (none: 1/k).
pub(crate) fn for_model<R: Real>(
    base: &XpbdSettings,
    specs: &[ComplianceSpec],
    springs: &[Option<f64>],
    model: &Model<R>,
) -> XpbdSettings {
    let mut s = base.clone();
    if specs.is_empty() && springs.iter().all(Option::is_none) {
        return s;
    }
    s.compliance = vec![None; model.springs.len()];
    s.compliance[..springs.len()].copy_from_slice(springs);
    for spec in specs {
        let Some(body) = model.body(&spec.body) else {
            continue;
        };
        for k in body.springs.clone() {
            if model.springs.family[k] == spec.family {
                s.compliance[k] = Some(spec.compliance);
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use crate::Scene;

    const ROPE: &str = r#"
[simulation]
solver = "xpbd"
dt = 0.0166
steps = 60
substeps = 8
iterations = 2
tethers = true
chains = true

[[ropes]]
start = [0, 0, 0]
end = [1, 0, 0]
segments = 4
particle_mass = 0.1
stiffness = 100.0
compliance = 0.0
bending = { stiffness = 10.0, compliance = 0.5 }
pin = ["start"]
"#;

    #[test]
    fn the_xpbd_keys_reach_the_solver() {
        let scene = Scene::from_str(ROPE, "rope.toml").unwrap();
        assert_eq!(scene.simulation.integrator, sprung::IntegratorKind::Xpbd);
        assert_eq!(
            (
                scene.simulation.xpbd.substeps,
                scene.simulation.xpbd.iterations
            ),
            (8, 2)
        );
        assert!(scene.simulation.xpbd.tethers);
        assert!(scene.simulation.xpbd.chains);
        let w = scene.build::<f64>().unwrap();
        // The rope's four neighbour springs are one chain.
        assert_eq!(w.xpbd_chain_constraints(), 4);
        let model = w.model();
        let s = super::for_model(&scene.simulation.xpbd, &scene.compliance, &[], model);
        // 4 neighbour springs at 0, then 3 bending ones at 0.5.
        assert_eq!(
            s.compliance,
            [[Some(0.0); 4].as_slice(), &[Some(0.5); 3]].concat()
        );
    }

    #[test]
    fn xpbd_keys_for_another_integrator_are_an_error() {
        let text = ROPE.replace("solver = \"xpbd\"", "integrator = \"leapfrog\"");
        let e = Scene::from_str(&text, "rope.toml").unwrap_err().to_string();
        assert!(
            e.contains(
                "'substeps' is a setting of the xpbd solver; the scene's integrator is 'leapfrog'"
            ),
            "{e}"
        );
        let text = ROPE.replace(
            "solver = \"xpbd\"",
            "solver = \"xpbd\"\nintegrator = \"xpbd\"",
        );
        let e = Scene::from_str(&text, "rope.toml").unwrap_err().to_string();
        assert!(
            e.contains("give either integrator or solver, not both"),
            "{e}"
        );
        let text = ROPE.replace("substeps = 8", "substeps = 0");
        let e = Scene::from_str(&text, "rope.toml").unwrap_err().to_string();
        assert!(e.contains("simulation.substeps"), "{e}");
    }
}
