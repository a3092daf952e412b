//! The web server: the embedded viewer, `/api/status`, and `/ws`, where each client gets
//! every frame (or, when it falls behind, the latest ones) and sends control messages.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::Router;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use tokio::sync::{broadcast, mpsc};

use crate::Shared;
use crate::protocol::{MAX_FRAME_READ, MAX_MESSAGE, Session};
use crate::sim::{Out, Request, error_json};

include!(concat!(env!("OUT_DIR"), "/assets.rs"));

/// Whether the viewer was built into this binary.
#[must_use]
pub fn has_viewer() -> bool {
    ASSETS.iter().any(|(p, _, _)| *p == "/index.html")
}

/// The routes.
pub fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/ws", get(ws))
        .route("/api/status", get(status))
        .fallback(get(asset))
        .with_state(shared)
}

const NOT_BUILT: &str = "<!doctype html><meta charset=utf-8><title>sprung serve</title>
<body style=\"font:16px sans-serif;max-width:40em;margin:3em auto\">
<h1>sprung serve is running, but its viewer was not built</h1>
<p>The page is built from <code>web/</code> and embedded in the binary when it is compiled.
Build it, then the command again:</p>
<pre>cd web &amp;&amp; npm ci &amp;&amp; npm run build &amp;&amp; cd ..
cargo run --release -- serve</pre>
<p>The simulation is running meanwhile: its WebSocket is <code>/ws</code>
(docs/serve.md describes the protocol).</p>";

async fn asset(uri: Uri) -> Response {
    let path = match uri.path() {
        "/" => "/index.html",
        p => p,
    };
    if let Some((_, mime, bytes)) = ASSETS.iter().find(|(p, _, _)| *p == path) {
        return ([(header::CONTENT_TYPE, *mime)], *bytes).into_response();
    }
    if path == "/index.html" {
        return (
            [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
            NOT_BUILT,
        )
            .into_response();
    }
    (StatusCode::NOT_FOUND, format!("no such file: {path}\n")).into_response()
}

async fn status(State(s): State<Arc<Shared>>) -> Response {
    let st = &s.stats;
    let body = serde_json::json!({
        "clients": st.clients.load(Ordering::Relaxed),
        "dropped": st.dropped.load(Ordering::Relaxed),
        "frames": st.frames.load(Ordering::Relaxed),
        "viewer": has_viewer(),
    });
    (
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

async fn ws(upgrade: WebSocketUpgrade, State(s): State<Arc<Shared>>) -> Response {
    upgrade
        .max_message_size(MAX_FRAME_READ)
        .max_frame_size(MAX_FRAME_READ)
        .on_upgrade(move |socket| client(socket, s))
}

/// Why a client's connection ended.
enum End {
    /// It closed, or the connection failed.
    Closed,
    /// A send did not finish within the timeout: it is not reading.
    Stalled,
}

async fn send(socket: &mut WebSocket, msg: Message, timeout: Duration) -> Result<(), End> {
    match tokio::time::timeout(timeout, socket.send(msg)).await {
        Ok(Ok(())) => Ok(()),
        Ok(Err(_)) => Err(End::Closed),
        Err(_) => Err(End::Stalled),
    }
}

fn to_message(out: Out) -> Message {
    match out {
        Out::Text(t) => Message::Text(t.as_str().into()),
        Out::Binary(b) => Message::Binary(b),
    }
}

/// Sends the latest `scene` message and topology when they changed since `sent`.
async fn catch_up(socket: &mut WebSocket, s: &Shared, sent: &mut u64) -> Result<(), End> {
    let latest = {
        let l = s.latest.lock().expect("latest lock");
        (l.scene.clone(), l.topology.clone(), l.version)
    };
    send_latest(socket, s, sent, latest).await
}

/// Sends `scene` and `topo` unless `version` was already sent.
async fn send_latest(
    socket: &mut WebSocket,
    s: &Shared,
    sent: &mut u64,
    (scene, topo, version): (Arc<String>, Bytes, u64),
) -> Result<(), End> {
    if version == *sent {
        return Ok(());
    }
    *sent = version;
    send(socket, Message::Text(scene.as_str().into()), s.send_timeout).await?;
    send(socket, Message::Binary(topo), s.send_timeout).await
}

async fn client(mut socket: WebSocket, s: Arc<Shared>) {
    s.stats.clients.fetch_add(1, Ordering::Relaxed);
    // Subscribed under the lock the simulation publishes a scene under: what it publishes
    // is either in this copy of the latest or among the frames received, never neither.
    let (mut frames, latest) = {
        let l = s.latest.lock().expect("latest lock");
        (
            s.out.subscribe(),
            (l.scene.clone(), l.topology.clone(), l.version),
        )
    };
    let end = serve_client(&mut socket, &s, &mut frames, latest).await;
    if matches!(end, End::Stalled) {
        s.stats.dropped.fetch_add(1, Ordering::Relaxed);
    }
    s.stats.clients.fetch_sub(1, Ordering::Relaxed);
}

async fn serve_client(
    socket: &mut WebSocket,
    s: &Arc<Shared>,
    frames: &mut broadcast::Receiver<Out>,
    latest: (Arc<String>, Bytes, u64),
) -> End {
    let (reply_tx, mut replies) = mpsc::channel::<String>(16);
    let mut session = Session::default();
    let mut sent = 0;
    if let Err(e) = send_latest(socket, s, &mut sent, latest).await {
        return e;
    }
    loop {
        let step = tokio::select! {
            m = socket.recv() => match m {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return End::Closed,
                Some(Ok(Message::Text(t))) => match session.parse(t.as_str()) {
                    Ok(command) => {
                        let req = Request { command, reply: reply_tx.clone() };
                        if s.commands.send(req).is_err() {
                            return End::Closed;
                        }
                        Ok(())
                    }
                    Err(e) => send(socket, Message::Text(error_json(&e).into()), s.send_timeout).await,
                },
                Some(Ok(Message::Binary(b))) => {
                    let e = if b.len() > MAX_MESSAGE {
                        format!("message of {} bytes refused: the limit is {MAX_MESSAGE} bytes (and control messages are JSON text)", b.len())
                    } else {
                        "binary message refused: control messages are JSON text (docs/serve.md)".to_string()
                    };
                    send(socket, Message::Text(error_json(&e).into()), s.send_timeout).await
                }
                Some(Ok(_)) => Ok(()),
            },
            f = frames.recv() => match f {
                Ok(out) => send(socket, to_message(out), s.send_timeout).await,
                // Behind: the oldest frames were dropped; the scene and topology may have
                // been among them.
                Err(broadcast::error::RecvError::Lagged(_)) => catch_up(socket, s, &mut sent).await,
                Err(broadcast::error::RecvError::Closed) => return End::Closed,
            },
            Some(r) = replies.recv() => send(socket, Message::Text(r.into()), s.send_timeout).await,
        };
        if let Err(e) = step {
            return e;
        }
    }
}
