//! What the XPBD solver keeps between steps, for `World::snapshot`: its settings (the
//! compliances follow the springs as they break), the constraints and tethers it built
//! (their rest lengths are those of the step they were built or refreshed at), and the
//! energy it removed in the step not yet booked.

use super::{Built, Xpbd};
use crate::error::Result;
use crate::real::Real;
use crate::snapshot::{SnapshotReader, SnapshotWriter};

pub(super) fn save<R: Real>(x: &Xpbd<R>, w: &mut SnapshotWriter) {
    let s = &x.settings;
    w.u32(s.substeps);
    w.u32(s.iterations);
    w.bool(s.tethers);
    w.bool(s.chains);
    w.len(s.compliance.len());
    for c in &s.compliance {
        w.opt_f64(*c);
    }
    w.bool(x.tracking);
    w.f64(x.dissipated);
    w.bool(x.built.is_some());
    if let Some(b) = &x.built {
        let c = &b.constraints;
        let ends: Vec<u32> = c.ends.iter().flatten().copied().collect();
        w.u32s(&ends);
        w.reals(&c.rest);
        w.u32s(&c.spring);
        w.len(c.groups.len());
        for g in &c.groups {
            w.len(g.start);
            w.len(g.end);
            w.reals(&[g.alpha, g.beta]);
        }
        w.len(c.colour.len());
        c.colour.iter().for_each(|&o| w.len(o));
        w.reals(&c.lambda);
        let (listed, listed_alpha): (Vec<u32>, Vec<R>) = c.listed.iter().copied().unzip();
        w.u32s(&listed);
        w.reals(&listed_alpha);
        let t = &b.tethers;
        w.u32s(&t.particle);
        w.u32s(&t.offsets);
        w.u32s(&t.pin);
        w.reals(&t.length);
        w.u32s(&t.pins);
        w.u32s(&b.a);
        w.u32s(&b.b);
    }
}

fn check_ends(r: &SnapshotReader, what: &str, ends: &[u32], n: usize) -> Result<()> {
    match ends.iter().find(|&&p| p as usize >= n) {
        None => Ok(()),
        Some(p) => Err(r.error(
            what,
            format!("particle {p} is out of range (there are {n})"),
        )),
    }
}

