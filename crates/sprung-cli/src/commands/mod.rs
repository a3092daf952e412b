//! One file per command; `execute` runs a scene in either precision.

pub mod bench;
pub mod check;
pub mod compare;
pub mod demo;
pub mod export;
pub mod lab;
pub mod render;
pub mod run;
pub mod serve;
pub mod solve;

use crate::Overrides;
use crate::output::{self, csv, npz, set::OutputSet, summary::Summary};
use crate::sim::{Recording, RunPlan, simulate};
use sprung::{IntegratorKind, Real, StabilityVerdict};
use sprung_scene::{Precision, Scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What drawing needs of a model, in plain arrays.
pub struct Topology {
    pub edges: Vec<[u32; 2]>,
    pub rest_lengths: Vec<f32>,
    pub triangles: Vec<[u32; 3]>,
    pub pinned: Vec<bool>,
    pub colliders: Vec<sprung_render::ColliderView>,
    /// Springs at the start of the run (tearing removes some).
    pub springs: usize,
}

impl Topology {
    pub fn view(&self) -> sprung_render::Topology<'_> {
        sprung_render::Topology {
            edges: &self.edges,
            rest_lengths: Some(&self.rest_lengths),
            triangles: &self.triangles,
            pinned: &self.pinned,
            colliders: &self.colliders,
            ..Default::default()
        }
    }
}

/// A finished run.
pub struct Outcome {
    pub scene: String,
    pub integrator: IntegratorKind,
    pub precision: Precision,
    pub dt: f64,
    pub rec: Recording,
    pub topology: Topology,
}

impl Outcome {
    pub fn precision_name(&self) -> &'static str {
        self.precision.name()
    }
    pub fn summary(&self) -> Summary {
        Summary::new(
            &self.scene,
            self.integrator.name(),
            self.precision_name(),
            self.dt,
            self.topology.springs,
            &self.rec,
        )
    }
    /// Frames for drawing.
    pub fn frames(&self) -> Vec<sprung_render::Frame> {
        (0..self.rec.frames())
            .map(|f| sprung_render::Frame {
                t: self.rec.t[f],
                positions: self.rec.frame_positions(f),
            })
            .collect()
    }
}

pub fn load(path: &Path) -> Result<Scene, String> {
    Scene::from_file(path).map_err(|e| e.to_string())
}

/// The plan after applying the command-line overrides.
#[derive(Clone)]
pub struct Resolved {
    pub integrator: IntegratorKind,
    pub dt: f64,
    pub steps: u64,
    pub record_every: u64,
    pub precision: Precision,
    /// Run even when the stability check says an explicit step blows up.
    pub force: bool,
    /// Keep the energy account (the scene's `energy`, or `--energy`).
    pub energy_tracking: bool,
    /// Reverse time after this many steps (`sprung run --reverse-at`).
    pub reverse_at: Option<u64>,
}

pub fn resolve(scene: &Scene, o: &Overrides) -> Result<Resolved, String> {
    let sim = &scene.simulation;
    let integrator = o.integrator.unwrap_or(sim.integrator);
    let dt = o.dt.unwrap_or(sim.dt);
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!(
            "--dt must be a positive number of seconds, got {dt}"
        ));
    }
    let scene_duration = sim.steps as f64 * sim.dt;
    let steps = match (o.steps, o.duration) {
        (Some(s), _) => s,
        // At least one step for any positive duration (a dt longer than it included).
        (None, Some(d)) if d.is_finite() && d > 0.0 => ((d / dt - 1e-9).ceil() as u64).max(1),
        (None, Some(d)) => {
            return Err(format!(
                "--duration must be a positive number of seconds, got {d}"
            ));
        }
        (None, None) if o.dt.is_some() => ((scene_duration / dt - 1e-9).ceil() as u64).max(1),
        (None, None) => sim.steps,
    };
    let record_every = o.record_every.unwrap_or(if o.dt.is_some() {
        // Keep the scene's frame rate when only dt changes.
        ((sim.record_every as f64 * sim.dt / dt).round() as u64).max(1)
    } else {
        sim.record_every
    });
    if record_every == 0 {
        return Err("--record-every must be at least 1".into());
    }
    let precision = o.precision.unwrap_or(sim.precision);
    let energy_tracking = match o.energy.as_deref() {
        None => sim.energy_tracking,
        Some(e) => on_off("--energy", e)?,
    };
    Ok(Resolved {
        integrator,
        dt,
        steps,
        record_every,
        precision,
        force: o.force,
        energy_tracking,
        reverse_at: None,
    })
}

