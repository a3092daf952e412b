//! The physical `[[forces]]` (nbody, wind, buoyancy, electric, magnetic, air_drag) and
//! `[[events]]` of type `explosion` (physics.md §4): their tables, checks and summaries.

use sprung::forces::{
    AirDrag, Buoyancy, CoulombParams, Electric, ElectricParams, Force, Gust, Magnetic,
    MagneticDipole, NBodyGravity, NBodyMethod, NBodyParams, Wind, WindParams,
};
use sprung::{Explosion, Real};

use crate::format::ForceSpec;
use crate::reader::{Item, Res, Table};
use crate::values::EARTH_G;

/// `type` plus the other allowed keys.
fn keys<'k>(extra: &[&'k str]) -> Vec<&'k str> {
    let mut k = vec!["type"];
    k.extend_from_slice(extra);
    k
}

/// `method` (and `theta` with barnes_hut) of an nbody force or a coulomb table.
fn method(t: &Table) -> Res<NBodyMethod> {
    let name = t.or("method", "direct", |i| {
        i.one_of("method", &NBodyMethod::NAMES)
    })?;
    if name == "direct" {
        if let Some(th) = t.opt("theta") {
            return Err(th.err(
                "theta is the Barnes–Hut opening angle: give it with method = \"barnes_hut\"",
            ));
        }
        return Ok(NBodyMethod::Direct);
    }
    let theta = t.or("theta", NBodyMethod::DEFAULT_THETA, |i| {
        let th = i.number()?;
        if (0.0..=1.0).contains(&th) {
            Ok(th)
        } else {
            Err(i.err(format!(
                "must be in [0, 1] (0: exact, 0.5: usual), found {th}"
            )))
        }
    })?;
    Ok(NBodyMethod::BarnesHut { theta })
}

/// A `[[forces]]` table of one of this file's types, or `None` for another type.
pub(crate) fn parse(ty: &str, t: &Table) -> Res<Option<ForceSpec>> {
    let spec = match ty {
        "nbody" => {
            t.check_keys(&keys(&["G", "softening", "method", "theta"]))?;
            ForceSpec::NBody(NBodyParams {
                constant: t.or("G", NBodyParams::G, Item::positive)?,
                softening: t.or("softening", 0.0, Item::non_negative)?,
                method: method(t)?,
            })
        }
        "wind" => wind(t)?,
        "buoyancy" => {
            t.check_keys(&keys(&["surface", "density", "g", "drag"]))?;
            let g = t.or("g", EARTH_G, |i| {
                let g = i.vec3()?;
                if g == [0.0; 3] {
                    Err(i.err("must be non-zero: it says which way is up"))
                } else {
                    Ok(g)
                }
            })?;
            ForceSpec::Buoyancy(Buoyancy {
                surface: t.or("surface", 0.0, Item::number)?,
                density: t.or("density", 1000.0, Item::positive)?,
                g,
                drag: t.or("drag", 0.0, Item::non_negative)?,
            })
        }
        "electric" => {
            t.check_keys(&keys(&["E", "coulomb"]))?;
            let coulomb = match t.opt("coulomb") {
                None => None,
                Some(c) => {
                    let c = c.table()?;
                    c.check_keys(&["k", "softening", "method", "theta"])?;
                    Some(CoulombParams {
                        constant: c.or("k", CoulombParams::K_E, Item::positive)?,
                        softening: c.or("softening", 0.0, Item::non_negative)?,
                        method: method(&c)?,
                    })
                }
            };
            if !t.has("E") && coulomb.is_none() {
                return Err(
                    t.err("electric needs E = [Ex, Ey, Ez] (V/m) or coulomb = { .. } (or both)")
                );
            }
            ForceSpec::Electric(ElectricParams {
                field: t.or("E", [0.0; 3], Item::vec3)?,
                coulomb,
            })
        }
        "magnetic" => {
            t.check_keys(&keys(&["B", "dipoles"]))?;
            let mut dipoles = Vec::new();
            if let Some(d) = t.opt("dipoles") {
                for e in d.array()? {
                    let dt = e.table()?;
                    dt.check_keys(&["position", "moment"])?;
                    dipoles.push(MagneticDipole {
                        position: dt.get("position", Item::vec3)?,
                        moment: dt.get("moment", Item::vec3)?,
                    });
                }
            }
            if !t.has("B") && dipoles.is_empty() {
                return Err(t.err("magnetic needs B = [Bx, By, Bz] (tesla) or dipoles = [{ position, moment }, ..]"));
            }
            ForceSpec::Magnetic(Magnetic {
                field: t.or("B", [0.0; 3], Item::vec3)?,
                dipoles,
            })
        }
        "air_drag" => {
            t.check_keys(&keys(&["density", "drag_coefficient", "area"]))?;
            ForceSpec::AirDrag(AirDrag {
                density: t.or("density", AirDrag::AIR_DENSITY, Item::positive)?,
                drag_coefficient: t.or("drag_coefficient", AirDrag::SPHERE, Item::positive)?,
                area: t.maybe("area", Item::positive)?,
            })
        }
        _ => return Ok(None),
    };
    Ok(Some(spec))
}

