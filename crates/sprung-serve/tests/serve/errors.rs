//! Bad control messages get an error naming what is wrong and what is allowed, and the
//! simulation goes on.

use crate::common::{Client, cloth_scene, server};
use futures_util::SinkExt;
use serde_json::json;
use std::time::Duration;
use tokio_tungstenite::tungstenite::Message;

#[tokio::test]
async fn bad_messages_get_errors_and_frames_continue() {
    let srv = server(
        cloth_scene("errors", 6, 1.0 / 600.0),
        Duration::from_secs(5),
    );
    let mut c = Client::connect(&srv).await;
    let scene = c.text("scene").await;
    assert_eq!(scene["particles"], 36);
    let (before, _) = c.frame().await;

    let e = c.error_for("{not json".into()).await;
    assert!(e.starts_with("message is not JSON: "), "{e}");
    let e = c.error_for("[1, 2]".into()).await;
    assert_eq!(
        e,
        "message must be a JSON object like {\"type\": \"play\", \"seq\": 1}"
    );
    let e = c.error_for(json!({"seq": 1}).to_string()).await;
    assert_eq!(
        e,
        "message has no string \"type\"; expected one of: play, pause, step, reset, settings, scene, drag_start, drag_move, drag_end, explode"
    );
    let e = c.error_for(json!({"type": "play"}).to_string()).await;
    assert_eq!(
        e,
        "message has no \"seq\" (a number that increases with each message)"
    );
    let e = c
        .error_for(json!({"type": "fly", "seq": 1}).to_string())
        .await;
    assert!(
        e.starts_with("unknown message type 'fly'; expected one of: play,"),
        "{e}"
    );

    // Out of order: seq must increase; a refused message does not take its seq.
    c.send_raw(json!({"type": "play", "seq": 5}).to_string())
        .await;
    let e = c
        .error_for(json!({"type": "play", "seq": 5}).to_string())
        .await;
    assert_eq!(
        e,
        "message out of order: seq 5 after seq 5; each message's seq must be greater than the last"
    );
    let e = c
        .error_for(json!({"type": "play", "seq": 3}).to_string())
        .await;
    assert!(
        e.starts_with("message out of order: seq 3 after seq 5"),
        "{e}"
    );
    let e = c
        .error_for(json!({"type": "drag_move", "seq": 6, "target": [0, 0, 0]}).to_string())
        .await;
    assert_eq!(
        e,
        "message out of order: drag_move without a drag_start before it"
    );

    // Fields.
    let e = c
        .error_for(json!({"type": "settings", "seq": 7, "integrator": "magic"}).to_string())
        .await;
    assert!(
        e.starts_with("settings: unknown integrator 'magic'; expected one of: euler,"),
        "{e}"
    );
    let e = c
        .error_for(json!({"type": "settings", "seq": 8, "dt": -1}).to_string())
        .await;
    assert_eq!(
        e,
        "settings: \"dt\" must be a number of seconds in (0, 1], got -1"
    );
    let e = c
        .error_for(json!({"type": "pause", "seq": 9, "speed": 2}).to_string())
        .await;
    assert_eq!(e, "pause: unknown key 'speed'; allowed: type, seq");
    let e = c
        .error_for(json!({"type": "explode", "seq": 10, "centre": [0, "x", 0]}).to_string())
        .await;
    assert_eq!(
        e,
        "explode: \"centre\" must be three finite numbers [x, y, z] in metres, got [0,\"x\",0]"
    );
    let e = c
        .error_for(json!({"type": "scene", "seq": 11, "name": "../../etc/passwd"}).to_string())
        .await;
    assert_eq!(
        e,
        "scene: unknown scene '../../etc/passwd'; expected one of: errors.toml"
    );
    // Checked by the simulation: the particle must exist.
    let e = c
        .error_for(
            json!({"type": "drag_start", "seq": 12, "particle": 36, "target": [0, 0, 0]})
                .to_string(),
        )
        .await;
    assert_eq!(
        e,
        "drag_start: particle 36 does not exist (the scene has 36: 0 to 35)"
    );

    // Oversized, as text and as binary, and binary at all.
    let big = format!(
        "{{\"type\": \"play\", \"seq\": 13, \"pad\": \"{}\"}}",
        "x".repeat(70_000)
    );
    let len = big.len();
    let e = c.error_for(big).await;
    assert_eq!(
        e,
        format!("message of {len} bytes refused: the limit is 65536 bytes")
    );
    c.ws.send(Message::Binary(vec![0u8; 100_000].into()))
        .await
        .unwrap();
    let e = c.text("error").await["message"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with("message of 100000 bytes refused: the limit is 65536 bytes"),
        "{e}"
    );
    c.ws.send(Message::Binary(vec![1u8, 2, 3].into()))
        .await
        .unwrap();
    let e = c.text("error").await["message"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(
        e,
        "binary message refused: control messages are JSON text (docs/serve.md)"
    );

    // The simulation never stopped: frames keep coming, time advancing.
    let (after, _) = c.frame().await;
    assert!(after.frame > before.frame);
    assert!(after.t > before.t, "{} then {}", before.t, after.t);
    assert_eq!(srv.clients(), 1);
}
