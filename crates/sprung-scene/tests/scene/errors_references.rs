//! Bad references and names give a message naming the file, line:column, key and the
//! allowed values: springs, integrator/force/event/plane/pin/precision/damping names,
//! pins, bodies, keyframes, TOML syntax, unreadable files, engine errors.

use crate::common::{SIM, base, err, has, line_of, parse, with};
use sprung_scene::Scene;

#[test]
fn springs_that_name_missing_particles_say_how_many_there_are() {
    let mut text = SIM.to_string();
    for i in 0..5 {
        text += &format!("[[particles]]\nx = [{i}, 0, 0]\nmass = 1\n");
    }
    text += "[[springs]]\na = 0\nb = 1\nstiffness = 1\n[[springs]]\na = 1\nb = 2\nstiffness = 1\n";
    text += "[[springs]]\na = 3\nb = 7\nstiffness = 1\n";
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("springs[2].b"));
    assert_eq!((e.line, e.column), (Some(line_of(&text, "b = 7")), Some(5)));
    has(
        &e.to_string(),
        &["springs[2].b: particle 7 does not exist; the scene has 5 particles (0..=4)"],
    );
    // Rope and cloth particles count: the base scene has 12.
    has(
        &err(&with("b = 1\nstiffness = 10", "b = 12\nstiffness = 10")),
        &["springs[0].b: particle 12 does not exist; the scene has 12 particles (0..=11)"],
    );
    assert!(parse(&with("b = 1\nstiffness = 10", "b = 11\nstiffness = 10")).is_ok());
    has(
        &err(&with("a = 0\nb = 1", "a = 1\nb = 1")),
        &["springs[0].b: a spring cannot join particle 1 to itself"],
    );
    has(
        &err(&with("a = 0\nb = 1", "a = -1\nb = 1")),
        &["springs[0].a: must be an integer >= 0, found -1"],
    );
}

#[test]
fn unknown_names_list_the_allowed_values() {
    let text = with("\"leapfrog\"", "\"leapfrg\"");
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:14: simulation.integrator: unknown integrator 'leapfrg'; expected one of: euler, symplectic_euler, leapfrog, velocity_verlet, verlet, rk4",
            line_of(&text, "leapfrg")
        )],
    );
    has(
        &err(&with("\"gravity\"", "\"gravty\"")),
        &[
            "forces[0].type: unknown force type 'gravty'; expected one of: gravity, drag, control",
            "did you mean 'gravity'?",
        ],
    );
    has(
        &err(&format!(
            "{}[[events]]\ntype = \"kick\"\ntime = 1\n",
            base()
        )),
        &["events[0].type: unknown event type 'kick'; expected one of: impulse, teleport"],
    );
    has(
        &err(&with("plane = \"xy\"", "plane = \"yz\"")),
        &["cloths[0].plane: unknown plane 'yz'; expected one of: xz, xy"],
    );
    has(
        &err(&with(
            "stiffness = 100\n\n[[cloths]]",
            "stiffness = 100\npin = [\"middle\"]\n\n[[cloths]]",
        )),
        &["ropes[0].pin[0]: unknown pin 'middle'; expected one of: start, end"],
    );
    has(
        &err(&with("steps = 100", "steps = 100\nprecision = \"f16\"")),
        &["simulation.precision: unknown precision 'f16'; expected one of: f32, f64"],
    );
    has(
        &err(&with(
            "steps = 100",
            "steps = 100\ndamping = { drag = 0.1, model = \"cubic\" }",
        )),
        &[
            "simulation.damping.model: unknown damping model 'cubic'; expected one of: exact, linear",
        ],
    );
    has(
        &err(&with("structural", "pins = \"corner\"\nstructural")),
        &[
            "cloths[0].pins: unknown pin set 'corner'; expected one of: corners_first_row, first_row, corners",
        ],
    );
}

#[test]
fn damping_values_are_checked_by_the_engine_rules() {
    has(
        &err(&with(
            "steps = 100",
            "steps = 100\ndamping = { drag = 1.5 }",
        )),
        &[
            "simulation.damping.drag: the exact model loses the fraction `drag` of speed per second, so drag must be in [0, 1), got 1.5",
        ],
    );
    has(
        &err(&with(
            "steps = 100",
            "steps = 100\ndamping = { drag = 2000, model = \"linear\" }",
        )),
        &[
            "simulation.damping.drag: the linear model v ← v·(1 − dt·drag) needs dt·drag <= 1, here 2",
        ],
    );
    has(
        &err(&with(
            "steps = 100",
            "steps = 100\ndamping = { model = \"linear\" }",
        )),
        &["simulation.damping.drag: missing key 'drag' in simulation.damping"],
    );
    let s = parse(&with(
        "steps = 100",
        "steps = 100\ndamping = { drag = 0.5, model = \"linear\" }",
    ))
    .unwrap();
    assert_eq!(s.simulation.damping, sprung::VelocityDamping::Linear(0.5));
}

