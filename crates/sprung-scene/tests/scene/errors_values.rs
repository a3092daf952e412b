//! Bad values give a message naming the file, line:column, key, what was expected and
//! what was found: unknown keys, wrong types, wrong lengths, non-finite numbers, masses,
//! the simulation settings.

use crate::common::{base, err, has, line_of, parse, with};

#[test]
fn the_base_scene_is_valid() {
    let s = parse(&base()).unwrap();
    assert_eq!(s.particle_count(), 2 + 4 + 6);
    s.build::<f64>().unwrap();
}

#[test]
fn unknown_key_names_the_key_and_the_allowed_keys() {
    let text = with(
        "stiffness = 100\n\n[[cloths]]",
        "stifness = 100\n\n[[cloths]]",
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("ropes[0].stifness"));
    assert_eq!(
        (e.line, e.column),
        (Some(line_of(&text, "stifness")), Some(1))
    );
    has(
        &e.to_string(),
        &[
            &format!(
                "bad.toml:{}:1: ropes[0].stifness: ",
                line_of(&text, "stifness")
            ),
            "unknown key 'stifness' in ropes[0]; allowed keys: name, start, end, segments, particle_mass, radius, stiffness, damping, bending, pin",
            "did you mean 'stiffness'?",
        ],
    );
    has(
        &err(&format!("colour = 1\n{}", base())),
        &[
            "bad.toml:1:1: colour: unknown key 'colour' in the top level; allowed keys: name, simulation, particles",
        ],
    );
    has(
        &err(&with("steps = 100", "steps = 100\nsubstep = 2")),
        &[
            "simulation.substep: unknown key 'substep' in simulation; allowed keys: integrator, dt, duration, steps, record_every, precision, damping",
        ],
    );
    has(
        &err(&with(
            "{ stiffness = 100 }",
            "{ stiffness = 100, dampnig = 1 }",
        )),
        &[
            "cloths[0].structural.dampnig: unknown key 'dampnig' in cloths[0].structural; allowed keys: stiffness, damping",
        ],
    );
    has(
        &err(&with("mass = 1\npinned", "mass = 1\nmas = 2\npinned")),
        &[
            "particles[0].mas: unknown key 'mas'",
            "allowed keys: x, v, mass, radius, pinned",
        ],
    );
}

#[test]
fn wrong_types_say_what_was_expected_and_found() {
    let text = with("dt = 0.001", "dt = \"fast\"");
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:6: simulation.dt: expected a number, found a string",
            line_of(&text, "dt =")
        )],
    );
    has(
        &err(&with("pinned = true", "pinned = 1")),
        &["particles[0].pinned: expected a boolean (true or false), found an integer"],
    );
    has(
        &err(&with("segments = 3", "segments = 3.0")),
        &["ropes[0].segments: expected an integer, found a float"],
    );
    has(
        &err(&with("name = \"rope\"", "name = 3")),
        &["ropes[0].name: expected a string, found an integer"],
    );
    has(
        &err("simulation = 3\n"),
        &["bad.toml:1:14: simulation: expected a table, found an integer"],
    );
    has(
        &err(&with("x = [1, 0, 0]", "x = [1, \"0\", 0]")),
        &["particles[1].x[1]: expected a number, found a string"],
    );
}

#[test]
fn integers_are_accepted_where_numbers_are_expected() {
    let s = parse(&with("dt = 0.001", "dt = 1")).unwrap();
    assert_eq!(s.simulation.dt, 1.0);
    assert_eq!(s.particles[1].x, [1.0, 0.0, 0.0]);
    assert_eq!(s.springs[0].params.stiffness, 10.0);
    let s = parse(&with("stiffness = 10", "stiffness = 0x10")).unwrap();
    assert_eq!(s.springs[0].params.stiffness, 16.0);
}

#[test]
fn arrays_of_the_wrong_length_say_the_shape() {
    has(
        &err(&with("x = [1, 0, 0]", "x = [1, 0]")),
        &["particles[1].x: expected 3 numbers [x, y, z], found 2 element(s)"],
    );
    has(
        &err(&with("start = [0, 2, 0]", "start = 0")),
        &["ropes[0].start: expected 3 numbers [x, y, z], found an integer"],
    );
    has(
        &err(&with(
            "type = \"gravity\"",
            "type = \"gravity\"\ng = [0, -9.81, 0, 1]",
        )),
        &["forces[0].g: expected 3 numbers [x, y, z], found 4 element(s)"],
    );
}

#[test]
fn non_finite_numbers_are_refused() {
    has(
        &err(&with("x = [1, 0, 0]", "x = [nan, 0, 0]")),
        &["particles[1].x[0]: must be a finite number, found nan"],
    );
    has(
        &err(&with("stiffness = 10", "stiffness = inf")),
        &["springs[0].stiffness: must be a finite number, found inf"],
    );
    has(
        &err(&with("dt = 0.001", "dt = 1e999")),
        &["simulation.dt: must be a finite number, found 1e999"],
    );
    has(
        &err(&with("steps = 100", "steps = 99999999999999999999")),
        &["simulation.steps: the integer 99999999999999999999 is too large"],
    );
}

#[test]
fn masses_must_be_positive() {
    has(
        &err(&with("x = [1, 0, 0]\nmass = 1", "x = [1, 0, 0]\nmass = 0")),
        &["particles[1].mass: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&with("particle_mass = 0.1", "particle_mass = -0.1")),
        &["ropes[0].particle_mass: must be a positive number (> 0), found -0.1"],
    );
    has(
        &err(&with("particle_mass = 0.01", "particle_mass = 0")),
        &["cloths[0].particle_mass: must be a positive number"],
    );
    has(
        &err(&with("stiffness = 10", "stiffness = -10")),
        &["springs[0].stiffness: must be a number >= 0, found -10"],
    );
}

#[test]
fn dt_duration_steps_and_record_every_are_checked() {
    has(
        &err(&with("dt = 0.001", "dt = 0")),
        &["simulation.dt: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&with("dt = 0.001", "dt = -1e-3")),
        &["simulation.dt: must be a positive number (> 0), found -0.001"],
    );
    let text = with("steps = 100", "steps = 100\nduration = 1.0");
    has(
        &err(&text),
        &[&format!(
            "bad.toml:{}:9: simulation.steps: give either duration or steps, not both",
            line_of(&text, "steps =")
        )],
    );
    has(
        &err(&with("steps = 100", "")),
        &["bad.toml:3:1: simulation: missing key 'duration' or 'steps' in simulation"],
    );
    has(
        &err(&with("steps = 100", "steps = 0")),
        &["simulation.steps: must be an integer >= 1, found 0"],
    );
    has(
        &err(&with("steps = 100", "steps = 100\nrecord_every = 0")),
        &["simulation.record_every: must be an integer >= 1, found 0"],
    );
    has(
        &err(&with("steps = 100", "duration = -2")),
        &["simulation.duration: must be a positive number"],
    );
    has(
        &err(&with("integrator = \"leapfrog\"\n", "")),
        &["simulation.integrator: missing key 'integrator' in simulation"],
    );
    has(
        &err("name = \"x\"\n"),
        &["bad.toml:1:1: simulation: missing key 'simulation' in the top level"],
    );
    let s = parse(&with("steps = 100", "duration = 0.25")).unwrap();
    assert_eq!(s.simulation.steps, 250);
    let s = parse(&with("steps = 100", "duration = 0.0105")).unwrap();
    assert_eq!(s.simulation.steps, 11, "rounded up to cover the duration");
}