fn wind(t: &Table) -> Res<ForceSpec> {
    t.check_keys(&keys(&[
        "velocity",
        "keyframes",
        "gusts",
        "density",
        "drag_coefficient",
        "particle_area",
    ]))?;
    let mut keyframes: Vec<(f64, [f64; 3])> = Vec::new();
    if let Some(k) = t.opt("keyframes") {
        for e in k.array()? {
            let [time, vx, vy, vz] = e.numbers::<4>("[t, vx, vy, vz]")?;
            if let Some(&(prev, _)) = keyframes.last().filter(|(prev, _)| time <= *prev) {
                return Err(e.err(format!(
                    "keyframe times must increase strictly; {time} follows {prev}"
                )));
            }
            keyframes.push((time, [vx, vy, vz]));
        }
        if keyframes.is_empty() {
            return Err(k.err("need at least one keyframe [t, vx, vy, vz]"));
        }
    }
    let mut gusts = Vec::new();
    if let Some(g) = t.opt("gusts") {
        for e in g.array()? {
            let gt = e.table()?;
            gt.check_keys(&["amplitude", "frequency", "phase"])?;
            gusts.push(Gust {
                amplitude: gt.get("amplitude", Item::vec3)?,
                frequency: gt.get("frequency", Item::non_negative)?,
                phase: gt.or("phase", 0.0, Item::number)?,
            });
        }
    }
    if !t.has("velocity") && keyframes.is_empty() && gusts.is_empty() {
        return Err(t.err("wind needs velocity = [vx, vy, vz] (m/s), keyframes or gusts"));
    }
    Ok(ForceSpec::Wind(WindParams {
        velocity: t.or("velocity", [0.0; 3], Item::vec3)?,
        keyframes,
        gusts,
        density: t.or("density", 1.2, Item::positive)?,
        drag_coefficient: t.or("drag_coefficient", 1.0, Item::positive)?,
        particle_area: t.maybe("particle_area", Item::non_negative)?,
    }))
}

/// Whether an `[[events]]` table is an explosion (`type = "explosion"`).
pub(crate) fn is_explosion(t: &Table) -> bool {
    t.opt("type")
        .is_some_and(|i| i.str().is_ok_and(|s| s == "explosion"))
}