#[test]
fn pins_outside_the_grid_are_refused() {
    let text = with("structural", "pins = [[0, 0], [3, 0]]\nstructural");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("cloths[0].pins[1]"));
    has(
        &e.to_string(),
        &["cloths[0].pins[1]: pin (3, 0) is outside the 3 x 2 grid (i in 0..=2, j in 0..=1)"],
    );
    has(
        &err(&with("structural", "pins = [[0, 2]]\nstructural")),
        &["pin (0, 2) is outside the 3 x 2 grid"],
    );
    has(
        &err(&with("structural", "pins = [[0]]\nstructural")),
        &["cloths[0].pins[0]: expected a pin [i, j] (2 integers), found 1 element(s)"],
    );
    let s = parse(&with(
        "structural",
        "pins = [\"corners_first_row\", [1, 1]]\nstructural",
    ))
    .unwrap();
    assert_eq!(s.cloths[0].pins, vec![(0, 0), (2, 0), (1, 1)]);
}

#[test]
fn bodies_are_named_and_checked() {
    let control = "[[forces]]\ntype = \"control\"\nbody = \"flga\"\nforce = [0, 0, 1]\n";
    has(
        &err(&format!("{}{control}", base())),
        &["forces[1].body: unknown body 'flga'; expected one of: rope, flag"],
    );
    let ok = parse(&format!("{}{}", base(), control.replace("flga", "flag"))).unwrap();
    let sprung_scene::ForceSpec::Control { target, .. } = &ok.forces[1] else {
        panic!()
    };
    assert_eq!(target.particles, (6..12).collect::<Vec<u32>>());
    let local = "[[events]]\ntype = \"impulse\"\ntime = 0.05\nbody = \"flag\"\nindices = [[2, 1], 0]\nimpulse = [0, 0, 1]\n";
    let s = parse(&format!("{}{local}", base())).unwrap();
    assert_eq!(s.events[0].target.particles, vec![6 + 5, 6]);
    s.build::<f32>().unwrap().step_n(100).unwrap();
    has(
        &err(&format!(
            "{}{}",
            base(),
            local.replace("[[2, 1], 0]", "[[3, 1]]")
        )),
        &["events[0].indices[0]: [3, 1] is outside the 3 x 2 grid of cloth 'flag'"],
    );
    has(
        &err(&format!(
            "{}{}",
            base(),
            local.replace("flag", "rope").replace("[[2, 1], 0]", "[4]")
        )),
        &["events[0].indices[0]: index 4 is outside body 'rope', which has 4 particles (0..=3)"],
    );
    has(
        &err(&with("name = \"flag\"", "name = \"rope\"")),
        &["cloths[0]: a body called 'rope' already exists"],
    );
    has(
        &err(&format!(
            "{}[[forces]]\ntype = \"control\"\nforce = [0, 0, 1]\n",
            base()
        )),
        &["forces[1]: missing key 'particles' or 'body' in forces[1]"],
    );
    has(
        &err(&format!(
            "{}[[forces]]\ntype = \"control\"\nparticles = [1]\nbody = \"rope\"\nforce = [0, 0, 1]\n",
            base()
        )),
        &["forces[1].body: give either particles or body, not both"],
    );
    has(
        &err(&format!(
            "{}[[events]]\ntype = \"teleport\"\ntime = 1\nparticles = [20]\noffset = [0, 1, 0]\n",
            base()
        )),
        &[
            "events[0].particles[0]: particle 20 does not exist; the scene has 12 particles (0..=11)",
        ],
    );
    has(
        &err(&format!(
            "{}[[events]]\ntype = \"teleport\"\ntime = 1\nparticles = [1]\nimpulse = [0, 1, 0]\n",
            base()
        )),
        &[
            "events[0].impulse: unknown key 'impulse' in events[0]; allowed keys: type, time, particles, body, indices, offset",
        ],
    );
    // Default names.
    let s = parse(&with("name = \"rope\"\n", "").replace("name = \"flag\"\n", "")).unwrap();
    assert_eq!(
        (s.ropes[0].name.as_str(), s.cloths[0].name.as_str()),
        ("rope0", "cloth0")
    );
}

