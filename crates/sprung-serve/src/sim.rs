//! The simulation thread: real time at the display rate (a fixed number of engine steps per
//! display frame through `FixedStepLoop`), control messages applied between frames, each
//! frame encoded once and broadcast to every client.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use serde_json::json;
use sprung::{FixedStepLoop, IntegratorKind};
use sprung_scene::Scene;
use tokio::sync::{broadcast, mpsc};

use crate::live::{Live, Settings, with_world};
use crate::protocol::{Command, Header, KIND_FRAME, flags, put_f32s};

/// Display frames per second.
pub const FRAME_RATE: f64 = 60.0;
/// The longest a frame's steps may take before the rest are dropped (the simulation then
/// runs slower than real time instead of falling behind without end).
const STEP_BUDGET: Duration = Duration::from_millis(100);

/// A scene the viewer may load, by name.
#[derive(Clone, Debug)]
pub enum SceneSource {
    /// A file.
    File(PathBuf),
    /// The built-in demo.
    Demo,
}

impl SceneSource {
    /// Reads and parses the scene.
    pub fn load(&self) -> Result<Scene, String> {
        match self {
            SceneSource::File(p) => Scene::from_file(p).map_err(|e| e.to_string()),
            SceneSource::Demo => {
                Scene::from_str(sprung_scene::EMBEDDED_DEMO, "demo.toml").map_err(|e| e.to_string())
            }
        }
    }
}

/// A message for every client.
#[derive(Clone, Debug)]
pub enum Out {
    /// JSON text.
    Text(Arc<String>),
    /// A binary frame or topology.
    Binary(Bytes),
}

/// What a client that connects now is sent first, and a counter that changes when it does.
#[derive(Debug, Default)]
pub struct Latest {
    /// The `scene` message.
    pub scene: Arc<String>,
    /// The topology message.
    pub topology: Bytes,
    /// Bumped at each change of either.
    pub version: u64,
}

/// A command with where to send its errors.
pub struct Request {
    /// The command.
    pub command: Command,
    /// The client's own queue (errors about this command).
    pub reply: mpsc::Sender<String>,
}

/// The simulation's inputs and outputs.
pub struct Wiring {
    /// Commands from clients; closed when the server stops.
    pub commands: Receiver<Request>,
    /// Every frame and announcement.
    pub out: broadcast::Sender<Out>,
    /// What new clients are sent first.
    pub latest: Arc<Mutex<Latest>>,
    /// The scenes by name.
    pub scenes: Vec<(String, SceneSource)>,
    /// Frames produced so far.
    pub frames: Arc<std::sync::atomic::AtomicU64>,
}

/// An error message for one client.
pub fn error_json(message: &str) -> String {
    json!({"type": "error", "message": message}).to_string()
}

struct Sim {
    wiring: Wiring,
    scene_name: String,
    scene: Scene,
    live: Live,
    lp: FixedStepLoop,
    frame: u32,
    paused: bool,
    unstable: Option<String>,
    springs_sent: usize,
    moving: Vec<usize>,
}

fn steps_per_frame(dt: f64) -> u32 {
    ((1.0 / FRAME_RATE / dt).ceil() as u32).clamp(1, 100_000)
}

fn new_loop(dt: f64) -> FixedStepLoop {
    FixedStepLoop::new(dt, steps_per_frame(dt) + 1).expect("dt was checked positive")
}

/// Builds the first world (so that a bad scene is reported before the server listens).
pub fn first_world(scene: &Scene) -> Result<Live, String> {
    Live::build(scene, Settings::of(scene), None)
}

