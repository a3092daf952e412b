//! No input makes the reader panic: a few hundred mangled versions of a scene that uses
//! every table are parsed, and those that parse are built and stepped.

use sprung_scene::Scene;

/// A scene with every kind of table and most keys.
fn rich() -> String {
    let demo = sprung_scene::EMBEDDED_DEMO;
    format!(
        r#"{demo}
[[particles]]
x = [0, 0, 0]
v = [0, 1, 0]
mass = 1
radius = 0.1
pinned = true

[[particles]]
x = [1, 0, 0]
mass = 1e0

[[springs]]
a = 400
b = 401
stiffness = 10
damping = 0.1
rest_length = 0.5

[[ropes]]
name = "rope"
start = [0, 2, 0]
end = [1, 2, 0]
segments = 4
particle_mass = 0.01
stiffness = 100
damping = 0.1
bending = {{ stiffness = 1, damping = 0 }}
pin = ["start", "end"]

[[forces]]
type = "drag"
linear = 0.01
quadratic = 0.001

[[forces]]
type = "control"
particles = [401, 402]
force = [0, 0, 1]

[[events]]
type = "impulse"
time = 0.001
body = "rope"
indices = [1, 2]
impulse = [0, 0.01, 0]

[[events]]
type = "teleport"
time = 0.002
body = "cloth"
indices = [[3, 3]]
offset = [0, 0.01, 0]
"#
    )
}

/// Parses, and when it parses builds and takes a few steps: errors are fine, panics are not.
fn exercise(text: &str) -> bool {
    match Scene::from_str(text, "fuzz.toml") {
        Ok(scene) => {
            let _ = scene.summary();
            let _ = scene.analytic();
            if scene.particle_count() <= 10_000 {
                if let Ok(mut w) = scene.build::<f32>() {
                    let _ = w.step_n(3);
                }
                if let Ok(mut w) = scene.build::<f64>() {
                    let _ = w.step_n(3);
                }
            }
            true
        }
        Err(e) => {
            // Every error names the file; the message is never empty.
            assert_eq!(e.file, "fuzz.toml");
            assert!(!e.message.is_empty());
            let _ = e.to_string();
            false
        }
    }
}

/// A small deterministic generator (xorshift), so the test needs no crate and repeats.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[test]
fn mangled_scenes_never_panic() {
    let text = rich();
    assert!(exercise(&text), "the unmangled scene must be valid");
    let chars: Vec<char> = text.chars().collect();
    let n = chars.len();
    let mut variants: Vec<String> = Vec::new();
    // Truncated at every k-th character.
    let k = (n / 150).max(1);
    for cut in (0..n).step_by(k) {
        variants.push(chars[..cut].iter().collect());
    }
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let junk = [
        '"', '[', ']', '{', '}', '=', ',', '.', '-', '0', '9', 'e', '\n', '#', ' ', 'x', 'é', '\'',
    ];
    for _ in 0..300 {
        let mut c = chars.clone();
        for _ in 0..1 + rng.below(3) {
            let i = rng.below(n);
            match rng.below(4) {
                0 => {
                    let j = (i + 1 + rng.below(8)).min(n - 1);
                    c.swap(i, j);
                }
                1 => c[i] = junk[rng.below(junk.len())],
                2 => {
                    c.remove(i.min(c.len() - 1));
                }
                _ => c.insert(i, junk[rng.below(junk.len())]),
            }
        }
        variants.push(c.into_iter().collect());
    }
    // Numbers replaced by extreme values.
    for v in [
        "0",
        "-1",
        "1e308",
        "-0.0",
        "nan",
        "inf",
        "99999999999",
        "0x7fffffffffffffff",
        "\"s\"",
        "[]",
        "{}",
    ] {
        for (i, _) in text.match_indices("= ").step_by(5) {
            let rest = &text[i + 2..];
            let end = rest.find('\n').unwrap_or(rest.len());
            variants.push(format!("{}= {v}{}", &text[..i], &rest[end..]));
        }
    }
    assert!(variants.len() >= 400, "{}", variants.len());
    let mut valid = 0;
    for v in &variants {
        let ok = std::panic::catch_unwind(|| exercise(v))
            .unwrap_or_else(|_| panic!("panicked on:\n{v}"));
        valid += usize::from(ok);
    }
    // Some mutations hit only comments or are harmless: both paths were exercised.
    eprintln!("{valid} of {} mangled scenes parsed", variants.len());
    assert!(
        valid > 0 && valid < variants.len(),
        "{valid} of {} parsed",
        variants.len()
    );
}