pub(super) fn load<R: Real>(x: &mut Xpbd<R>, r: &mut SnapshotReader, n: usize) -> Result<()> {
    let what = "xpbd settings";
    let substeps = r.u32(what)?;
    let iterations = r.u32(what)?;
    if substeps == 0 || iterations == 0 {
        return Err(r.error(what, "substeps and iterations must be at least 1"));
    }
    let tethers = r.bool(what)?;
    let chains = r.bool(what)?;
    let count = r.len(what, 1)?;
    let compliance = (0..count)
        .map(|_| r.opt_f64(what))
        .collect::<Result<Vec<_>>>()?;
    let check = super::XpbdSettings {
        substeps,
        iterations,
        tethers,
        chains,
        compliance,
    };
    check
        .validate(check.compliance.len())
        .map_err(|e| r.error(what, e.to_string()))?;
    let compliance = check.compliance;
    let tracking = r.bool(what)?;
    let dissipated = r.f64(what)?;
    let built = if r.bool("xpbd constraints")? {
        let what = "xpbd constraints";
        let mut b = Built::<R>::default();
        let c = &mut b.constraints;
        let ends = r.u32s(what)?;
        if ends.len() % 2 != 0 {
            return Err(r.error(what, "the constraint ends do not come in pairs"));
        }
        c.ends = ends.chunks_exact(2).map(|e| [e[0], e[1]]).collect();
        c.rest = r.reals(what)?;
        c.spring = r.u32s(what)?;
        let groups = r.len(what, 32)?;
        c.groups = (0..groups)
            .map(|_| {
                let start = r.u64(what)? as usize;
                let end = r.u64(what)? as usize;
                let ab: Vec<R> = r.reals(what)?;
                match ab[..] {
                    [alpha, beta] => Ok(super::colour::Group {
                        start,
                        end,
                        alpha,
                        beta,
                    }),
                    _ => Err(r.error(what, "a group has no compliance and damping")),
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let k = r.len(what, 8)?;
        c.colour = (0..k)
            .map(|_| Ok(r.u64(what)? as usize))
            .collect::<Result<Vec<_>>>()?;
        c.lambda = r.reals(what)?;
        let listed = r.u32s(what)?;
        let listed_alpha: Vec<R> = r.reals(what)?;
        let m = c.ends.len();
        let same = c.rest.len() == m
            && c.spring.len() == m
            && c.lambda.len() == m
            && listed.len() == m
            && listed_alpha.len() == m;
        let mut next = 0;
        let groups_fit = c.groups.iter().all(|g| {
            let ok = g.start == next && g.end >= g.start;
            next = g.end;
            ok
        }) && next == m;
        let ordered = c.colour.windows(2).all(|w| w[0] <= w[1])
            && c.colour.first() == Some(&0)
            && c.colour.last() == Some(&c.groups.len());
        if !same || !groups_fit || !ordered || listed.iter().any(|&k| k as usize >= m) {
            return Err(r.error(what, "the constraint arrays do not fit together"));
        }
        c.listed = listed.into_iter().zip(listed_alpha).collect();
        let flat: Vec<u32> = c.ends.iter().flatten().copied().collect();
        check_ends(r, what, &flat, n)?;
        // The parallel projection relies on it: no particle twice in a colour.
        let mut seen = vec![usize::MAX; n];
        for colour in 0..c.colour.len() - 1 {
            for k in c.colour_range(colour) {
                for p in c.ends[k] {
                    let p = p as usize;
                    if seen[p] == colour {
                        return Err(
                            r.error(what, format!("particle {p} is twice in colour {colour}"))
                        );
                    }
                    seen[p] = colour;
                }
            }
        }
        let what = "xpbd tethers";
        let t = &mut b.tethers;
        t.particle = r.u32s(what)?;
        t.offsets = r.u32s(what)?;
        t.pin = r.u32s(what)?;
        t.length = r.reals(what)?;
        t.pins = r.u32s(what)?;
        let groups_fit = if t.particle.is_empty() {
            t.offsets.is_empty() && t.pin.is_empty()
        } else {
            t.offsets.len() == t.particle.len() + 1
                && t.offsets[0] == 0
                && t.offsets.windows(2).all(|o| o[0] < o[1])
                && *t.offsets.last().expect("not empty") as usize == t.pin.len()
        };
        if !groups_fit || t.length.len() != t.pin.len() {
            return Err(r.error(what, "the tether arrays do not fit together"));
        }
        check_ends(r, what, &t.particle, n)?;
        check_ends(r, what, &t.pin, n)?;
        check_ends(r, what, &t.pins, n)?;
        // The parallel projection relies on it: each particle's tethers in one place.
        if let Some(p) = t.particle.windows(2).find(|p| p[0] >= p[1]) {
            return Err(r.error(
                what,
                format!("particles {} and {} are out of order", p[0], p[1]),
            ));
        }
        b.a = r.u32s("xpbd springs")?;
        b.b = r.u32s("xpbd springs")?;
        let springs = b.a.len();
        if b.b.len() != springs || b.constraints.spring.iter().any(|&s| s as usize >= springs) {
            return Err(r.error("xpbd springs", "the spring arrays do not fit together"));
        }
        Some(b)
    } else {
        None
    };
    x.settings.substeps = substeps;
    x.settings.iterations = iterations;
    x.settings.tethers = tethers;
    x.settings.chains = chains;
    x.settings.compliance = compliance;
    x.tracking = tracking;
    x.dissipated = dissipated;
    x.built = built;
    Ok(())
}
