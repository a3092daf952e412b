//! Many clients at once, and a client that stops reading.

use crate::common::{Client, cloth_scene, positions, server};
use std::io::Write;
use std::time::{Duration, Instant};

#[tokio::test]
async fn a_hundred_clients_all_get_frames() {
    let srv = server(
        cloth_scene("hundred", 5, 1.0 / 600.0),
        Duration::from_secs(5),
    );
    let mut clients = Vec::new();
    for _ in 0..100 {
        clients.push(Client::connect(&srv).await);
    }
    // Every client reads three consecutive-or-later frames, all at once.
    let tasks: Vec<_> = clients
        .into_iter()
        .map(|mut c| {
            tokio::spawn(async move {
                let mut last = None;
                for _ in 0..3 {
                    let (h, b) = c.frame().await;
                    assert_eq!(h.n, 25);
                    assert_eq!(positions(&h, &b).len(), 25);
                    if let Some(l) = last {
                        assert!(h.frame > l, "frame {} after {l}", h.frame);
                    }
                    last = Some(h.frame);
                }
                c
            })
        })
        .collect();
    let mut kept = Vec::new();
    for t in tasks {
        kept.push(t.await.expect("each client got three frames"));
    }
    assert_eq!(srv.clients(), 100);
    assert_eq!(srv.dropped(), 0);
}

#[tokio::test]
async fn a_client_that_stops_reading_is_dropped_and_others_go_on() {
    // 150 × 150 particles: 270 kB a frame, so the stalled socket's buffers fill fast.
    let srv = server(
        cloth_scene("stall", 150, 1.0 / 60.0),
        Duration::from_millis(300),
    );
    // A WebSocket handshake, then never a read.
    let mut stalled = std::net::TcpStream::connect(srv.addr()).unwrap();
    write!(
        stalled,
        "GET /ws HTTP/1.1\r\nHost: {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
        srv.addr()
    )
    .unwrap();
    let mut reader = Client::connect(&srv).await;
    let start = Instant::now();
    let mut frames = 0;
    while srv.dropped() == 0 {
        reader.frame().await;
        frames += 1;
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the stalled client was not dropped within 10 s ({frames} frames read)"
        );
    }
    assert_eq!(srv.dropped(), 1);
    // The reader still gets new frames after the drop.
    let (a, _) = reader.frame().await;
    let (b, _) = reader.frame().await;
    assert!(b.frame > a.frame);
    assert_eq!(srv.clients(), 1);
    drop(stalled);
}
