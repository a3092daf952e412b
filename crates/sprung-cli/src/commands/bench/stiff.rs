//! `sprung bench stiff-cloth`: an inextensible cloth at 60 Hz under the XPBD solver.
//!
//! The n × n cloth lies flat in the x–z plane, 1 cm apart, 0.1 kg per particle, pinned at
//! (0, 0) and (n − 1, 0) as the soft bench is; structural and shear distance constraints
//! of compliance 0 and bending ones (i–i+2) of 0.01 m/N, no damping; gravity −9.81 m/s²;
//! frames of 1/60 s from rest, f32 by default. Each size is built (not timed), run for
//! `frames` frames (timed, every substep and iteration counted), and reported: ms per
//! frame, the largest and the mean of |L − ℓ|/ℓ over the structural constraints at the
//! end, and whether it blew up (a non-finite value, or a strain above 100 %).

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use sprung::forces::Gravity;
use sprung::{
    ClothDesc, IntegratorKind, ModelBuilder, Real, SpringFamily, SpringParams, Vector3, World,
    XpbdSettings,
};

use super::BenchArgs;

/// One size's figures.
#[derive(Clone, Debug, serde::Serialize)]
struct Row {
    engine: &'static str,
    version: String,
    solver: &'static str,
    n: usize,
    substeps: u32,
    iterations: u32,
    tethers: bool,
    chains: bool,
    threads: usize,
    precision: String,
    frames: u64,
    ms_per_frame: f64,
    max_strain: f64,
    mean_strain: f64,
    /// The largest `max_strain` after any frame.
    peak_strain: f64,
    status: &'static str,
    notes: String,
}

