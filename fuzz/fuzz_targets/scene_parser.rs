//! Arbitrary bytes as a scene file: parsing returns a scene or an error, never panics; a
//! scene that parses and is small is built and stepped a few steps, which returns Ok or an
//! error, never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scene) = sprung_scene::Scene::from_str(text, "fuzz.toml") else {
        return;
    };
    // Large scenes are valid but slow to build: the parser's limits are what is tested.
    let Ok(mut world) = scene.build::<f64>() else {
        return;
    };
    if world.model().particle_count() <= 4096 {
        let _ = world.step_n(3);
    }
});