/// An `[[events]]` table with `type = "explosion"`.
pub(crate) fn explosion(t: &Table) -> Res<Explosion> {
    t.check_keys(&keys(&[
        "time",
        "centre",
        "speed",
        "strength",
        "shell_width",
        "min_radius",
    ]))?;
    Ok(Explosion {
        centre: t.get("centre", Item::vec3)?,
        time: t.get("time", Item::non_negative)?,
        speed: t.get("speed", Item::positive)?,
        strength: t.get("strength", Item::non_negative)?,
        shell_width: t.or("shell_width", 0.0, Item::non_negative)?,
        min_radius: t.or("min_radius", Explosion::DEFAULT_MIN_RADIUS, Item::positive)?,
    })
}

fn v(a: [f64; 3]) -> String {
    format!("[{}, {}, {}]", a[0], a[1], a[2])
}

fn method_text(m: NBodyMethod) -> String {
    match m {
        NBodyMethod::Direct => "direct".into(),
        NBodyMethod::BarnesHut { theta } => format!("barnes_hut θ = {theta}"),
    }
}

/// One line about a force of this file, for `sprung check`; `None` for another force.
pub(crate) fn describe(f: &ForceSpec) -> Option<String> {
    Some(match f {
        ForceSpec::NBody(p) => {
            format!(
                "nbody gravity (G = {}, softening {} m, {})",
                p.constant,
                p.softening,
                method_text(p.method)
            )
        }
        ForceSpec::Wind(w) => {
            let mut s = format!(
                "wind {} m/s (ρ = {}, C = {}",
                v(w.velocity),
                w.density,
                w.drag_coefficient
            );
            if !w.keyframes.is_empty() {
                s += &format!(", {} keyframes", w.keyframes.len());
            }
            if !w.gusts.is_empty() {
                s += &format!(", {} gusts", w.gusts.len());
            }
            s + ")"
        }
        ForceSpec::Buoyancy(b) => format!(
            "buoyancy (fluid {} kg/m³ below {} m, drag {} N·s/m)",
            b.density, b.surface, b.drag
        ),
        ForceSpec::Electric(e) => {
            let mut s = format!("electric E = {} V/m", v(e.field));
            if let Some(c) = &e.coulomb {
                s += &format!(
                    ", coulomb (k = {}, softening {} m, {})",
                    c.constant,
                    c.softening,
                    method_text(c.method)
                );
            }
            s
        }
        ForceSpec::Magnetic(m) => {
            format!("magnetic B = {} T, {} dipoles", v(m.field), m.dipoles.len())
        }
        ForceSpec::AirDrag(a) => {
            let area = a.area.map_or("π r²".to_string(), |x| format!("{x} m²"));
            format!(
                "air_drag (ρ = {}, C_d = {}, area {area})",
                a.density, a.drag_coefficient
            )
        }
        _ => return None,
    })
}

/// One line about an explosion, for `sprung check`.
pub(crate) fn describe_explosion(e: &Explosion) -> String {
    format!(
        "t = {} s: explosion at {} (front {} m/s, strength {} N·s·m², shell {} m, r_min {} m)",
        e.time,
        v(e.centre),
        e.speed,
        e.strength,
        e.shell_width,
        e.min_radius
    )
}

/// The engine force of a force of this file (checked again by the engine); `None` for another.
pub(crate) fn build<R: Real>(f: &ForceSpec) -> Option<sprung::Result<Box<dyn Force<R>>>> {
    fn boxed<R: Real, F: Force<R> + 'static>(f: F) -> Box<dyn Force<R>> {
        Box::new(f)
    }
    Some(match f {
        ForceSpec::NBody(p) => NBodyGravity::<R>::new(*p).map(boxed),
        ForceSpec::Wind(w) => Wind::<R>::new(w.clone()).map(boxed),
        ForceSpec::Buoyancy(b) => b.validate().map(|()| boxed(b.clone())),
        ForceSpec::Electric(e) => Electric::<R>::new(*e).map(boxed),
        ForceSpec::Magnetic(m) => m.validate().map(|()| boxed(m.clone())),
        ForceSpec::AirDrag(a) => a.validate().map(|()| boxed(a.clone())),
        _ => return None,
    })
}