/// Runs the stiff-cloth bench.
pub(super) fn run(args: &BenchArgs, quiet: bool) -> Result<ExitCode, String> {
    if args.n.iter().any(|&n| n < 3) {
        return Err("--n: every grid size must be at least 3".to_string());
    }
    let substeps = args.substeps.unwrap_or(10);
    let iterations = args.iterations.unwrap_or(1);
    if substeps < 1 {
        return Err("--substeps must be at least 1".to_string());
    }
    if iterations < 1 {
        return Err("--iterations must be at least 1".to_string());
    }
    let tethers = match args.tethers.as_deref() {
        None | Some("on") => true,
        Some("off") => false,
        Some(t) => return Err(format!("--tethers must be on or off, got {t:?}")),
    };
    let chains = match args.chains.as_deref() {
        None | Some("off") => false,
        Some("on") => true,
        Some(c) => return Err(format!("--chains must be on or off, got {c:?}")),
    };
    let frames = args.frames.unwrap_or(180);
    if frames < 1 {
        return Err("--frames must be at least 1".to_string());
    }
    let settings = XpbdSettings {
        substeps,
        iterations,
        tethers,
        chains,
        compliance: Vec::new(),
    };
    let mut rows = Vec::new();
    for &n in &args.n {
        if !quiet && !args.json {
            eprintln!("bench: stiff cloth {n}×{n}, {frames} frames…");
        }
        let row = match args.precision {
            sprung::Precision::F32 => cloth_run::<f32>(args, n, &settings, frames)?,
            sprung::Precision::F64 => cloth_run::<f64>(args, n, &settings, frames)?,
        };
        rows.push(row);
    }
    let out = std::io::stdout();
    let mut out = out.lock();
    let w = |e: std::io::Error| e.to_string();
    if args.json {
        for r in &rows {
            let line = serde_json::to_string(r).map_err(|e| e.to_string())?;
            writeln!(out, "{line}").map_err(w)?;
        }
    } else {
        writeln!(
            out,
            "sprung bench stiff-cloth: xpbd, {} substeps × {} iterations, tethers {}, chains {}, {} thread(s), {} frames of 1/60 s, {}",
            substeps,
            iterations,
            if tethers { "on" } else { "off" },
            if chains { "on" } else { "off" },
            rayon::current_num_threads(),
            frames,
            args.precision.name()
        )
        .map_err(w)?;
        writeln!(
            out,
            "{:>6} {:>12} {:>11} {:>11} {:>11} {:>8}",
            "n", "ms/frame", "max strain", "mean strain", "peak strain", "status"
        )
        .map_err(w)?;
        for r in &rows {
            writeln!(
                out,
                "{:>6} {:>12.3} {:>10.3}% {:>10.4}% {:>10.3}% {:>8}",
                r.n,
                r.ms_per_frame,
                100.0 * r.max_strain,
                100.0 * r.mean_strain,
                100.0 * r.peak_strain,
                r.status
            )
            .map_err(w)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Builds, runs and measures one cloth.
fn cloth_run<R: Real>(
    args: &BenchArgs,
    n: usize,
    settings: &XpbdSettings,
    frames: u64,
) -> Result<Row, String> {
    const BENDING_COMPLIANCE: f64 = 0.01;
    let mut b = ModelBuilder::new();
    // The stiffnesses are 1/α for the explicit integrators; XPBD is given α itself below.
    let rigid = SpringParams::new(1e6, 0.0);
    b.cloth(&ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: n,
        height: n,
        spacing: 0.01,
        particle_mass: 0.1,
        radius: 0.0,
        structural: rigid,
        shear: Some(rigid),
        bending: Some(SpringParams::new(1.0 / BENDING_COMPLIANCE, 0.0)),
        pins: vec![(0, 0), (n - 1, 0)],
    })
    .map_err(|e| e.to_string())?;
    let (model, state) = b.finalize::<R>().map_err(|e| e.to_string())?;
    let mut s = settings.clone();
    s.compliance = model
        .springs
        .family
        .iter()
        .map(|f| match f {
            SpringFamily::Bending => Some(BENDING_COMPLIANCE),
            _ => Some(0.0),
        })
        .collect();
    let mut w =
        World::new(model, state, IntegratorKind::Xpbd, 1.0 / 60.0).map_err(|e| e.to_string())?;
    w.add_force(Box::new(Gravity::new([0.0, -9.81, 0.0])));
    w.set_energy_tracking(false);
    w.set_xpbd(s).map_err(|e| e.to_string())?;

    // Frame by frame, timing only the steps: the strain after every frame (not timed) gives
    // the largest one over the run as well as the one after the last frame.
    let mut sec = 0.0;
    let mut peak = 0.0f64;
    let mut result = Ok(());
    for _ in 0..frames {
        let t0 = Instant::now();
        result = w.step_n(1);
        sec += t0.elapsed().as_secs_f64();
        let (m, _) = strain(&w);
        peak = worst(peak, m);
        if result.is_err() {
            break;
        }
    }
    let (max_strain, mean_strain) = strain(&w);
    let blew_up = result.is_err() || !max_strain.is_finite() || max_strain > 1.0;
    let constraints = w.model().springs.len();
    Ok(Row {
        engine: "sprung",
        version: env!("CARGO_PKG_VERSION").to_string(),
        solver: "xpbd",
        n,
        substeps: settings.substeps,
        iterations: settings.iterations,
        tethers: settings.tethers,
        chains: settings.chains,
        threads: rayon::current_num_threads(),
        precision: args.precision.name().to_string(),
        frames,
        ms_per_frame: sec * 1e3 / frames as f64,
        max_strain,
        mean_strain,
        peak_strain: peak,
        status: if blew_up { "blew up" } else { "ok" },
        notes: match result {
            Err(e) => e.to_string(),
            Ok(()) => format!(
                "{constraints} constraints{}{}; compliance 0 (structural, shear), {BENDING_COMPLIANCE} m/N (bending); strain |L - l|/l over structural; largest max strain after any frame {:.2} %",
                match (settings.tethers, settings.chains) {
                    (true, false) =>
                        ", tethers to both pins and long-range limits along rows and columns",
                    (true, true) => ", tethers to both pins",
                    _ => "",
                },
                if settings.chains {
                    ", rows and columns solved as chains"
                } else {
                    ""
                },
                100.0 * peak
            ),
        },
    })
}

/// The larger of two strains, NaN once either is (`f64::max` would drop a NaN).
fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The largest and the mean |L − ℓ|/ℓ over the structural springs.
fn strain<R: Real>(w: &World<R>) -> (f64, f64) {
    let sp = &w.model().springs;
    let x = w.positions();
    let (mut max, mut sum, mut count, mut finite) = (0.0f64, 0.0, 0usize, true);
    for s in (0..sp.len()).filter(|&s| sp.family[s] == SpringFamily::Structural) {
        let l = (x[sp.a[s] as usize] - x[sp.b[s] as usize])
            .length()
            .as_f64();
        let r = sp.rest_length[s].as_f64();
        let e = ((l - r) / r).abs();
        finite &= e.is_finite();
        max = max.max(e);
        sum += e;
        count += 1;
    }
    if !finite {
        return (f64::NAN, f64::NAN);
    }
    (max, sum / count.max(1) as f64)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_non_finite_frame_stays_in_the_peak() {
        let peak = [0.01, f64::NAN, 0.02].into_iter().fold(0.0, super::worst);
        assert!(peak.is_nan(), "{peak}");
        let peak = [0.01, f64::INFINITY, 0.02]
            .into_iter()
            .fold(0.0, super::worst);
        assert_eq!(peak, f64::INFINITY);
        assert_eq!([0.01, 0.03, 0.02].into_iter().fold(0.0, super::worst), 0.03);
    }
}
