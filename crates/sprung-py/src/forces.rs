//! Forces from Python: a `[[forces]]` table parsed by the scene crate's own parser (so every
//! key, default and check is the scene file's), then the engine force of that spec.

use sprung::forces::{AirDrag, Drag, Electric, Force, Gravity, NBodyGravity, Wind};
use sprung_scene::ForceSpec;

use crate::inner::PyReal;

/// The `[[forces]]` types the bindings build, in the order of `sprung_scene::FORCE_TYPES`.
/// `control` is built from particle indices (`World.add_force(sprung.Control(..))`), the
/// others from their scene tables. A unit test checks this against the scene crate's list.
pub const FORCE_TYPES: [&str; 9] = [
    "gravity", "drag", "control", "nbody", "wind", "buoyancy", "electric", "magnetic", "air_drag",
];

fn boxed<R: PyReal, F: Force<R> + 'static>(f: F) -> Box<dyn Force<R>> {
    Box::new(f)
}

/// The engine force of a parsed `[[forces]]` entry (checked again by the engine).
pub fn engine_force<R: PyReal>(spec: &ForceSpec) -> sprung::Result<Box<dyn Force<R>>> {
    #[allow(unreachable_patterns)] // a force type added to the scene crate later
    match spec {
        ForceSpec::Gravity { g } => Ok(boxed(Gravity::new(*g))),
        ForceSpec::Drag { linear, quadratic } => Ok(boxed(Drag::new(*linear, *quadratic))),
        ForceSpec::NBody(p) => NBodyGravity::<R>::new(*p).map(boxed),
        ForceSpec::Wind(w) => Wind::<R>::new(w.clone()).map(boxed),
        ForceSpec::Buoyancy(b) => b.validate().map(|()| boxed(b.clone())),
        ForceSpec::Electric(e) => Electric::<R>::new(*e).map(boxed),
        ForceSpec::Magnetic(m) => m.validate().map(|()| boxed(m.clone())),
        ForceSpec::AirDrag(a) => a.validate().map(|()| boxed::<R, AirDrag>(a.clone())),
        ForceSpec::Control { .. } => Err(sprung::Error::InvalidParameter {
            what: "control force".into(),
            message: "give it with sprung.Control(particles=..., force=... or keyframes=...)"
                .into(),
        }),
        other => Err(sprung::Error::InvalidParameter {
            what: "force".into(),
            message: format!(
                "the scene crate parses {other:?}, but sprung-py does not build it yet (add it to forces.rs)"
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::{FORCE_TYPES, engine_force};
    use crate::fragment::{Section, parse};

    /// A table of each type the bindings build (control is built from indices instead).
    fn sample(ty: &str) -> Option<&'static str> {
        Some(match ty {
            "gravity" => "type = \"gravity\"",
            "drag" => "type = \"drag\"\nlinear = 0.1",
            "nbody" => "type = \"nbody\"\nG = 1.0\nsoftening = 0.01",
            "wind" => "type = \"wind\"\nvelocity = [1, 0, 0]",
            "buoyancy" => "type = \"buoyancy\"",
            "electric" => "type = \"electric\"\nE = [0, 0, 1]",
            "magnetic" => "type = \"magnetic\"\nB = [0, 1, 0]",
            "air_drag" => "type = \"air_drag\"",
            _ => return None,
        })
    }

    #[test]
    fn every_scene_force_type_is_exposed() {
        let mut ours = FORCE_TYPES.to_vec();
        let mut scene = sprung_scene::FORCE_TYPES.to_vec();
        ours.sort_unstable();
        scene.sort_unstable();
        assert_eq!(
            ours, scene,
            "sprung-py's FORCE_TYPES must list every [[forces]] type of sprung_scene::FORCE_TYPES"
        );
    }

    #[test]
    fn every_exposed_type_builds_from_its_table() {
        for ty in FORCE_TYPES.iter().filter(|t| **t != "control") {
            let text = sample(ty).unwrap_or_else(|| panic!("no sample table for force type {ty}"));
            let table: toml::Table = toml::from_str(text).unwrap();
            let scene =
                parse(Section::Forces, table, "test").unwrap_or_else(|e| panic!("{ty}: {e}"));
            let spec = &scene.forces[0];
            assert!(
                engine_force::<f64>(spec).is_ok(),
                "{ty} does not build in f64"
            );
            assert!(
                engine_force::<f32>(spec).is_ok(),
                "{ty} does not build in f32"
            );
        }
    }
}
