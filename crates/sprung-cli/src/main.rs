//! `sprung`: run, draw, check and compare scenes from the command line.

mod commands;
mod draw;
mod interrupt;
mod output;
mod sim;
mod timeline;

use clap::{Parser, Subcommand};
use sprung::Precision;
use std::path::PathBuf;
use std::process::ExitCode;

/// Parses one option of a [`sprung::Choice`] on the command line (a clap value parser); the
/// error lists the names allowed.
pub fn choice<C: sprung::Choice + Send + Sync>(name: &str) -> Result<C, String> {
    C::parse(name).map_err(|e| e.to_string())
}

/// A particle and mass-spring physics engine.
#[derive(Parser)]
#[command(name = "sprung", version, about, long_about = None)]
struct Cli {
    /// Worker threads (default: all cores). Results are identical for any count.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// What to run instead of what the scene says.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct Overrides {
    /// Integrator (every name `IntegratorKind` knows; the help lists them).
    #[arg(long, value_parser = choice::<sprung::IntegratorKind>,
          help = format!("Integrator: {}", sprung::IntegratorKind::names().join(", ")))]
    pub integrator: Option<sprung::IntegratorKind>,
    /// Time step, seconds (the duration is kept).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Number of steps.
    #[arg(long, conflicts_with = "duration")]
    pub steps: Option<u64>,
    /// Simulated duration, seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Steps between recorded frames.
    #[arg(long)]
    pub record_every: Option<u64>,
    /// Precision: f32 or f64.
    #[arg(long, value_parser = choice::<Precision>)]
    pub precision: Option<Precision>,
    /// Run even when the stability check finds ω·dt >= 2 for an explicit integrator.
    #[arg(long)]
    pub force: bool,
    /// The energy account (dissipated and injected books, the runaway check): on or off
    /// (default: the scene's `energy`, itself on by default). Off steps at the speed of
    /// `sprung bench cloth`; the energy columns then show no dissipated or injected energy.
    #[arg(long)]
    pub energy: Option<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene; write trajectory.npz, energy.csv, energy.png and summary.json.
    Run {
        /// The scene file (TOML); with --resume, optional (checked against the checkpoint's).
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
        /// Output folder (default out/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        checkpoints: commands::run::CheckpointArgs,
        /// At this time (seconds, a whole number of steps) flip the velocities and run as
        /// many steps again, back to the start; the summary gives the distance from it.
        #[arg(long, allow_negative_numbers = true)]
        reverse_at: Option<f64>,
    },
    /// Run the built-in demo (a cloth pinned at two corners) and write demo.gif too.
    Demo {
        /// Output folder (default out/demo/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Draw a scene: an animated GIF, an MP4 video (through ffmpeg), or the last frame as PNG.
    Render(commands::render::RenderArgs),
    /// Run a scene and export its surface: one OBJ and a PC2 point cache (Blender's Mesh
    /// Cache modifier), or an OBJ or PLY file per frame.
    Export(commands::export::ExportArgs),
    /// Time a benchmark cloth: ns per particle-step, spring evaluations per second, bandwidth
    /// against the machine's stream triad, memory, and the scaling exponent over sizes.
    Bench(commands::bench::BenchArgs),
    /// The integrator lab: observed order, energy drift, reversibility and largest stable dt
    /// of every integrator on a scene; a table, lab.json and lab.png.
    Lab(commands::lab::LabArgs),
    /// The rest state of a pinned structure by critical damping and by Newton's method on
    /// the potential energy; a table, summary.json, rest_positions.npz and rest.png.
    Solve(commands::solve::SolveArgs),
    /// Validate a scene and print what it contains.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
    /// Run a scene with several integrators; print a table and write compare.png.
    Compare {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Comma-separated integrator names.
        #[arg(
            long,
            default_value = "euler,symplectic_euler,leapfrog,velocity_verlet,verlet,rk4"
        )]
        integrators: String,
        #[command(flatten)]
        overrides: Overrides,
        /// Output folder (default out/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Show a scene live in a browser: a local web server with the viewer and a WebSocket.
    Serve(commands::serve::ServeArgs),
}

/// The most worker threads allowed: 4 per core (at least 8), since more only cost memory
/// and start-up time (100,000 threads would take minutes to start).
fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    (4 * cores).max(8)
}

fn main() -> ExitCode {
    interrupt::install();
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        let max = max_threads();
        if n == 0 || n > max {
            eprintln!(
                "error: --threads {n}: allowed are 1 to {max} (4 per core on this machine, at least 8)"
            );
            return ExitCode::from(1);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot start {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    let quiet = cli.quiet || std::env::var_os("CI").is_some();
    let result = match cli.command {
        Command::Run {
            scene,
            overrides,
            out,
            checkpoints,
            reverse_at,
        } => commands::run::run(
            scene.as_deref(),
            &overrides,
            out,
            reverse_at,
            quiet,
            &checkpoints,
        ),
        Command::Demo { out } => commands::demo::run(out, quiet),
        Command::Render(args) => commands::render::run(&args, quiet),
        Command::Export(args) => commands::export::run(&args, quiet),
        Command::Check { scene } => commands::check::run(&scene),
        Command::Bench(args) => commands::bench::run(&args, quiet),
        Command::Lab(args) => commands::lab::run(&args, quiet),
        Command::Solve(args) => commands::solve::run(&args, quiet),
        Command::Compare {
            scene,
            integrators,
            overrides,
            out,
        } => commands::compare::run(&scene, &integrators, &overrides, out, quiet),
        Command::Serve(args) => commands::serve::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
