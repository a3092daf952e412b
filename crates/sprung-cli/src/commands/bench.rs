//! `sprung bench`: times a benchmark cloth and reports what the step costs against what the
//! machine can move.
//!
//! The cloth is the one of bench/cloth.toml: an n × n grid lying flat, structural, shear and
//! bending springs, two corners pinned, gravity, no collisions. Each size is built, stepped
//! `steps` times (the first step, which allocates the scratch arrays, is timed apart), and
//! reported: time per step, nanoseconds per particle-step, spring evaluations per second, the
//! bytes a step must move and the bandwidth that implies, the machine's stream-triad
//! bandwidth measured in the same run, the sag of the free corners, and the peak memory.
//! With several sizes it also fits the exponent of time against particle count.

use std::io::Write;
use std::time::Instant;

use rayon::prelude::*;
use sprung::forces::Gravity;
use sprung::{
    ClothDesc, IntegratorKind, ModelBuilder, Real, SpringParams, StepSettings, Vector3, World,
};

use std::process::ExitCode;

mod stiff;

/// What `sprung bench` was asked for.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchArgs {
    /// Benchmark scene: `cloth` (soft springs, an explicit integrator) or `stiff-cloth`
    /// (inextensible, the XPBD solver; bench/stiff.rs).
    #[arg(default_value = "cloth")]
    pub scene: String,
    /// stiff-cloth: XPBD substeps per frame.
    #[arg(long)]
    pub substeps: Option<u32>,
    /// stiff-cloth: projections of every constraint per substep.
    #[arg(long)]
    pub iterations: Option<u32>,
    /// stiff-cloth: long-range attachments to the pins, `on` or `off`.
    #[arg(long)]
    pub tethers: Option<String>,
    /// stiff-cloth: the rows and columns solved chain by chain, directly, `on` or `off`.
    #[arg(long)]
    pub chains: Option<String>,
    /// stiff-cloth: frames of 1/60 s (the first is timed with the rest).
    #[arg(long)]
    pub frames: Option<u64>,
    /// Comma-separated grid sizes n (n × n particles).
    #[arg(long, default_value = "256", value_delimiter = ',')]
    pub n: Vec<usize>,
    /// Steps per size.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// Precision: f32 or f64.
    #[arg(long, default_value = "f32", value_parser = crate::choice::<sprung::Precision>)]
    pub precision: sprung::Precision,
    /// Integrator.
    #[arg(long, default_value = "symplectic_euler")]
    pub integrator: String,
    /// Time step, seconds.
    #[arg(long, default_value_t = 1.0 / 600.0)]
    pub dt: f64,
    /// Distance between neighbours, metres.
    #[arg(long, default_value_t = 0.01)]
    pub spacing: f64,
    /// Mass of each particle, kilograms.
    #[arg(long, default_value_t = 0.001)]
    pub mass: f64,
    /// Structural spring stiffness, N/m.
    #[arg(long, default_value_t = 50.0)]
    pub k_structural: f64,
    /// Structural spring damping, N·s/m.
    #[arg(long, default_value_t = 0.01)]
    pub kd_structural: f64,
    /// Shear spring stiffness, N/m.
    #[arg(long, default_value_t = 20.0)]
    pub k_shear: f64,
    /// Shear spring damping, N·s/m.
    #[arg(long, default_value_t = 0.005)]
    pub kd_shear: f64,
    /// Bending spring stiffness, N/m.
    #[arg(long, default_value_t = 5.0)]
    pub k_bending: f64,
    /// Bending spring damping, N·s/m.
    #[arg(long, default_value_t = 0.0)]
    pub kd_bending: f64,
    /// Gravity along −y, m/s².
    #[arg(long, default_value_t = 9.81)]
    pub gravity: f64,
    /// Run the generic step (forces, then the integrator) instead of the fused one.
    #[arg(long)]
    pub generic: bool,
    /// The energy account (dissipated and injected books, the runaway check), `on` or
    /// `off`: off by default, the benchmark's setting; `on` is what `sprung run` does
    /// unless the scene says `energy = "off"`.
    #[arg(long, default_value = "off")]
    pub energy: String,
    /// Skip the stream-triad bandwidth measurement.
    #[arg(long)]
    pub no_stream: bool,
    /// One JSON object per size on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One size's figures.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    engine: &'static str,
    version: String,
    n: usize,
    particles: usize,
    springs: usize,
    steps: u64,
    ms_per_step: f64,
    ns_per_particle_step: f64,
    sag_m: f64,
    threads: usize,
    precision: String,
    integrator: String,
    fused: bool,
    /// Whether the energy account was kept (`--energy`).
    energy: bool,
    /// The SIMD level the spring sum ran at (`SPRUNG_SIMD` picks one).
    simd: String,
    first_step_ms: f64,
    spring_evals_per_s: f64,
    bytes_per_step: f64,
    achieved_gb_s: f64,
    stream_gb_s: Option<f64>,
    bandwidth_ratio: Option<f64>,
    peak_rss_build_bytes: Option<u64>,
    peak_rss_step_bytes: Option<u64>,
    rss_budget_bytes: f64,
    note: String,
}

