//! The wire format (docs/serve.md): binary frames from the server, JSON control messages
//! from the browser, and the limits on both.
//!
//! Every binary message starts with the same 40-byte little-endian header:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | u32 | magic `0x46525053` (the bytes `SPRF`) |
//! | 4 | u16 | protocol version (1) |
//! | 6 | u16 | kind: 1 state frame, 2 topology |
//! | 8 | u32 | frame number (display frames since the world was built) |
//! | 12 | u32 | flags ([`flags`]) |
//! | 16 | f64 | simulated time t, seconds |
//! | 24 | u32 | n: particles |
//! | 28 | u32 | kind 1: energy values; kind 2: springs |
//! | 32 | u32 | kind 1: moving colliders; kind 2: triangles |
//! | 36 | u32 | kind 1: engine steps taken (mod 2³²); kind 2: 0 |
//!
//! A state frame (kind 1) goes on with the positions (f32 × 3n), the energy values (f32 each,
//! in the order of the `energy_terms` of the last `scene` message) and the offsets of the
//! moving colliders (f32 × 3 each). A topology message (kind 2) goes on with the spring ends
//! (u32 × 2 per spring), the rest lengths (f32 per spring), the triangles (u32 × 3 each), the
//! particle radii (f32 × n) and one byte per particle: 1 if pinned.

use serde_json::Value;
use sprung::{Choice, IntegratorKind};
use sprung_scene::Precision;

/// `SPRF` as a little-endian u32.
pub const MAGIC: u32 = 0x4652_5053;
/// The protocol version in every header.
pub const VERSION: u16 = 1;
/// Header length in bytes.
pub const HEADER_LEN: usize = 40;
/// Kind of a state frame.
pub const KIND_FRAME: u16 = 1;
/// Kind of a topology message.
pub const KIND_TOPOLOGY: u16 = 2;
/// The largest control message accepted, bytes; a larger one is refused with an error.
pub const MAX_MESSAGE: usize = 64 * 1024;
/// A message past this size ends the connection (WebSocket close code 1009): it is never
/// read into memory whole.
pub const MAX_FRAME_READ: usize = 1024 * 1024;
/// The most engine steps one `step` message may ask for.
pub const MAX_STEP_REQUEST: u64 = 10_000;

/// Bits of the header's flags.
pub mod flags {
    /// The simulation is paused.
    pub const PAUSED: u32 = 1;
    /// The last step failed (blow-up); the simulation is paused until reset.
    pub const UNSTABLE: u32 = 2;
    /// Wind is on.
    pub const WIND: u32 = 4;
    /// A particle is being dragged.
    pub const DRAGGING: u32 = 8;
    /// The world runs in f64.
    pub const F64: u32 = 16;
}

/// The common header.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    /// 1 state frame, 2 topology.
    pub kind: u16,
    /// Display frame number.
    pub frame: u32,
    /// [`flags`] bits.
    pub flags: u32,
    /// Simulated time, seconds.
    pub t: f64,
    /// Particles.
    pub n: u32,
    /// Energy values (frame) or springs (topology).
    pub a: u32,
    /// Moving colliders (frame) or triangles (topology).
    pub b: u32,
    /// Engine steps (frame) or 0.
    pub c: u32,
}

impl Header {
    /// Appends the header to `out`.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&MAGIC.to_le_bytes());
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&self.kind.to_le_bytes());
        out.extend_from_slice(&self.frame.to_le_bytes());
        out.extend_from_slice(&self.flags.to_le_bytes());
        out.extend_from_slice(&self.t.to_le_bytes());
        for v in [self.n, self.a, self.b, self.c] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// Reads a header; `None` when `bytes` is shorter than one or its magic or version is
    /// wrong.
    #[must_use]
    pub fn read(bytes: &[u8]) -> Option<Header> {
        if bytes.len() < HEADER_LEN {
            return None;
        }
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let u16_at = |o: usize| u16::from_le_bytes(bytes[o..o + 2].try_into().unwrap());
        if u32_at(0) != MAGIC || u16_at(4) != VERSION {
            return None;
        }
        Some(Header {
            kind: u16_at(6),
            frame: u32_at(8),
            flags: u32_at(12),
            t: f64::from_le_bytes(bytes[16..24].try_into().unwrap()),
            n: u32_at(24),
            a: u32_at(28),
            b: u32_at(32),
            c: u32_at(36),
        })
    }
}

