//! Helpers shared by the error tests: a valid base scene and assertions on messages.
#![allow(dead_code)] // each test file uses some of them

use sprung_scene::{Scene, SceneError};

pub const SIM: &str = r#"
[simulation]
integrator = "leapfrog"
dt = 0.001
steps = 100
"#;

/// A valid scene with two particles, a rope and a cloth (particles 0..=1, rope 2..=5,
/// cloth 6..=11).
pub fn base() -> String {
    format!(
        r#"name = "base"
{SIM}
[[particles]]
x = [0, 0, 0]
mass = 1
pinned = true

[[particles]]
x = [1, 0, 0]
mass = 1

[[springs]]
a = 0
b = 1
stiffness = 10

[[ropes]]
name = "rope"
start = [0, 2, 0]
end = [1, 2, 0]
segments = 3
particle_mass = 0.1
stiffness = 100

[[cloths]]
name = "flag"
origin = [0, 3, 0]
plane = "xy"
width = 3
height = 2
spacing = 0.1
particle_mass = 0.01
structural = {{ stiffness = 100 }}

[[forces]]
type = "gravity"
"#
    )
}

pub fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::from_str(text, "bad.toml")
}

/// The error for `text`, displayed.
pub fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Asserts that the message contains every part.
pub fn has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message\n  {msg}\nlacks\n  {p}");
    }
}

/// `base()` with `old` replaced by `new` (which must occur).
pub fn with(old: &str, new: &str) -> String {
    let b = base();
    assert!(b.contains(old), "{old}");
    b.replacen(old, new, 1)
}

/// 1-based line of the first occurrence of `needle` in `text`.
pub fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}
