//! `sprung serve`: the scene live in a browser (crates/sprung-serve); runs until SIGINT or
//! SIGTERM.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `sprung serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The scene shown first (default: scenes/demo.toml, else the built-in demo).
    pub scene: Option<PathBuf>,
    /// Port to listen on (0: any free port).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on: 127.0.0.1 is this machine only; 0.0.0.0 opens it to the network.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Folder of the scenes the viewer may switch to (by file name).
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
}

pub fn run(a: &ServeArgs) -> Result<ExitCode, String> {
    let opts = sprung_serve::ServeOptions {
        scene: a.scene.clone(),
        scenes_dir: Some(a.scenes.clone()),
        host: a.host.clone(),
        port: a.port,
        ..Default::default()
    };
    let server = sprung_serve::Server::start(opts)?;
    println!(
        "sprung serve: http://{}/ ({}; Ctrl-C stops)",
        server.addr(),
        server.scene_name()
    );
    if !sprung_serve::has_viewer() {
        eprintln!(
            "note: the viewer was not built into this binary; the page says how (npm ci && npm run build in web/)"
        );
    }
    while crate::interrupt::pending().is_none() {
        std::thread::sleep(Duration::from_millis(100));
    }
    server.stop();
    Ok(ExitCode::SUCCESS)
}
