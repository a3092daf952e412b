//! Energy reports and monitors as snapshot bytes (a checkpoint keeps a run's recording
//! and its monitor).

use super::{EnergyGrowth, EnergyMonitor, EnergyReport};
use crate::error::Result;
use crate::snapshot::{SnapshotReader, SnapshotWriter};

impl EnergyReport {
    /// Writes the report, bit for bit.
    pub fn save(&self, w: &mut SnapshotWriter) {
        w.f64(self.t);
        w.f64(self.kinetic);
        w.len(self.potential.len());
        for (name, e) in &self.potential {
            w.str(name);
            w.f64(*e);
        }
        w.f64(self.total);
        w.f64(self.dissipated);
        w.f64(self.injected);
    }

    /// Reads what [`save`](Self::save) wrote.
    pub fn load(r: &mut SnapshotReader) -> Result<Self> {
        let what = "energy report";
        let t = r.f64(what)?;
        let kinetic = r.f64(what)?;
        let n = r.len(what, 16)?;
        let potential = (0..n)
            .map(|_| Ok((r.str(what)?.to_string(), r.f64(what)?)))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            t,
            kinetic,
            potential,
            total: r.f64(what)?,
            dissipated: r.f64(what)?,
            injected: r.f64(what)?,
        })
    }
}

impl EnergyMonitor {
    /// Writes the monitor: its tolerance, start, scale and the growth it flagged.
    pub fn save(&self, w: &mut SnapshotWriter) {
        w.f64(self.tolerance);
        w.bool(self.start.is_some());
        if let Some(s) = &self.start {
            s.save(w);
        }
        w.f64(self.scale);
        w.bool(self.first_growth.is_some());
        if let Some(g) = &self.first_growth {
            w.f64(g.t);
            w.f64(g.growth);
            w.f64(g.relative);
        }
    }

    /// Reads what [`save`](Self::save) wrote.
    pub fn load(r: &mut SnapshotReader) -> Result<Self> {
        let what = "energy monitor";
        let tolerance = r.f64(what)?;
        let start = if r.bool(what)? {
            Some(EnergyReport::load(r)?)
        } else {
            None
        };
        let scale = r.f64(what)?;
        let first_growth = if r.bool(what)? {
            Some(EnergyGrowth {
                t: r.f64(what)?,
                growth: r.f64(what)?,
                relative: r.f64(what)?,
            })
        } else {
            None
        };
        Ok(Self {
            tolerance,
            start,
            scale,
            first_growth,
        })
    }
}