/// `on` or `off` given to `flag`, as a bool; an error naming the flag and both values
/// otherwise.
pub fn on_off(flag: &str, value: &str) -> Result<bool, String> {
    match value {
        "on" => Ok(true),
        "off" => Ok(false),
        other => Err(format!(
            "{flag}: unknown value '{other}'; expected one of: {}",
            sprung_scene::ENERGY_NAMES.join(", ")
        )),
    }
}

/// The stability check of the run (stability.rs): refuses an explicit step with
/// ω·dt >= 2 unless `force`, warns above 1.5.
fn check_stability<R: Real>(world: &sprung::World<R>, r: &Resolved) -> Result<(), String> {
    let Some(rep) = sprung::stability::check(world.model(), r.integrator, r.dt) else {
        return Ok(());
    };
    match rep.verdict() {
        StabilityVerdict::Unstable if !r.force => Err(format!(
            "{rep}: {} blows up at ω·dt >= 2; {} (--force runs it anyway)",
            r.integrator,
            rep.advice()
        )),
        StabilityVerdict::Unstable => {
            eprintln!(
                "warning: {rep}: {} blows up at ω·dt >= 2 (running anyway: --force)",
                r.integrator
            );
            Ok(())
        }
        StabilityVerdict::Marginal => {
            eprintln!(
                "warning: {rep}: close to the limit ω·dt < 2; {}",
                rep.advice()
            );
            Ok(())
        }
        StabilityVerdict::Stable => Ok(()),
    }
}

fn execute_in<R: Real>(scene: &Scene, r: &Resolved, quiet: bool) -> Result<Outcome, String> {
    let mut world = scene.build::<R>().map_err(|e| e.to_string())?;
    if world.integrator() != r.integrator {
        world.set_integrator(r.integrator);
    }
    if world.dt() != r.dt {
        world.set_dt(r.dt).map_err(|e| e.to_string())?;
    }
    if world.settings().energy_tracking != r.energy_tracking {
        world.set_energy_tracking(r.energy_tracking);
    }
    check_stability(&world, r)?;
    if r.integrator == IntegratorKind::ReversibleLeapfrog {
        sprung::integrators::check_reversible(&world).map_err(|e| e.to_string())?;
    }
    crate::sim::check_memory(
        world.model().particle_count(),
        r.steps,
        r.record_every,
        std::mem::size_of::<R>() as u64,
        crate::sim::memory_limit(),
    )?;
    let springs = world.model().springs.len();
    let plan = RunPlan {
        steps: r.steps,
        record_every: r.record_every,
        quiet,
        label: format!("{} ({})", scene.name, r.integrator),
        reverse_at: r.reverse_at,
    };
    let rec = simulate(&mut world, &plan);
    // Drawn as the run ends: torn springs gone, plastic rest lengths set (draw.rs).
    let topology = crate::draw::topology(&world, springs);
    Ok(Outcome {
        scene: scene.name.clone(),
        integrator: r.integrator,
        precision: r.precision,
        dt: r.dt,
        rec,
        topology,
    })
}

/// Runs a scene as resolved.
pub fn execute(scene: &Scene, r: &Resolved, quiet: bool) -> Result<Outcome, String> {
    match r.precision {
        Precision::F32 => execute_in::<f32>(scene, r, quiet),
        Precision::F64 => execute_in::<f64>(scene, r, quiet),
    }
}

/// Checks that a scene name can be a file or folder name: letters, digits, `_`, `-` and `.`,
/// not starting with `.` (so `../x` or `/etc` cannot write outside `out/`).
pub fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 128
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "scene key `name` = {name:?} is used as a folder name under out/ and cannot be: allowed are 1 to 128 letters, digits, '_', '-' and '.', not starting with '.' (or give --out)"
        ))
    }
}

