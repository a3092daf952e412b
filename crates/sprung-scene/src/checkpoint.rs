//! Checkpoint files: a world's [`Snapshot`] with the scene it was built from, so that a run
//! can stop and go on later, bit for bit.
//!
//! The file, little-endian:
//!
//! | bytes | what |
//! |---|---|
//! | 8 | the magic `SPRUNGCK` |
//! | 4 | the format version, [`CHECKPOINT_VERSION`] |
//! | 8 + n | the sprung version that wrote it (length, UTF-8) |
//! | 8 + n | the scene file's path as given (relative meshes are found from it) |
//! | 8 + n | the scene file's text (the world is rebuilt from it, then restored) |
//! | 8 + n | the snapshot (`sprung::World::snapshot`) |
//! | 8 + n | what the program that wrote it keeps with it (`sprung run`: its plan and recording) |
//! | 4 | CRC-32 (IEEE, crc32fast) of every byte before it |
//!
//! Files are written whole or not at all (a temporary file beside it, synced, renamed).
//! Reading checks, in this order, the magic, the version (a file of another version is
//! refused before anything else is read), the checksum (a truncated or corrupted file), and
//! then every length; each failure is an error naming the file and what is wrong.

use std::io::Write;
use std::path::Path;

use sprung::Snapshot;
use sprung::snapshot::{SnapshotReader, SnapshotWriter};

use crate::Scene;
use crate::spans::SceneError;

/// The magic a checkpoint file starts with.
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"SPRUNGCK";

/// The format version this sprung writes and reads.
pub const CHECKPOINT_VERSION: u32 = 1;

/// A checkpoint refused: what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CheckpointError(pub String);

/// A world's state and the scene it was built from.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The sprung version that wrote it.
    pub sprung_version: String,
    /// The scene file's path, as given when the run started.
    pub scene_path: String,
    /// The scene file's text.
    pub scene_text: String,
    /// The world's snapshot.
    pub snapshot: Snapshot,
    /// What the program that wrote it keeps with it (opaque here).
    pub extra: Vec<u8>,
}

/// The sprung version of this build.
pub const SPRUNG_VERSION: &str = env!("CARGO_PKG_VERSION");

impl Checkpoint {
    /// A checkpoint of this build for a scene and a snapshot.
    #[must_use]
    pub fn new(scene_path: &str, scene_text: &str, snapshot: Snapshot, extra: Vec<u8>) -> Self {
        Self {
            sprung_version: SPRUNG_VERSION.to_string(),
            scene_path: scene_path.to_string(),
            scene_text: scene_text.to_string(),
            snapshot,
            extra,
        }
    }

    /// The file's bytes.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut w = SnapshotWriter::new();
        w.str(&self.sprung_version);
        w.str(&self.scene_path);
        w.str(&self.scene_text);
        w.bytes(self.snapshot.as_bytes());
        w.bytes(&self.extra);
        let body = w.finish();
        let mut out = Vec::with_capacity(body.len() + 16);
        out.extend_from_slice(&CHECKPOINT_MAGIC);
        out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        out.extend_from_slice(&body);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Reads a checkpoint from its bytes; `name` is what to call it in messages.
    pub fn decode(bytes: &[u8], name: &str) -> Result<Self, CheckpointError> {
        let fail = |m: String| CheckpointError(format!("{name}: {m}"));
        if bytes.len() < 8 || bytes[..8] != CHECKPOINT_MAGIC {
            return Err(fail(
                "is not a sprung checkpoint (it does not start with SPRUNGCK)".into(),
            ));
        }
        if bytes.len() < 16 {
            return Err(fail(format!(
                "is truncated: {} bytes, shorter than any checkpoint",
                bytes.len()
            )));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != CHECKPOINT_VERSION {
            return Err(fail(format!(
                "is a checkpoint of format version {version}; this sprung ({SPRUNG_VERSION}) reads version {CHECKPOINT_VERSION} only"
            )));
        }
        let (data, tail) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
        let computed = crc32fast::hash(data);
        if stored != computed {
            return Err(fail(format!(
                "is truncated or corrupted: its checksum does not match (stored {stored:08x}, computed {computed:08x})"
            )));
        }
        let mut r = SnapshotReader::new(&data[12..]);
        let mut read = || -> sprung::Result<Self> {
            let c = Self {
                sprung_version: r.str("sprung version")?.to_string(),
                scene_path: r.str("scene path")?.to_string(),
                scene_text: r.str("scene text")?.to_string(),
                snapshot: Snapshot::from_bytes(r.bytes("snapshot")?.to_vec()),
                extra: r.bytes("extra")?.to_vec(),
            };
            r.finish()?;
            Ok(c)
        };
        read().map_err(|e| fail(e.to_string()))
    }

    /// Reads the file at `path`.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|e| {
            CheckpointError(format!(
                "{}: cannot read the checkpoint: {e}",
                path.display()
            ))
        })?;
        Self::decode(&bytes, &path.display().to_string())
    }

    /// Writes the file at `path` whole or not at all: a temporary file beside it, synced,
    /// then renamed over it.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let fail = |e: std::io::Error| {
            CheckpointError(format!(
                "cannot write the checkpoint {}: {e}",
                path.display()
            ))
        };
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(fail)?;
        let name = path
            .file_name()
            .map_or_else(|| "checkpoint".into(), |n| n.to_string_lossy().into_owned());
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&self.encode())?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        result.map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            fail(e)
        })
    }

    /// The scene, parsed from the text kept (meshes are found from the path kept).
    pub fn scene(&self) -> Result<Scene, SceneError> {
        let path = (!self.scene_path.is_empty()).then(|| self.scene_path.clone().into());
        crate::parse::parse(&self.scene_text, &self.scene_path, path)
    }

    /// Refuses the checkpoint unless `text` (of the scene file `name`) is the scene it was
    /// written for.
    pub fn check_scene(&self, text: &str, name: &str) -> Result<(), CheckpointError> {
        if text == self.scene_text {
            Ok(())
        } else {
            Err(CheckpointError(format!(
                "the checkpoint was written for another scene: {name} differs from the scene file it was written for ({})",
                self.scene_path
            )))
        }
    }

    /// The world: the scene built in precision `R`, then the snapshot restored into it.
    pub fn world<R: sprung::Real>(&self) -> Result<sprung::World<R>, CheckpointError> {
        let scene = self.scene().map_err(|e| CheckpointError(e.to_string()))?;
        let mut world = scene
            .build::<R>()
            .map_err(|e| CheckpointError(e.to_string()))?;
        world
            .restore(&self.snapshot)
            .map_err(|e| CheckpointError(format!("{}: {e}", self.scene_path)))?;
        Ok(world)
    }
}