/// Runs the simulation until the command channel closes.
pub fn run(wiring: Wiring, scene_name: String, scene: Scene, live: Live) {
    let dt = live.settings.dt;
    let mut sim = Sim {
        wiring,
        scene_name,
        scene,
        live,
        lp: new_loop(dt),
        frame: 0,
        paused: false,
        unstable: None,
        springs_sent: 0,
        moving: Vec::new(),
    };
    sim.announce();
    let period = Duration::from_secs_f64(1.0 / FRAME_RATE);
    let mut deadline = Instant::now();
    loop {
        if !sim.paused {
            let steps = sim.lp.advance(1.0 / FRAME_RATE).steps;
            sim.steps(u64::from(steps), Some(STEP_BUDGET));
        }
        sim.send_frame();
        deadline += period;
        let now = Instant::now();
        if deadline < now {
            deadline = now;
        }
        // Commands until the next frame is due.
        loop {
            let wait = deadline.saturating_duration_since(Instant::now());
            match sim.wiring.commands.recv_timeout(wait) {
                Ok(req) => {
                    if let Err(e) = sim.handle(req.command) {
                        let _ = req.reply.try_send(error_json(&e));
                    }
                }
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    }
}

impl Sim {
    /// Runs up to `n` engine steps, within `budget` of wall time when given; a failed step
    /// pauses the simulation and tells every client.
    fn steps(&mut self, n: u64, budget: Option<Duration>) {
        let start = Instant::now();
        for _ in 0..n {
            let r = with_world!(&mut self.live.world, w => w.step());
            if let Err(e) = r {
                let message = e.to_string();
                self.unstable = Some(message.clone());
                self.paused = true;
                self.broadcast_text(
                    json!({"type": "unstable", "message": message,
                           "integrator": self.live.settings.integrator.name(),
                           "dt": self.live.settings.dt})
                    .to_string(),
                );
                return;
            }
            if budget.is_some_and(|b| start.elapsed() > b) {
                return;
            }
        }
    }

    fn handle(&mut self, cmd: Command) -> Result<(), String> {
        match cmd {
            Command::Play => {
                if let Some(u) = &self.unstable {
                    return Err(format!(
                        "play refused: the simulation blew up ({u}); reset it or change its settings first"
                    ));
                }
                self.paused = false;
            }
            Command::Pause => self.paused = true,
            Command::Step(n) => {
                if let Some(u) = &self.unstable {
                    return Err(format!(
                        "step refused: the simulation blew up ({u}); reset it or change its settings first"
                    ));
                }
                self.paused = true;
                let n = n.unwrap_or_else(|| u64::from(steps_per_frame(self.live.settings.dt)));
                self.steps(n, None);
            }
            Command::Reset => self.rebuild(Settings::of(&self.scene), false)?,
            Command::Settings(change) => {
                let old = self.live.settings;
                let new = Settings {
                    integrator: change.integrator.unwrap_or(old.integrator),
                    dt: change.dt.unwrap_or(old.dt),
                    precision: change.precision.unwrap_or(old.precision),
                    wind: change.wind.unwrap_or(old.wind),
                };
                // A world that blew up has nothing worth carrying over.
                let carry = self.unstable.is_none();
                self.rebuild(new, carry)?;
            }
            Command::Scene(name) => {
                let Some((_, source)) = self.wiring.scenes.iter().find(|(n, _)| *n == name) else {
                    let names: Vec<_> =
                        self.wiring.scenes.iter().map(|(n, _)| n.as_str()).collect();
                    return Err(format!(
                        "scene: unknown scene '{name}'; expected one of: {}",
                        names.join(", ")
                    ));
                };
                let scene = source.load()?;
                let live = Live::build(&scene, Settings::of(&scene), None)?;
                self.scene = scene;
                self.scene_name = name;
                self.install(live);
            }
            Command::DragStart { particle, target } => self.live.drag_to(particle, target)?,
            Command::DragMove(target) => self.live.drag_move(target)?,
            Command::DragEnd => self.live.drag_end(),
            Command::Explode { centre, strength } => self.live.explode(centre, strength)?,
        }
        Ok(())
    }

    fn rebuild(&mut self, settings: Settings, carry: bool) -> Result<(), String> {
        let state = carry.then(|| self.live.state_f64());
        let live = Live::build(&self.scene, settings, state)?;
        self.install(live);
        Ok(())
    }

    fn install(&mut self, live: Live) {
        self.lp = new_loop(live.settings.dt);
        self.live = live;
        self.frame = 0;
        // Paused only by the blow-up: the new world runs.
        if self.unstable.take().is_some() {
            self.paused = false;
        }
        self.announce();
    }

    /// Sends the `scene` message and the topology to everyone, and keeps them for clients
    /// that connect later.
    fn announce(&mut self) {
        let s = self.live.settings;
        let (colliders, moving) = self.live.colliders_json();
        self.moving = moving;
        let names: Vec<_> = self.wiring.scenes.iter().map(|(n, _)| n.clone()).collect();
        let scene = json!({
            "type": "scene",
            "name": self.scene.name,
            "file": self.scene_name,
            "scenes": names,
            "integrators": IntegratorKind::names(),
            "settings": {
                "integrator": s.integrator.name(),
                "dt": s.dt,
                "precision": s.precision.name(),
                "wind": s.wind,
            },
            "particles": self.live.particles(),
            "springs": self.live.springs(),
            "energy_terms": self.live.energy_terms,
            "colliders": colliders,
            "moving_colliders": self.moving,
            "steps_per_frame": steps_per_frame(s.dt),
            "frame_rate": FRAME_RATE,
            "paused": self.paused,
        })
        .to_string();
        self.send_topology(Some(Arc::new(scene)));
    }

    /// Publishes a new topology (and `scene` message, when given): kept as the latest for
    /// clients that connect later and broadcast to those connected, both under the lock
    /// that a connecting client subscribes under, so each client gets it exactly once.
    fn send_topology(&mut self, scene: Option<Arc<String>>) {
        let topo = Bytes::from(self.live.topology(self.frame));
        self.springs_sent = self.live.springs();
        let mut l = self.wiring.latest.lock().expect("latest lock");
        if let Some(s) = scene {
            l.scene = Arc::clone(&s);
            let _ = self.wiring.out.send(Out::Text(s));
        }
        l.topology = topo.clone();
        l.version += 1;
        let _ = self.wiring.out.send(Out::Binary(topo));
    }

    fn broadcast_text(&self, text: String) {
        let _ = self.wiring.out.send(Out::Text(Arc::new(text)));
    }

    fn send_frame(&mut self) {
        if self.live.springs() != self.springs_sent {
            self.send_topology(None);
        }
        let energies = self.live.energy_values();
        let offsets = self.live.collider_offsets(&self.moving);
        let mut f = 0;
        if self.paused {
            f |= flags::PAUSED;
        }
        if self.unstable.is_some() {
            f |= flags::UNSTABLE;
        }
        if self.live.settings.wind {
            f |= flags::WIND;
        }
        if self.live.drag.particle().is_some() {
            f |= flags::DRAGGING;
        }
        if matches!(self.live.world, crate::live::AnyWorld::F64(_)) {
            f |= flags::F64;
        }
        let frame = self.frame;
        let moving = self.moving.len() as u32;
        let bytes = with_world!(&self.live.world, w => encode_frame(w, Header {
                kind: KIND_FRAME, frame, flags: f, t: w.time(), n: w.positions().len() as u32,
                a: energies.len() as u32, b: moving, c: w.steps() as u32 }, &energies, &offsets));
        let _ = self.wiring.out.send(Out::Binary(Bytes::from(bytes)));
        self.wiring
            .frames
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.frame = self.frame.wrapping_add(1);
    }
}

fn encode_frame<R: sprung::Real>(
    w: &sprung::World<R>,
    header: Header,
    energies: &[f32],
    offsets: &[f32],
) -> Vec<u8> {
    let x = w.positions();
    let mut out = Vec::with_capacity(40 + 12 * x.len() + 4 * energies.len() + 4 * offsets.len());
    header.write(&mut out);
    put_f32s(
        &mut out,
        x.iter()
            .flat_map(|p| sprung::real::to_f64::<R>(*p).map(|v| v as f32)),
    );
    put_f32s(&mut out, energies.iter().copied());
    put_f32s(&mut out, offsets.iter().copied());
    out
}
