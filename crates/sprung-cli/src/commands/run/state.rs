//! What `sprung run` keeps in a checkpoint beside the world: the plan as resolved, the
//! checkpoint interval, the springs at the start, and the run so far (the frames recorded,
//! the energy monitor, the steps done), so that a resumed run writes the outputs the
//! uninterrupted run would have written.

use super::super::Resolved;
use crate::sim::{Progress, Recording};
use sprung::snapshot::{SnapshotReader, SnapshotWriter};
use sprung::{EnergyGrowth, EnergyMonitor, EnergyReport, IntegratorKind};
use sprung_scene::Precision;

/// The layout of these bytes.
const RUN_STATE_LAYOUT: u32 = 1;

/// A run as a checkpoint keeps it.
pub struct RunState {
    pub resolved: Resolved,
    pub checkpoint_every: Option<f64>,
    /// Springs at the start of the run (the summary reports them).
    pub springs: usize,
    pub progress: Progress,
}

pub fn encode(r: &Resolved, every: Option<f64>, springs: usize, p: &Progress) -> Vec<u8> {
    let mut w = SnapshotWriter::new();
    w.u32(RUN_STATE_LAYOUT);
    w.str(r.integrator.name());
    w.f64(r.dt);
    w.u64(r.steps);
    w.u64(r.record_every);
    w.bool(r.precision == Precision::F64);
    w.bool(r.force);
    w.bool(r.energy_tracking);
    w.bool(r.reverse_at.is_some());
    w.u64(r.reverse_at.unwrap_or(0));
    w.opt_f64(every);
    w.len(springs);
    w.u64(p.done);
    let rec = &p.rec;
    w.f64s(&rec.t);
    w.f64s(&rec.positions);
    w.f64s(&rec.velocities);
    w.len(rec.n);
    w.len(rec.energy.len());
    rec.energy.iter().for_each(|e| e.save(&mut w));
    w.u64(rec.steps);
    w.f64(rec.wall_seconds);
    w.bool(rec.growth.is_some());
    if let Some(g) = &rec.growth {
        w.f64(g.t);
        w.f64(g.growth);
        w.f64(g.relative);
    }
    w.bool(rec.adds_energy);
    w.bool(rec.reversed_at.is_some());
    w.u64(rec.reversed_at.unwrap_or(0));
    p.monitor.save(&mut w);
    w.finish()
}

pub fn decode(bytes: &[u8]) -> sprung::Result<RunState> {
    let r = &mut SnapshotReader::new(bytes);
    let layout = r.u32("run layout")?;
    if layout != RUN_STATE_LAYOUT {
        return Err(r.error(
            "run layout",
            format!("is {layout}; this sprung reads {RUN_STATE_LAYOUT}"),
        ));
    }
    let integrator = IntegratorKind::from_name(r.str("run integrator")?)?;
    let resolved = Resolved {
        integrator,
        dt: r.f64("run dt")?,
        steps: r.u64("run steps")?,
        record_every: r.u64("run record_every")?,
        precision: if r.bool("run precision")? {
            Precision::F64
        } else {
            Precision::F32
        },
        force: r.bool("run force")?,
        energy_tracking: r.bool("run energy")?,
        reverse_at: {
            let some = r.bool("run reversal")?;
            let k = r.u64("run reversal")?;
            some.then_some(k)
        },
    };
    let every = r.opt_f64("run checkpoint interval")?;
    let springs = r.u64("run springs")? as usize;
    let done = r.u64("run steps done")?;
    let t = r.f64s("recorded times")?;
    let positions = r.f64s("recorded positions")?;
    let velocities = r.f64s("recorded velocities")?;
    let n = r.u64("recorded particles")? as usize;
    let k = r.len("recorded energy", 48)?;
    let energy = (0..k)
        .map(|_| EnergyReport::load(r))
        .collect::<sprung::Result<Vec<_>>>()?;
    let frames = t.len();
    let fits = n
        .checked_mul(3 * frames)
        .is_some_and(|s| s == positions.len() && s == velocities.len())
        && energy.len() == frames
        && frames > 0
        && done <= resolved.steps
        && resolved.record_every > 0;
    if !fits {
        return Err(r.error("recording", "its arrays do not fit together"));
    }
    let steps = r.u64("recorded steps")?;
    let wall_seconds = r.f64("recorded wall time")?;
    let growth = if r.bool("recorded growth")? {
        Some(EnergyGrowth {
            t: r.f64("recorded growth")?,
            growth: r.f64("recorded growth")?,
            relative: r.f64("recorded growth")?,
        })
    } else {
        None
    };
    let adds_energy = r.bool("recorded energy input")?;
    let reversed_at = {
        let some = r.bool("recorded reversal")?;
        let k = r.u64("recorded reversal")?;
        some.then_some(k)
    };
    let monitor = EnergyMonitor::load(r)?;
    r.finish()?;
    Ok(RunState {
        resolved,
        checkpoint_every: every,
        springs,
        progress: Progress {
            rec: Recording {
                t,
                positions,
                velocities,
                n,
                energy,
                steps,
                wall_seconds,
                growth,
                error: None,
                interrupted: None,
                adds_energy,
                timeline: Default::default(),
                reversed_at,
            },
            monitor,
            done,
        },
    })
}
