//! # sprung-serve
//!
//! `sprung serve`: a scene simulated in real time on its own thread and shown live in a
//! browser. A local web server (axum on a single-threaded tokio runtime) serves the viewer
//! built from `web/` and embedded at compile time, and streams each display frame over a
//! WebSocket as one binary message of f32 positions and energy values ([`protocol`]); the
//! browser sends small JSON control messages (play, pause, step, reset, settings, scene,
//! drag, explode). docs/serve.md is the protocol's reference.
//!
//! ```no_run
//! let server = sprung_serve::Server::start(sprung_serve::ServeOptions::default()).unwrap();
//! println!("http://{}/", server.addr());
//! server.wait();
//! ```

mod http;
mod live;
pub mod protocol;
mod sim;

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use sim::{Latest, Out, Request, SceneSource};
use tokio::sync::broadcast;

pub use http::has_viewer;
pub use sim::FRAME_RATE;

/// Frames a client may be behind before it skips to the latest (a bounded queue: a slow
/// client loses frames, never memory).
pub const CLIENT_QUEUE: usize = 4;

/// How `sprung serve` runs.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The scene shown first (`None`: `demo.toml` from `scenes_dir`, else the built-in demo).
    pub scene: Option<PathBuf>,
    /// The folder whose `*.toml` files the viewer may switch to (by name only).
    pub scenes_dir: Option<PathBuf>,
    /// Address to listen on; 127.0.0.1 (this machine only) unless asked otherwise.
    pub host: String,
    /// Port (0: any free one; [`Server::addr`] says which).
    pub port: u16,
    /// A client whose socket does not take a message within this time is dropped.
    pub send_timeout: Duration,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            scene: None,
            scenes_dir: Some(PathBuf::from("scenes")),
            host: "127.0.0.1".into(),
            port: 8080,
            send_timeout: Duration::from_secs(5),
        }
    }
}

/// Counters of a running server.
#[derive(Debug, Default)]
pub struct Stats {
    /// Clients connected now.
    pub clients: AtomicUsize,
    /// Clients dropped because they stopped reading.
    pub dropped: AtomicU64,
    /// Display frames produced.
    pub frames: Arc<AtomicU64>,
}

/// What the connection tasks share.
pub(crate) struct Shared {
    pub(crate) out: broadcast::Sender<Out>,
    pub(crate) latest: Arc<Mutex<Latest>>,
    pub(crate) commands: std::sync::mpsc::Sender<Request>,
    pub(crate) stats: Arc<Stats>,
    pub(crate) send_timeout: Duration,
}

/// A running server: the simulation thread and the web server's thread.
pub struct Server {
    addr: SocketAddr,
    stats: Arc<Stats>,
    scene: String,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    web: Option<std::thread::JoinHandle<()>>,
    sim: Option<std::thread::JoinHandle<()>>,
}

/// The `*.toml` files of `dir` by file name, sorted.
fn list_scenes(dir: &std::path::Path) -> Vec<(String, SceneSource)> {
    let mut list: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
        .filter_map(|p| {
            let name = p.file_name()?.to_str()?.to_string();
            Some((name, SceneSource::File(p)))
        })
        .collect();
    list.sort_by(|a, b| a.0.cmp(&b.0));
    list
}

fn parse_host(host: &str) -> Result<IpAddr, String> {
    if host == "localhost" {
        return Ok(IpAddr::from([127, 0, 0, 1]));
    }
    host.parse().map_err(|_| {
        format!(
            "--host '{host}': not an IP address; allowed: an IPv4 or IPv6 address such as 127.0.0.1 (this machine only, the default), 0.0.0.0 (every interface) or ::1, or localhost"
        )
    })
}

impl Server {
    /// Loads the scene, builds its world, listens, and starts the simulation and the web
    /// server; errors (a bad scene, an address in use) come before anything runs.
    pub fn start(opts: ServeOptions) -> Result<Server, String> {
        let ip = parse_host(&opts.host)?;
        let mut scenes = opts
            .scenes_dir
            .as_deref()
            .map(list_scenes)
            .unwrap_or_default();
        let (name, source) = match &opts.scene {
            Some(path) => {
                let name = path
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or("scene.toml")
                    .to_string();
                let source = SceneSource::File(path.clone());
                // The file given is one of the list (in place of a namesake there).
                scenes.retain(|(n, _)| *n != name);
                scenes.push((name.clone(), source.clone()));
                scenes.sort_by(|a, b| a.0.cmp(&b.0));
                (name, source)
            }
            None => match scenes.iter().find(|(n, _)| n == "demo.toml") {
                Some((n, s)) => (n.clone(), s.clone()),
                None => {
                    scenes.push(("demo.toml".into(), SceneSource::Demo));
                    ("demo.toml".into(), SceneSource::Demo)
                }
            },
        };
        let scene = source.load()?;
        let live = sim::first_world(&scene)?;

        let addr = SocketAddr::new(ip, opts.port);
        let listener = std::net::TcpListener::bind(addr)
            .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;

        let stats = Arc::new(Stats::default());
        let (out, _) = broadcast::channel(CLIENT_QUEUE);
        let latest = Arc::new(Mutex::new(Latest::default()));
        let (cmd_tx, cmd_rx) = std::sync::mpsc::channel();
        let wiring = sim::Wiring {
            commands: cmd_rx,
            out: out.clone(),
            latest: Arc::clone(&latest),
            scenes,
            frames: Arc::clone(&stats.frames),
        };
        let scene_label = scene.name.clone();
        let sim = std::thread::Builder::new()
            .name("sprung-sim".into())
            .spawn(move || sim::run(wiring, name, scene, live))
            .map_err(|e| format!("cannot start the simulation thread: {e}"))?;

        let shared = Arc::new(Shared {
            out,
            latest,
            commands: cmd_tx,
            stats: Arc::clone(&stats),
            send_timeout: opts.send_timeout,
        });
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let web = std::thread::Builder::new()
            .name("sprung-web".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .expect("a tokio runtime");
                rt.block_on(async move {
                    let listener =
                        tokio::net::TcpListener::from_std(listener).expect("listener to tokio");
                    let app = http::router(shared);
                    let _ = axum::serve(listener, app)
                        .with_graceful_shutdown(async {
                            let _ = stop_rx.await;
                        })
                        .await;
                });
                // `shared` (and with it the command channel) is gone: the simulation ends.
            })
            .map_err(|e| format!("cannot start the web server thread: {e}"))?;
        Ok(Server {
            addr,
            stats,
            scene: scene_label,
            stop: Some(stop_tx),
            web: Some(web),
            sim: Some(sim),
        })
    }

    /// The address it listens on.
    #[must_use]
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The name of the scene shown first.
    #[must_use]
    pub fn scene_name(&self) -> &str {
        &self.scene
    }

    /// Clients connected now.
    #[must_use]
    pub fn clients(&self) -> usize {
        self.stats.clients.load(Ordering::Relaxed)
    }

    /// Clients dropped so far because they stopped reading.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.stats.dropped.load(Ordering::Relaxed)
    }

    /// Display frames produced so far.
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.stats.frames.load(Ordering::Relaxed)
    }

    /// Blocks until the server stops (it does not by itself).
    pub fn wait(mut self) {
        if let Some(w) = self.web.take() {
            let _ = w.join();
        }
    }

    /// Stops the web server (closing every connection) and the simulation, and waits for
    /// both.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(w) = self.web.take() {
            let _ = w.join();
        }
        if let Some(s) = self.sim.take() {
            let _ = s.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shutdown();
    }
}
