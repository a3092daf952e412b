//! `sprung serve` end to end: it says where it listens, serves the page and its status, stops
//! cleanly on SIGTERM, and refuses a bad host or scene before listening.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn get(addr: &str, path: &str) -> String {
    let mut s = std::net::TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn serve_listens_serves_and_stops_on_sigterm() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(["serve", "scenes/cloth.toml", "--port", "0"])
        .current_dir(workspace())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("sprung runs");
    // Kept open to the end: a closed stdout would end the server at its next line.
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    assert!(
        line.starts_with("sprung serve: http://127.0.0.1:"),
        "{line}"
    );
    assert!(line.contains("(cloth; Ctrl-C stops)"), "{line}");
    let addr = line
        .trim_start_matches("sprung serve: http://")
        .split('/')
        .next()
        .unwrap()
        .to_string();

    let page = get(&addr, "/");
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.contains("<title>sprung serve</title>"));
    let missing = get(&addr, "/no/such/file.js");
    assert!(missing.starts_with("HTTP/1.1 404"), "{missing}");
    // The simulation is producing frames with no client connected (polled for up to 10 s:
    // a busy machine may run the simulation thread slowly).
    let waited = Instant::now();
    let v = loop {
        std::thread::sleep(Duration::from_millis(100));
        let status = get(&addr, "/api/status");
        let body = status.split("\r\n\r\n").nth(1).unwrap();
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        if v["frames"].as_u64().unwrap() > 3 || waited.elapsed() > Duration::from_secs(10) {
            break v;
        }
    };
    assert_eq!(v["clients"], 0);
    assert!(v["frames"].as_u64().unwrap() > 3, "{v}");

    let k = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "still running 5 s after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    drop(stdout);
}

#[test]
fn serve_refuses_a_bad_host_and_a_bad_scene() {
    let o = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(["serve", "--host", "nowhere", "--port", "0"])
        .current_dir(workspace())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: --host 'nowhere': not an IP address; allowed: an IPv4 or IPv6 address such as 127.0.0.1 (this machine only, the default), 0.0.0.0 (every interface) or ::1, or localhost"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_sprung"))
        .args(["serve", "scenes/no_such.toml", "--port", "0"])
        .current_dir(workspace())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("error: scenes/no_such.toml") && err.contains("cannot read the scene file"),
        "{err}"
    );
}
