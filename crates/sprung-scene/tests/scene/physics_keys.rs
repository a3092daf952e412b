//! The keys of the physical forces (nbody, wind, buoyancy, electric, magnetic, air_drag),
//! explosions and particle charges are checked like the core's: a bad value gives the file,
//! line:column, the key, what was expected and what is allowed.

use crate::common::{base, err, has, line_of, parse, with};
use sprung_scene::ForceSpec;

/// `base()` with one more `[[forces]]` (or other) block at the end.
fn plus(block: &str) -> String {
    format!("{}\n{block}\n", base())
}

#[test]
fn every_new_force_parses_with_its_defaults_and_builds() {
    let text = plus(
        r#"
[[forces]]
type = "nbody"
[[forces]]
type = "wind"
velocity = [3, 0, 0]
[[forces]]
type = "buoyancy"
[[forces]]
type = "electric"
E = [0, 1, 0]
coulomb = { softening = 0.01, method = "barnes_hut" }
[[forces]]
type = "magnetic"
B = [0, 0, 1]
dipoles = [{ position = [0, 5, 0], moment = [0, 1, 0] }]
[[forces]]
type = "air_drag"
[[events]]
type = "explosion"
time = 0.01
centre = [0, 0, 0]
speed = 10
strength = 0.1
"#,
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.forces.len(), 7);
    assert!(
        matches!(s.forces[1], ForceSpec::NBody(p) if p.constant == 6.674_30e-11 && p.softening == 0.0)
    );
    assert!(
        matches!(&s.forces[4], ForceSpec::Electric(e) if e.coulomb.is_some_and(|c| c.constant == 8.987_551_792_3e9))
    );
    assert_eq!(s.explosions.len(), 1);
    assert!(s.events.is_empty());
    assert_eq!(s.explosions[0].min_radius, 0.1);
    let summary = s.summary();
    has(
        &summary,
        &[
            "nbody gravity",
            "wind [3, 0, 0] m/s",
            "buoyancy",
            "coulomb",
            "magnetic B = [0, 0, 1] T, 1 dipoles",
            "air_drag",
            "explosion at [0, 0, 0]",
        ],
    );
    let mut w = s.build::<f64>().unwrap();
    w.step_n(20).unwrap();
    s.build::<f32>().unwrap().step_n(20).unwrap();
}

#[test]
fn charge_is_a_number_and_reaches_the_model() {
    let text = with(
        "x = [1, 0, 0]\nmass = 1",
        "x = [1, 0, 0]\nmass = 1\ncharge = -2.5",
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.charges, vec![0.0, -2.5]);
    assert_eq!(s.build::<f64>().unwrap().model().charge[1], -2.5);
    assert!(s.summary().contains("charged particles: 1"));
    let text = with(
        "x = [1, 0, 0]\nmass = 1",
        "x = [1, 0, 0]\nmass = 1\ncharge = \"lots\"",
    );
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:10: particles[1].charge: expected a number, found a string",
            line_of(&text, "charge")
        )],
    );
    has(
        &err(&with("mass = 1\npinned", "mass = 1\nchrage = 1\npinned")),
        &[
            "unknown key 'chrage'",
            "allowed keys: x, v, mass, radius, pinned, charge",
            "did you mean 'charge'?",
        ],
    );
}

#[test]
fn unknown_force_types_list_the_new_ones() {
    has(
        &err(&plus("[[forces]]\ntype = \"magnetc\"")),
        &[
            "forces[1].type: unknown force type 'magnetc'; expected one of: gravity, drag, control, nbody, wind, buoyancy, electric, magnetic, air_drag",
            "(did you mean 'magnetic'?)",
        ],
    );
}

#[test]
fn nbody_keys_are_checked() {
    let text = plus("[[forces]]\ntype = \"nbody\"\nmethod = \"barnes-hut\"");
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:10: forces[1].method: unknown method 'barnes-hut'; expected one of: direct, barnes_hut (did you mean 'barnes_hut'?)",
            line_of(&text, "method =")
        )],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"nbody\"\nmethod = \"barnes_hut\"\ntheta = 1.5",
        )),
        &["forces[1].theta: must be in [0, 1] (0: exact, 0.5: usual), found 1.5"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"nbody\"\ntheta = 0.5")),
        &[
            "forces[1].theta: theta is the Barnes–Hut opening angle: give it with method = \"barnes_hut\"",
        ],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"nbody\"\nG = -1")),
        &["forces[1].G: must be a positive number (> 0), found -1"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"nbody\"\nsoftening = -0.1")),
        &["forces[1].softening: must be a number >= 0, found -0.1"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"nbody\"\ng = 1")),
        &[
            "forces[1].g: unknown key 'g' in forces[1]; allowed keys: type, G, softening, method, theta",
            "did you mean 'G'?",
        ],
    );
}

#[test]
fn wind_keys_are_checked() {
    has(
        &err(&plus("[[forces]]\ntype = \"wind\"")),
        &["forces[1]: wind needs velocity = [vx, vy, vz] (m/s), keyframes or gusts"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"wind\"\nvelocity = [1, 2]")),
        &["forces[1].velocity: expected 3 numbers [x, y, z], found 2 element(s)"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\nkeyframes = [[0, 1, 0, 0], [0, 2, 0, 0]]",
        )),
        &["forces[1].keyframes[1]: keyframe times must increase strictly; 0 follows 0"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\nkeyframes = [[0, 1, 0]]",
        )),
        &["forces[1].keyframes[0]: expected 4 numbers [t, vx, vy, vz], found 3 element(s)"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\ngusts = [{ frequency = 1 }]",
        )),
        &["forces[1].gusts[0].amplitude: missing key 'amplitude' in forces[1].gusts[0]"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\ngusts = [{ amplitude = [1, 0, 0], frequency = 1, phaze = 1 }]",
        )),
        &[
            "unknown key 'phaze' in forces[1].gusts[0]; allowed keys: amplitude, frequency, phase",
            "did you mean 'phase'?",
        ],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\nvelocity = [1, 0, 0]\ndensity = 0",
        )),
        &["forces[1].density: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"wind\"\nvelocity = [1, 0, 0]\nparticle_area = -1",
        )),
        &["forces[1].particle_area: must be a number >= 0, found -1"],
    );
}