#[test]
fn keyframe_times_must_increase() {
    let force = "[[forces]]\ntype = \"control\"\nparticles = [1]\nkeyframes = [[0, 0, 0, 0], [1.0, 1, 0, 0], [1.0, 0, 0, 0]]\n";
    let text = format!("{}{force}", base());
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("forces[1].keyframes[2]"));
    has(
        &e.to_string(),
        &[
            &format!("bad.toml:{}:", line_of(&text, "keyframes")),
            "keyframe times must increase strictly; 1 follows 1",
        ],
    );
    has(
        &err(&format!(
            "{}{}",
            base(),
            force.replace("[1.0, 0, 0, 0]", "[2, 0, 0]")
        )),
        &["forces[1].keyframes[2]: expected 4 numbers [t, fx, fy, fz], found 3 element(s)"],
    );
    has(
        &err(&format!(
            "{}{}",
            base(),
            force.replace(
                "keyframes = [[0, 0, 0, 0], [1.0, 1, 0, 0], [1.0, 0, 0, 0]]",
                "keyframes = []"
            )
        )),
        &["forces[1].keyframes: need at least one keyframe"],
    );
    has(
        &err(&format!("{}{}force = [1, 0, 0]\n", base(), force)),
        &["give either force or keyframes, not both"],
    );
    has(
        &err(&format!("{}[[forces]]\ntype = \"drag\"\n", base())),
        &["forces[1]: drag needs linear > 0 or quadratic > 0"],
    );
}

#[test]
fn toml_syntax_errors_keep_the_line_and_column() {
    let text = "[simulation]\nintegrator = \"leapfrog\"\ndt = \nsteps = 3\n";
    let e = parse(text).unwrap_err();
    assert_eq!((e.line, e.column), (Some(3), Some(6)));
    assert_eq!(e.key, None);
    has(&e.to_string(), &["bad.toml:3:6: TOML syntax error: "]);
    let e = parse("a = 1\na = 2\n").unwrap_err();
    has(
        &e.to_string(),
        &["bad.toml:2:1: TOML syntax error: duplicate key"],
    );
    // Positions agree with the toml crate's own report.
    let toml_err = toml::de::DeTable::parse(text).unwrap_err().to_string();
    assert!(toml_err.contains("line 3, column 6"), "{toml_err}");
}

#[test]
fn unreadable_files_name_the_path() {
    let e = Scene::from_file(std::path::Path::new("no/such/scene.toml")).unwrap_err();
    assert_eq!(e.file, "no/such/scene.toml");
    has(
        &e.to_string(),
        &["no/such/scene.toml: cannot read the scene file: "],
    );
}

#[test]
fn engine_errors_come_back_at_the_body_they_are_about() {
    // Finite ends, but the particles in between overflow: the engine's finalize refuses them.
    let text = with(
        "start = [0, 2, 0]\nend = [1, 2, 0]",
        "start = [-1.7e308, 2, 0]\nend = [1.7e308, 2, 0]",
    );
    let scene = parse(&text).unwrap();
    let e = scene.build::<f64>().err().unwrap();
    assert_eq!(e.key.as_deref(), Some("ropes[0]"));
    assert_eq!(e.line, Some(line_of(&text, "[[ropes]]")));
    has(
        &e.to_string(),
        &["bad.toml:", "ropes[0]: particle ", "must be finite"],
    );
}

#[test]
fn errors_have_a_line_and_column_everywhere() {
    for text in [
        with("dt = 0.001", "dt = 0"),
        with("plane = \"xy\"", "u = [1, 0, 0]\nv = [2, 0, 0]"),
        with("segments = 3", "segments = 0"),
    ] {
        let e = parse(&text).unwrap_err();
        assert!(
            e.line.is_some() && e.column.is_some() && e.key.is_some(),
            "{e}"
        );
    }
    has(
        &err(&with("plane = \"xy\"", "u = [1, 0, 0]\nv = [2, 0, 0]")),
        &["cloths[0].v: u and v must not be parallel"],
    );
    has(
        &err(&with("plane = \"xy\"", "plane = \"xy\"\nu = [1, 0, 0]")),
        &["cloths[0].plane: give either plane or both u and v, not both"],
    );
    has(
        &err(&with("plane = \"xy\"", "u = [1, 0, 0]")),
        &["cloths[0].v: missing key 'v' in cloths[0]"],
    );
    has(
        &err(&with("end = [1, 2, 0]", "end = [0, 2, 0]")),
        &["ropes[0].end: the rope's end must differ from its start"],
    );
    has(
        &err(&with("width = 3", "width = 3000000")),
        &["cloths[0].width: must be at most 2000000"],
    );
    has(
        &err(&with(
            "width = 3\nheight = 2",
            "width = 2000\nheight = 2000",
        )),
        &["cloths[0]: a 2000 x 2000 cloth has more than 2000000 particles"],
    );
}