/// Appends f32 values.
pub fn put_f32s(out: &mut Vec<u8>, values: impl IntoIterator<Item = f32>) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Appends u32 values.
pub fn put_u32s(out: &mut Vec<u8>, values: impl IntoIterator<Item = u32>) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// A change of the run's settings; `None` keeps the current value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SettingsChange {
    /// Integrator.
    pub integrator: Option<IntegratorKind>,
    /// Fixed step, seconds.
    pub dt: Option<f64>,
    /// Precision.
    pub precision: Option<Precision>,
    /// Wind on or off.
    pub wind: Option<bool>,
}

/// A control message from a browser, checked.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Run in real time.
    Play,
    /// Stop stepping.
    Pause,
    /// While paused: this many engine steps (`None`: one display frame's worth).
    Step(Option<u64>),
    /// Rebuild the world from the scene file with its own settings.
    Reset,
    /// Rebuild with new settings, state carried over.
    Settings(SettingsChange),
    /// Load another scene from the list (by name).
    Scene(String),
    /// Start dragging `particle` towards `target`.
    DragStart {
        /// Particle index.
        particle: usize,
        /// Where the mouse is, metres.
        target: [f64; 3],
    },
    /// Move the drag target.
    DragMove([f64; 3]),
    /// Let go.
    DragEnd,
    /// Set off an explosion at `centre` now; `strength` in N·s·m² (`None`: scaled to the
    /// scene's particles).
    Explode {
        /// Centre, metres.
        centre: [f64; 3],
        /// Strength S.
        strength: Option<f64>,
    },
}

/// The message types a browser may send.
pub const COMMAND_TYPES: [&str; 10] = [
    "play",
    "pause",
    "step",
    "reset",
    "settings",
    "scene",
    "drag_start",
    "drag_move",
    "drag_end",
    "explode",
];

/// What a connection has seen so far: the last `seq`, and whether it is dragging.
#[derive(Clone, Debug, Default)]
pub struct Session {
    last_seq: Option<u64>,
    dragging: bool,
}

impl Session {
    /// Checks one text message: its size, JSON, `seq` (strictly increasing on the
    /// connection), type and fields. An error names what is wrong and what is allowed; a
    /// refused message changes nothing (its `seq` is not taken either).
    pub fn parse(&mut self, text: &str) -> Result<Command, String> {
        if text.len() > MAX_MESSAGE {
            return Err(format!(
                "message of {} bytes refused: the limit is {MAX_MESSAGE} bytes",
                text.len()
            ));
        }
        let value: Value =
            serde_json::from_str(text).map_err(|e| format!("message is not JSON: {e}"))?;
        let obj = value
            .as_object()
            .ok_or("message must be a JSON object like {\"type\": \"play\", \"seq\": 1}")?;
        let kind = match obj.get("type") {
            Some(Value::String(s)) => s.as_str(),
            _ => {
                return Err(format!(
                    "message has no string \"type\"; expected one of: {}",
                    COMMAND_TYPES.join(", ")
                ));
            }
        };
        let seq = match obj.get("seq") {
            Some(v) => v
                .as_u64()
                .ok_or_else(|| format!("\"seq\" must be a non-negative integer, got {v}"))?,
            None => {
                return Err(
                    "message has no \"seq\" (a number that increases with each message)".into(),
                );
            }
        };
        if let Some(last) = self.last_seq
            && seq <= last
        {
            return Err(format!(
                "message out of order: seq {seq} after seq {last}; each message's seq must be greater than the last"
            ));
        }
        let fields = Fields { obj, kind };
        let cmd = match kind {
            "play" => fields.only(&[]).map(|()| Command::Play),
            "pause" => fields.only(&[]).map(|()| Command::Pause),
            "reset" => fields.only(&[]).map(|()| Command::Reset),
            "step" => fields.only(&["steps"]).and_then(|()| {
                fields
                    .opt_u64("steps", 1, MAX_STEP_REQUEST)
                    .map(Command::Step)
            }),
            "settings" => fields
                .only(&["integrator", "dt", "precision", "wind"])
                .and_then(|()| settings(&fields)),
            "scene" => fields
                .only(&["name"])
                .and_then(|()| fields.string("name").map(Command::Scene)),
            "drag_start" => fields.only(&["particle", "target"]).and_then(|()| {
                let particle = fields
                    .opt_u64("particle", 0, u64::from(u32::MAX))?
                    .ok_or("drag_start: \"particle\" is required (a particle index)")?;
                Ok(Command::DragStart {
                    particle: particle as usize,
                    target: fields.vec3("target")?,
                })
            }),
            "drag_move" => {
                if !self.dragging {
                    return Err(
                        "message out of order: drag_move without a drag_start before it".into(),
                    );
                }
                fields
                    .only(&["target"])
                    .and_then(|()| fields.vec3("target").map(Command::DragMove))
            }
            "drag_end" => {
                if !self.dragging {
                    return Err(
                        "message out of order: drag_end without a drag_start before it".into(),
                    );
                }
                fields.only(&[]).map(|()| Command::DragEnd)
            }
            "explode" => fields.only(&["centre", "strength"]).and_then(|()| {
                let strength = match obj.get("strength") {
                    None => None,
                    Some(v) => match v.as_f64() {
                        Some(s) if s.is_finite() && s > 0.0 => Some(s),
                        _ => {
                            return Err(format!(
                                "explode: \"strength\" must be a positive number (N·s·m²), got {v}"
                            ));
                        }
                    },
                };
                Ok(Command::Explode {
                    centre: fields.vec3("centre")?,
                    strength,
                })
            }),
            other => Err(format!(
                "unknown message type '{other}'; expected one of: {}",
                COMMAND_TYPES.join(", ")
            )),
        }?;
        self.last_seq = Some(seq);
        match cmd {
            Command::DragStart { .. } => self.dragging = true,
            Command::DragEnd | Command::Reset | Command::Scene(_) | Command::Settings(_) => {
                self.dragging = false;
            }
            _ => {}
        }
        Ok(cmd)
    }
}

