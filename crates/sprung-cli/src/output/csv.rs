//! energy.csv: a header, then one row per recorded frame.

use sprung::EnergyReport;
use std::io::Write;

/// The column names: t, kinetic, each potential term, total, dissipated (and injected
/// when something put energy in).
#[must_use]
pub fn header(first: &EnergyReport, with_injected: bool) -> Vec<String> {
    let mut h = vec!["t".to_string(), "kinetic".to_string()];
    h.extend(first.potential.iter().map(|(n, _)| n.clone()));
    h.push("total".into());
    h.push("dissipated".into());
    if with_injected {
        h.push("injected".into());
    }
    h
}

/// Writes the energy table.
pub fn write_energy(
    w: &mut dyn Write,
    rows: &[EnergyReport],
    with_injected: bool,
) -> std::io::Result<()> {
    let Some(first) = rows.first() else {
        return writeln!(w, "t,kinetic,total,dissipated");
    };
    writeln!(w, "{}", header(first, with_injected).join(","))?;
    for r in rows {
        let mut line = format!("{:.9e},{:.9e}", r.t, r.kinetic);
        for (_, e) in &r.potential {
            line.push_str(&format!(",{e:.9e}"));
        }
        line.push_str(&format!(",{:.9e},{:.9e}", r.total, r.dissipated));
        if with_injected {
            line.push_str(&format!(",{:.9e}", r.injected));
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}