#[test]
fn buoyancy_keys_are_checked() {
    has(
        &err(&plus("[[forces]]\ntype = \"buoyancy\"\ng = [0, 0, 0]")),
        &["forces[1].g: must be non-zero: it says which way is up"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"buoyancy\"\ndensity = -1000")),
        &["forces[1].density: must be a positive number (> 0), found -1000"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"buoyancy\"\ndrag = -1")),
        &["forces[1].drag: must be a number >= 0, found -1"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"buoyancy\"\nsurface = \"top\"")),
        &["forces[1].surface: expected a number, found a string"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"buoyancy\"\nlevel = 1")),
        &["unknown key 'level' in forces[1]; allowed keys: type, surface, density, g, drag"],
    );
}

#[test]
fn electric_and_magnetic_keys_are_checked() {
    has(
        &err(&plus("[[forces]]\ntype = \"electric\"")),
        &["forces[1]: electric needs E = [Ex, Ey, Ez] (V/m) or coulomb = { .. } (or both)"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"electric\"\nE = 1")),
        &["forces[1].E: expected 3 numbers [x, y, z], found an integer"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"electric\"\ncoulomb = { k = 1, method = \"tree\" }",
        )),
        &["forces[1].coulomb.method: unknown method 'tree'; expected one of: direct, barnes_hut"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"electric\"\ncoulomb = { k = 0 }",
        )),
        &["forces[1].coulomb.k: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"electric\"\ncoulomb = { eps = 0 }",
        )),
        &["unknown key 'eps' in forces[1].coulomb; allowed keys: k, softening, method, theta"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"electric\"\ncoulomb = 3")),
        &["forces[1].coulomb: expected a table, found an integer"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"magnetic\"")),
        &[
            "forces[1]: magnetic needs B = [Bx, By, Bz] (tesla) or dipoles = [{ position, moment }, ..]",
        ],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"magnetic\"\ndipoles = [{ position = [0, 0, 0] }]",
        )),
        &["forces[1].dipoles[0].moment: missing key 'moment' in forces[1].dipoles[0]"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"magnetic\"\nB = [0, 0, \"1\"]")),
        &["forces[1].B[2]: expected a number, found a string"],
    );
}

#[test]
fn air_drag_keys_are_checked() {
    has(
        &err(&plus("[[forces]]\ntype = \"air_drag\"\narea = 0")),
        &["forces[1].area: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&plus(
            "[[forces]]\ntype = \"air_drag\"\ndrag_coefficient = -0.5",
        )),
        &["forces[1].drag_coefficient: must be a positive number (> 0), found -0.5"],
    );
    has(
        &err(&plus("[[forces]]\ntype = \"air_drag\"\ncd = 1")),
        &["unknown key 'cd' in forces[1]; allowed keys: type, density, drag_coefficient, area"],
    );
}

#[test]
fn explosion_keys_are_checked() {
    let ok = "[[events]]\ntype = \"explosion\"\ntime = 0.5\ncentre = [0, 0, 0]\nspeed = 10\nstrength = 1";
    parse(&plus(ok)).unwrap();
    let text = plus(&ok.replace("speed = 10", "speed = 0"));
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:9: events[0].speed: must be a positive number (> 0), found 0",
            line_of(&text, "speed =")
        )],
    );
    has(
        &err(&plus(&ok.replace("centre = [0, 0, 0]\n", ""))),
        &["events[0].centre: missing key 'centre' in events[0]"],
    );
    has(
        &err(&plus(&format!("{ok}\nmin_radius = 0"))),
        &["events[0].min_radius: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&plus(&format!("{ok}\nshell_width = -1"))),
        &["events[0].shell_width: must be a number >= 0, found -1"],
    );
    has(
        &err(&plus(&ok.replace("time = 0.5", "time = -1"))),
        &["events[0].time: must be a number >= 0, found -1"],
    );
    has(
        &err(&plus(&ok.replace("strength = 1", "strength = -1"))),
        &["events[0].strength: must be a number >= 0, found -1"],
    );
    has(
        &err(&plus(&format!("{ok}\nparticles = [0]"))),
        &[
            "unknown key 'particles' in events[0]; allowed keys: type, time, centre, speed, strength, shell_width, min_radius",
        ],
    );
    has(
        &err(&plus(&ok.replace("centre", "center"))),
        &["unknown key 'center'", "did you mean 'centre'?"],
    );
    has(
        &err(&plus("[[events]]\ntype = \"explode\"\ntime = 1")),
        &[
            "events[0].type: unknown event type 'explode'; expected one of: impulse, teleport, explosion",
        ],
    );
}

#[test]
fn boris_is_an_integrator_name() {
    let s = parse(&with("integrator = \"leapfrog\"", "integrator = \"boris\"")).unwrap();
    assert_eq!(s.simulation.integrator, sprung::IntegratorKind::Boris);
    has(
        &err(&with("integrator = \"leapfrog\"", "integrator = \"bors\"")),
        &[
            "euler, symplectic_euler, leapfrog, velocity_verlet, verlet, rk4, boris",
            "did you mean 'boris'?",
        ],
    );
}