/// out/<scene name>/, once the name is checked.
pub fn default_out(scene: &Scene) -> Result<PathBuf, String> {
    check_name(&scene.name)?;
    Ok(PathBuf::from("out").join(&scene.name))
}

/// The exit status of a finished run: 0, 2 when it blew up or ran away, 128 + the signal
/// when one stopped it.
pub fn exit_code(rec: &Recording) -> ExitCode {
    if rec.error.is_some() {
        ExitCode::from(2)
    } else if let Some(sig) = rec.interrupted {
        ExitCode::from(crate::interrupt::exit_status(sig))
    } else {
        ExitCode::SUCCESS
    }
}

/// Writes trajectory.npz, energy.csv, energy.png and summary.json into the set's temporary
/// folder; returns where they will be once the set is committed.
pub fn write_outputs(set: &mut OutputSet, o: &Outcome) -> Result<Vec<PathBuf>, String> {
    let rec = &o.rec;
    let f = rec.frames();
    let dtype = if o.precision == Precision::F32 {
        npz::Dtype::F32
    } else {
        npz::Dtype::F64
    };
    let npz_path = set.file("trajectory.npz");
    output::write_atomic(&npz_path, |w| {
        let mut buf = std::io::Cursor::new(Vec::new());
        npz::write_npz(
            &mut buf,
            &[
                npz::Array {
                    name: "t",
                    shape: vec![f],
                    data: &rec.t,
                    dtype: npz::Dtype::F64,
                },
                npz::Array {
                    name: "positions",
                    shape: vec![f, rec.n, 3],
                    data: &rec.positions,
                    dtype,
                },
                npz::Array {
                    name: "velocities",
                    shape: vec![f, rec.n, 3],
                    data: &rec.velocities,
                    dtype,
                },
            ],
        )?;
        w.write_all(&buf.into_inner())
    })?;
    let csv_path = set.file("energy.csv");
    output::write_atomic(&csv_path, |w| {
        csv::write_energy(w, &rec.energy, rec.adds_energy)
    })?;
    let png_path = set.file("energy.png");
    let (t, series) = energy_series(rec);
    sprung_render::plot_series(
        &png_path,
        &format!("{} — {} ({})", o.scene, o.integrator, o.precision_name()),
        &t,
        &series,
    )
    .map_err(|e| e.to_string())?;
    let json_path = set.file("summary.json");
    let summary = o.summary();
    output::write_atomic(&json_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    Ok(
        ["trajectory.npz", "energy.csv", "energy.png", "summary.json"]
            .map(|n| set.final_path(n))
            .to_vec(),
    )
}

/// The energy curves of a recording: kinetic, each potential, total, dissipated (injected).
pub fn energy_series(rec: &Recording) -> (Vec<f64>, Vec<sprung_render::Series>) {
    let t: Vec<f64> = rec.energy.iter().map(|e| e.t).collect();
    let mut series = vec![sprung_render::Series {
        name: "kinetic".into(),
        values: rec.energy.iter().map(|e| e.kinetic).collect(),
    }];
    if let Some(first) = rec.energy.first() {
        for (k, (name, _)) in first.potential.iter().enumerate() {
            series.push(sprung_render::Series {
                name: format!("{name} potential"),
                values: rec
                    .energy
                    .iter()
                    .map(|e| e.potential.get(k).map_or(f64::NAN, |p| p.1))
                    .collect(),
            });
        }
    }
    series.push(sprung_render::Series {
        name: "total".into(),
        values: rec.energy.iter().map(|e| e.total).collect(),
    });
    series.push(sprung_render::Series {
        name: "dissipated".into(),
        values: rec.energy.iter().map(|e| e.dissipated).collect(),
    });
    if rec.adds_energy {
        series.push(sprung_render::Series {
            name: "injected".into(),
            values: rec.energy.iter().map(|e| e.injected).collect(),
        });
    }
    (t, series)
}

/// Prints where the files went.
pub fn print_files(files: &[PathBuf]) {
    for f in files {
        println!("  wrote {}", f.display());
    }
}
