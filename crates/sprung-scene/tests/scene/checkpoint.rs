//! Checkpoint files (checkpoint.rs): a world rebuilt from a checkpoint's scene text and
//! restored from its snapshot steps bit for bit as the world that never stopped, in a
//! tearing, a plastic and an exploding scene at 1 and 2 threads; a file of another version,
//! a truncated or corrupted one, one that is not a checkpoint and one of another scene are
//! refused with their exact messages.

use sprung::World;
use sprung_scene::Scene;
use sprung_scene::checkpoint::{CHECKPOINT_VERSION, Checkpoint};

fn path(name: &str) -> String {
    format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Steps scene `name` `before` steps, writes a checkpoint's bytes, steps `after` more; then
/// reads the bytes back into a new world, steps it `after` steps and checks that both
/// worlds' snapshots are the same bytes. Returns the final snapshot and the world.
fn resume(name: &str, before: u64, after: u64) -> (Vec<u8>, World<f64>) {
    let p = path(name);
    let text = std::fs::read_to_string(&p).unwrap();
    let scene = Scene::from_file(std::path::Path::new(&p)).unwrap();
    let mut a = scene.build::<f64>().unwrap();
    a.step_n(before).unwrap();
    let bytes = Checkpoint::new(&p, &text, a.snapshot(), b"run state".to_vec()).encode();
    a.step_n(after).unwrap();
    let end = a.snapshot();

    let ck = Checkpoint::decode(&bytes, "test.ckpt").unwrap();
    assert_eq!(ck.extra, b"run state");
    assert_eq!(ck.sprung_version, env!("CARGO_PKG_VERSION"));
    let mut b = ck.world::<f64>().unwrap();
    assert_eq!(b.steps(), before);
    b.step_n(after).unwrap();
    assert!(
        b.snapshot() == end,
        "{name}: the resumed world steps differently"
    );
    (end.into_bytes(), a)
}

#[test]
fn a_tearing_cloth_resumes_bit_identically_at_1_and_2_threads() {
    let (one, w) = in_pool(1, || resume("tearing_cloth.toml", 1200, 300));
    let (two, _) = in_pool(2, || resume("tearing_cloth.toml", 1200, 300));
    assert!(one == two, "1 and 2 threads differ");
    // It tore before the checkpoint and goes on tearing after it.
    let broken = w.broken_springs();
    assert!(broken.iter().any(|b| b.step <= 1200), "no tear before");
    assert!(broken.iter().any(|b| b.step > 1200), "no tear after");
}

#[test]
fn a_plastic_bar_resumes_bit_identically_at_1_and_2_threads() {
    let (one, w) = in_pool(1, || resume("plastic_bar.toml", 400, 200));
    let (two, _) = in_pool(2, || resume("plastic_bar.toml", 400, 200));
    assert!(one == two, "1 and 2 threads differ");
    // Rest lengths crept.
    let sp = &w.model().springs;
    assert!(
        sp.rest_length
            .iter()
            .zip(&sp.rest_length0)
            .any(|(l, l0)| l != l0),
        "no spring crept"
    );
}

#[test]
fn an_explosion_in_flight_resumes_bit_identically_at_1_and_2_threads() {
    // The first front (t = 0.2 s, shell 0.1 m at 4 m/s) is passing at 0.22 s; the second
    // (t = 1 s) is still scheduled.
    let (one, w) = in_pool(1, || resume("explosion.toml", 220, 80));
    let (two, _) = in_pool(2, || resume("explosion.toml", 220, 80));
    assert!(one == two, "1 and 2 threads differ");
    let x = &w.control().explosions;
    assert_eq!(x.len(), 2);
    assert!((0..w.model().particle_count()).any(|i| x[0].has_hit(i)));
}

fn bytes() -> Vec<u8> {
    let p = path("pendulum.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let w = Scene::from_str(&text, &p).unwrap().build::<f64>().unwrap();
    Checkpoint::new("scenes/pendulum.toml", &text, w.snapshot(), Vec::new()).encode()
}

fn refused(b: &[u8]) -> String {
    Checkpoint::decode(b, "run.ckpt").unwrap_err().to_string()
}

#[test]
fn a_checkpoint_of_another_version_is_refused() {
    let mut b = bytes();
    b[8..12].copy_from_slice(&(CHECKPOINT_VERSION + 1).to_le_bytes());
    assert_eq!(
        refused(&b),
        format!(
            "run.ckpt: is a checkpoint of format version 2; this sprung ({}) reads version 1 only",
            env!("CARGO_PKG_VERSION")
        )
    );
}

#[test]
fn a_truncated_or_corrupted_checkpoint_is_refused() {
    let b = bytes();
    let short = &b[..b.len() - 100];
    let msg = refused(short);
    assert!(
        msg.starts_with(
            "run.ckpt: is truncated or corrupted: its checksum does not match (stored "
        ),
        "{msg}"
    );
    assert_eq!(
        refused(&b[..14]),
        "run.ckpt: is truncated: 14 bytes, shorter than any checkpoint"
    );
    let mut bad = b.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 1;
    let stored = u32::from_le_bytes(b[b.len() - 4..].try_into().unwrap());
    let computed = crc32fast::hash(&bad[..bad.len() - 4]);
    assert_eq!(
        refused(&bad),
        format!(
            "run.ckpt: is truncated or corrupted: its checksum does not match (stored {stored:08x}, computed {computed:08x})"
        )
    );
    // Every prefix is refused.
    for len in (0..b.len()).step_by(97) {
        assert!(Checkpoint::decode(&b[..len], "run.ckpt").is_err());
    }
}

#[test]
fn a_file_that_is_not_a_checkpoint_is_refused() {
    assert_eq!(
        refused(b"name = \"x\"\n[simulation]\n"),
        "run.ckpt: is not a sprung checkpoint (it does not start with SPRUNGCK)"
    );
    assert_eq!(
        Checkpoint::read(std::path::Path::new("/nonexistent/run.ckpt"))
            .unwrap_err()
            .to_string(),
        "/nonexistent/run.ckpt: cannot read the checkpoint: No such file or directory (os error 2)"
    );
}

#[test]
fn a_checkpoint_of_another_scene_is_refused() {
    let ck = Checkpoint::decode(&bytes(), "run.ckpt").unwrap();
    let other = std::fs::read_to_string(path("hanging_rope.toml")).unwrap();
    assert_eq!(
        ck.check_scene(&other, "scenes/hanging_rope.toml")
            .unwrap_err()
            .to_string(),
        "the checkpoint was written for another scene: scenes/hanging_rope.toml differs from the scene file it was written for (scenes/pendulum.toml)"
    );
    assert!(ck.check_scene(&ck.scene_text.clone(), "x").is_ok());
    // Its snapshot does not go into a world of another scene either.
    let mut w = Scene::from_str(&other, "hanging_rope.toml")
        .unwrap()
        .build::<f64>()
        .unwrap();
    let e = w.restore(&ck.snapshot).unwrap_err().to_string();
    assert!(
        e.starts_with("snapshot particles: has 2 particles but this world has"),
        "{e}"
    );
}

#[test]
fn a_checkpoint_file_is_written_whole() {
    let dir = std::env::temp_dir().join(format!("sprung-ckpt-{}", std::process::id()));
    let file = dir.join("checkpoints").join("latest.ckpt");
    let ck = Checkpoint::decode(&bytes(), "x").unwrap();
    ck.write(&file).unwrap();
    assert_eq!(Checkpoint::read(&file).unwrap(), ck);
    // Only the file: no temporary left beside it.
    let names: Vec<_> = std::fs::read_dir(file.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["latest.ckpt"]);
    let _ = std::fs::remove_dir_all(&dir);
}