fn settings(f: &Fields<'_>) -> Result<Command, String> {
    let mut s = SettingsChange::default();
    if f.obj.contains_key("integrator") {
        let name = f.string("integrator")?;
        s.integrator =
            Some(IntegratorKind::from_name(&name).map_err(|e| format!("settings: {e}"))?);
    }
    if let Some(v) = f.obj.get("dt") {
        match v.as_f64() {
            Some(dt) if dt.is_finite() && dt > 0.0 && dt <= 1.0 => s.dt = Some(dt),
            _ => {
                return Err(format!(
                    "settings: \"dt\" must be a number of seconds in (0, 1], got {v}"
                ));
            }
        }
    }
    if f.obj.contains_key("precision") {
        s.precision =
            Some(Precision::parse(&f.string("precision")?).map_err(|e| format!("settings: {e}"))?);
    }
    if let Some(v) = f.obj.get("wind") {
        s.wind = Some(
            v.as_bool()
                .ok_or_else(|| format!("settings: \"wind\" must be true or false, got {v}"))?,
        );
    }
    Ok(Command::Settings(s))
}

struct Fields<'a> {
    obj: &'a serde_json::Map<String, Value>,
    kind: &'a str,
}

impl Fields<'_> {
    /// Refuses keys other than `type`, `seq` and `allowed`.
    fn only(&self, allowed: &[&str]) -> Result<(), String> {
        for key in self.obj.keys() {
            if key != "type" && key != "seq" && !allowed.contains(&key.as_str()) {
                let mut all = vec!["type", "seq"];
                all.extend_from_slice(allowed);
                return Err(format!(
                    "{}: unknown key '{key}'; allowed: {}",
                    self.kind,
                    all.join(", ")
                ));
            }
        }
        Ok(())
    }

    fn string(&self, key: &str) -> Result<String, String> {
        match self.obj.get(key) {
            Some(Value::String(s)) => Ok(s.clone()),
            Some(v) => Err(format!(
                "{}: \"{key}\" must be a string, got {v}",
                self.kind
            )),
            None => Err(format!("{}: \"{key}\" is required", self.kind)),
        }
    }

    fn opt_u64(&self, key: &str, min: u64, max: u64) -> Result<Option<u64>, String> {
        match self.obj.get(key) {
            None => Ok(None),
            Some(v) => match v.as_u64() {
                Some(n) if (min..=max).contains(&n) => Ok(Some(n)),
                _ => Err(format!(
                    "{}: \"{key}\" must be an integer from {min} to {max}, got {v}",
                    self.kind
                )),
            },
        }
    }

    fn vec3(&self, key: &str) -> Result<[f64; 3], String> {
        let bad = |v: &Value| {
            format!(
                "{}: \"{key}\" must be three finite numbers [x, y, z] in metres, got {v}",
                self.kind
            )
        };
        let v = self
            .obj
            .get(key)
            .ok_or_else(|| format!("{}: \"{key}\" is required ([x, y, z] in metres)", self.kind))?;
        let a = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| bad(v))?;
        let mut out = [0.0; 3];
        for (o, x) in out.iter_mut().zip(a) {
            *o = x
                .as_f64()
                .filter(|x| x.is_finite() && x.abs() < 1e9)
                .ok_or_else(|| bad(v))?;
        }
        Ok(out)
    }
}