/// Runs `sprung bench`.
pub fn run(args: &BenchArgs, quiet: bool) -> Result<ExitCode, String> {
    if args.scene == "stiff-cloth" {
        return stiff::run(args, quiet);
    }
    if args.scene != "cloth" {
        return Err(format!(
            "unknown benchmark scene {:?}; the built-in ones are \"cloth\" and \"stiff-cloth\"",
            args.scene
        ));
    }
    let given = [
        ("--substeps", args.substeps.is_some()),
        ("--iterations", args.iterations.is_some()),
        ("--tethers", args.tethers.is_some()),
        ("--chains", args.chains.is_some()),
        ("--frames", args.frames.is_some()),
    ];
    if let Some((flag, _)) = given.iter().find(|g| g.1) {
        return Err(format!(
            "{flag} is an option of `sprung bench stiff-cloth`, not of `sprung bench cloth`"
        ));
    }
    if args.n.iter().any(|&n| n < 3) {
        return Err("--n: every grid size must be at least 3".to_string());
    }
    if args.steps < 2 {
        return Err("--steps must be at least 2 (the first step is timed apart)".to_string());
    }
    let kind = IntegratorKind::from_name(&args.integrator).map_err(|e| e.to_string())?;
    super::on_off("--energy", &args.energy)?;
    let mut rows = Vec::new();
    for &n in &args.n {
        if !quiet && !args.json {
            eprintln!("bench: cloth {n}×{n}, {} steps…", args.steps);
        }
        let row = match args.precision {
            sprung::Precision::F32 => cloth_run::<f32>(args, n, kind)?,
            sprung::Precision::F64 => cloth_run::<f64>(args, n, kind)?,
        };
        rows.push(row);
    }
    let stream = if args.no_stream {
        None
    } else {
        if !quiet && !args.json {
            eprintln!("bench: stream triad…");
        }
        Some(stream_triad_gb_s())
    };
    for r in &mut rows {
        r.stream_gb_s = stream;
        r.bandwidth_ratio = stream.map(|s| r.achieved_gb_s / s);
    }
    let out = std::io::stdout();
    let mut out = out.lock();
    if args.json {
        for r in &rows {
            let line = serde_json::to_string(r).map_err(|e| e.to_string())?;
            writeln!(out, "{line}").map_err(|e| e.to_string())?;
        }
    } else {
        print_table(&mut out, &rows).map_err(|e| e.to_string())?;
        if rows.len() >= 2 {
            let (slope, lo, hi) = fit_exponent(&rows);
            writeln!(
                out,
                "\ntime per step ∝ particles^{slope:.3} (least squares over {lo}–{hi} particles)"
            )
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Builds, times and measures one cloth.
fn cloth_run<R: Real>(
    args: &BenchArgs,
    n: usize,
    kind: IntegratorKind,
) -> Result<BenchRow, String> {
    let rss_before = rss_bytes("VmRSS");
    reset_peak_rss();
    let mut b = ModelBuilder::new();
    // The benchmark cloth (`ClothDesc::bench`, whose values are the options' defaults) with
    // the values asked for.
    b.cloth(&ClothDesc {
        spacing: args.spacing,
        particle_mass: args.mass,
        structural: SpringParams::new(args.k_structural, args.kd_structural),
        shear: Some(SpringParams::new(args.k_shear, args.kd_shear)),
        // A family with no stiffness and no damping exerts no force: not built.
        bending: (args.k_bending != 0.0 || args.kd_bending != 0.0)
            .then(|| SpringParams::new(args.k_bending, args.kd_bending)),
        ..ClothDesc::bench(n)
    })
    .map_err(|e| e.to_string())?;
    let (model, state) = b.finalize::<R>().map_err(|e| e.to_string())?;
    let settings = StepSettings {
        dt: args.dt,
        energy_tracking: super::on_off("--energy", &args.energy)?,
        fused: !args.generic,
        ..StepSettings::default()
    };
    let mut w = World::with_settings(model, state, kind, settings).map_err(|e| e.to_string())?;
    w.add_force(Box::new(Gravity::new([0.0, -args.gravity, 0.0])));
    let peak_build = rss_bytes("VmHWM");
    reset_peak_rss();
    let corners = [(n - 1) * n, n * n - 1];
    let y0: Vec<f64> = corners
        .iter()
        .map(|&i| w.positions()[i].to_array()[1].as_f64())
        .collect();

    let t0 = Instant::now();
    w.step().map_err(|e| e.to_string())?;
    let first = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    w.step_n(args.steps - 1).map_err(|e| e.to_string())?;
    let rest = t1.elapsed().as_secs_f64();
    let peak_step = rss_bytes("VmHWM");

    let sag = corners
        .iter()
        .zip(&y0)
        .map(|(&i, y)| y - w.positions()[i].to_array()[1].as_f64())
        .sum::<f64>()
        / 2.0;
    let (particles, springs) = (w.model().particle_count(), w.model().springs.len());
    let sec = rest / (args.steps - 1) as f64;
    let bytes = bytes_per_step(particles, springs, size_of::<R>());
    // Both Eulers take the fused pass (`FusedUpdate`); the other integrators the generic one.
    let fused = !args.generic && kind.is_fused();
    Ok(BenchRow {
        engine: "sprung",
        version: env!("CARGO_PKG_VERSION").to_string(),
        n,
        particles,
        springs,
        steps: args.steps,
        ms_per_step: sec * 1e3,
        ns_per_particle_step: sec * 1e9 / particles as f64,
        sag_m: sag,
        threads: rayon::current_num_threads(),
        precision: args.precision.name().to_string(),
        integrator: kind.name().to_string(),
        fused,
        energy: settings.energy_tracking,
        simd: sprung::simd_level_name().to_string(),
        first_step_ms: first * 1e3,
        spring_evals_per_s: springs as f64 / sec,
        bytes_per_step: bytes,
        achieved_gb_s: bytes / sec / 1e9,
        stream_gb_s: None,
        bandwidth_ratio: None,
        peak_rss_build_bytes: peak_build.zip(rss_before).map(|(p, b)| p.saturating_sub(b)),
        peak_rss_step_bytes: peak_step.zip(rss_before).map(|(p, b)| p.saturating_sub(b)),
        rss_budget_bytes: 100.0 * particles as f64 + 24.0 * springs as f64,
        note: if fused {
            "fused spring gather + update".into()
        } else {
            "generic step".into()
        },
    })
}

/// The bytes one step must move between memory and the cores (docs/performance.md): each
/// particle's position and velocity read and written and its inverse mass read
/// (5 words), and each spring's two end indices (u32) and stiffness, rest length and damping
/// read (3 words).
#[must_use]
pub fn bytes_per_step(particles: usize, springs: usize, word: usize) -> f64 {
    let per_particle = (2 * 3 * 2 + 1) * word; // x, v read + write; inv_mass
    let per_spring = 2 * 4 + 3 * word;
    (particles * per_particle + springs * per_spring) as f64
}

/// Stream triad a[i] = b[i] + s·c[i] over three arrays of 2²⁴ f64 (128 MiB each, far beyond
/// any cache) on the current thread pool; the best of five passes, in GB/s, counting 24 bytes
/// per element as STREAM does.
pub fn stream_triad_gb_s() -> f64 {
    const N: usize = 1 << 24;
    const CHUNK: usize = 1 << 16;
    let mut a = vec![0.0f64; N];
    let b = vec![1.0f64; N];
    let c = vec![2.0f64; N];
    let s = 3.0;
    let mut best = f64::INFINITY;
    for _ in 0..6 {
        let t = Instant::now();
        a.par_chunks_mut(CHUNK).enumerate().for_each(|(k, out)| {
            let base = k * CHUNK;
            let (bb, cc) = (&b[base..base + out.len()], &c[base..base + out.len()]);
            for ((o, x), y) in out.iter_mut().zip(bb).zip(cc) {
                *o = x + s * y;
            }
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&a);
    (3 * 8 * N) as f64 / best / 1e9
}

/// A field of /proc/self/status in bytes (Linux), if present.
fn rss_bytes(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Resets the peak-RSS mark (Linux: writing 5 to /proc/self/clear_refs); ignored elsewhere.
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Least-squares slope of ln(time) against ln(particles), with the particle range.
fn fit_exponent(rows: &[BenchRow]) -> (f64, usize, usize) {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| ((r.particles as f64).ln(), r.ms_per_step.ln()))
        .collect();
    let k = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / k,
        pts.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let lo = rows.iter().map(|r| r.particles).min().unwrap_or(0);
    let hi = rows.iter().map(|r| r.particles).max().unwrap_or(0);
    (sxy / sxx, lo, hi)
}

fn mib(b: Option<u64>) -> String {
    b.map_or("–".into(), |b| format!("{:.1}", b as f64 / 1048576.0))
}

fn print_table(out: &mut impl Write, rows: &[BenchRow]) -> std::io::Result<()> {
    if let Some(r) = rows.first() {
        writeln!(
            out,
            "sprung bench cloth: {} {}, {} thread(s), {} steps, {} step, energy {}, {} SIMD",
            r.precision,
            r.integrator,
            r.threads,
            r.steps,
            if r.fused { "fused" } else { "generic" },
            if r.energy { "on" } else { "off" },
            r.simd
        )?;
    }
    writeln!(
        out,
        "{:>6} {:>10} {:>10} {:>10} {:>9} {:>12} {:>9} {:>9} {:>7} {:>9} {:>10} {:>10}",
        "n",
        "particles",
        "springs",
        "ms/step",
        "ns/p·step",
        "spring eval/s",
        "MB/step",
        "GB/s",
        "of triad",
        "sag m",
        "peak MiB",
        "budget MiB"
    )?;
    for r in rows {
        writeln!(
            out,
            "{:>6} {:>10} {:>10} {:>10.4} {:>9.2} {:>12.3e} {:>9.2} {:>9.2} {:>7} {:>9.4} {:>10} {:>10.1}",
            r.n,
            r.particles,
            r.springs,
            r.ms_per_step,
            r.ns_per_particle_step,
            r.spring_evals_per_s,
            r.bytes_per_step / 1e6,
            r.achieved_gb_s,
            r.bandwidth_ratio
                .map_or("–".into(), |x| format!("{:.0} %", 100.0 * x)),
            r.sag_m,
            mib(r.peak_rss_build_bytes.max(r.peak_rss_step_bytes)),
            r.rss_budget_bytes / 1048576.0,
        )?;
    }
    if let Some(s) = rows.first().and_then(|r| r.stream_gb_s) {
        writeln!(
            out,
            "stream triad: {s:.2} GB/s on {} thread(s)",
            rows[0].threads
        )?;
    }
    Ok(())
}
