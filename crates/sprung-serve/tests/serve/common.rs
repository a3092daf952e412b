//! Shared helpers: scenes written to a temporary folder, a server on them, a client that
//! reads frames and messages.

use std::path::PathBuf;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use sprung_serve::protocol::{Header, KIND_FRAME, KIND_TOPOLOGY};
use sprung_serve::{ServeOptions, Server};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A cloth of `n` × `n` particles pinned at two corners under gravity, `dt` seconds a step.
pub fn cloth_scene(name: &str, n: usize, dt: f64) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sprung-serve-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    let text = format!(
        r#"name = "{name}"
[simulation]
integrator = "symplectic_euler"
dt = {dt}
steps = 10
precision = "f32"

[[cloths]]
name = "cloth"
origin = [0.0, 1.0, 0.0]
plane = "xz"
width = {n}
height = {n}
spacing = 0.1
particle_mass = 0.01
structural = {{ stiffness = 200.0, damping = 0.05 }}
pins = "corners_first_row"

[[forces]]
type = "gravity"
"#
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// A server on an ephemeral port of 127.0.0.1 showing `scene`.
pub fn server(scene: PathBuf, send_timeout: Duration) -> Server {
    Server::start(ServeOptions {
        scene: Some(scene),
        scenes_dir: None,
        host: "127.0.0.1".into(),
        port: 0,
        send_timeout,
    })
    .expect("the server starts")
}

/// A WebSocket client.
pub struct Client {
    pub ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    seq: u64,
}

/// What a client received.
#[derive(Debug)]
pub enum Received {
    Text(serde_json::Value),
    Frame(Header, Vec<u8>),
    Topology(Header, Vec<u8>),
}

pub const WAIT: Duration = Duration::from_secs(10);

impl Client {
    pub async fn connect(server: &Server) -> Client {
        let url = format!("ws://{}/ws", server.addr());
        let (ws, _) = tokio_tungstenite::connect_async(url)
            .await
            .expect("connects");
        Client { ws, seq: 0 }
    }

    /// The next message (panics after `WAIT`).
    pub async fn next(&mut self) -> Received {
        loop {
            let m = tokio::time::timeout(WAIT, self.ws.next())
                .await
                .expect("a message within the wait")
                .expect("the stream is open")
                .expect("no error");
            match m {
                Message::Text(t) => return Received::Text(serde_json::from_str(&t).unwrap()),
                Message::Binary(b) => {
                    let h = Header::read(&b).expect("a valid header");
                    return match h.kind {
                        KIND_FRAME => Received::Frame(h, b.to_vec()),
                        KIND_TOPOLOGY => Received::Topology(h, b.to_vec()),
                        k => panic!("unknown kind {k}"),
                    };
                }
                _ => {}
            }
        }
    }

    /// The next state frame, skipping other messages (panics after `WAIT` in all).
    pub async fn frame(&mut self) -> (Header, Vec<u8>) {
        let end = tokio::time::Instant::now() + WAIT;
        loop {
            assert!(
                tokio::time::Instant::now() < end,
                "no frame within {WAIT:?}"
            );
            if let Received::Frame(h, b) = self.next().await {
                return (h, b);
            }
        }
    }

    /// The next text message of `type`, skipping frames and other messages (panics after
    /// `WAIT` in all, so that a reply that never comes fails the test instead of waiting
    /// forever while frames keep arriving).
    pub async fn text(&mut self, kind: &str) -> serde_json::Value {
        let end = tokio::time::Instant::now() + WAIT;
        loop {
            assert!(
                tokio::time::Instant::now() < end,
                "no {kind:?} message within {WAIT:?}"
            );
            if let Received::Text(v) = self.next().await
                && v["type"] == kind
            {
                return v;
            }
        }
    }

    /// Sends raw text.
    pub async fn send_raw(&mut self, text: String) {
        self.ws.send(Message::Text(text.into())).await.unwrap();
    }

    /// Sends a JSON object with the next `seq` added.
    pub async fn send(&mut self, mut v: serde_json::Value) {
        self.seq += 1;
        v["seq"] = self.seq.into();
        self.send_raw(v.to_string()).await;
    }

    /// Sends `v` and returns the error message it gets.
    pub async fn error_for(&mut self, text: String) -> String {
        self.send_raw(text).await;
        self.text("error").await["message"]
            .as_str()
            .unwrap()
            .to_string()
    }
}

/// The positions of a frame as f32 triples.
pub fn positions(h: &Header, b: &[u8]) -> Vec<[f32; 3]> {
    let f = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    (0..h.n as usize)
        .map(|i| {
            let o = 40 + 12 * i;
            [f(o), f(o + 4), f(o + 8)]
        })
        .collect()
}

/// The energy values of a frame.
pub fn energies(h: &Header, b: &[u8]) -> Vec<f32> {
    let start = 40 + 12 * h.n as usize;
    (0..h.a as usize)
        .map(|k| {
            let o = start + 4 * k;
            f32::from_le_bytes(b[o..o + 4].try_into().unwrap())
        })
        .collect()
}
