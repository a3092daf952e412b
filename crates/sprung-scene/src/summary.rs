//! `Scene::summary`: the human description `sprung check` prints.

use std::fmt::Write as _;

use sprung::{Discontinuity, VelocityDamping};

use crate::format::{ControlSpec, ForceSpec, Scene};

fn fmt_vec(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}

impl Scene {
    /// A multi-line description: name, integrator, dt, steps, duration, particles, springs
    /// by family, bodies, forces, events.
    #[must_use]
    pub fn summary(&self) -> String {
        let s = &self.simulation;
        let mut o = String::new();
        let _ = writeln!(o, "scene '{}' ({})", self.name, self.origin);
        let _ = writeln!(
            o,
            "  integrator: {} (order {})",
            s.integrator,
            s.integrator.order()
        );
        let _ = writeln!(
            o,
            "  dt: {} s, steps: {}, duration: {} s",
            s.dt,
            s.steps,
            s.duration()
        );
        let frames = s.steps / s.record_every + 1;
        let _ = writeln!(
            o,
            "  record every {} steps ({} frames), precision {}",
            s.record_every,
            frames,
            s.precision.name()
        );
        let damping = match s.damping {
            VelocityDamping::None => "none".to_string(),
            VelocityDamping::Exact(d) => format!("exact, drag {d} (v ← v·(1 − {d})^dt)"),
            VelocityDamping::Linear(d) => format!("linear, drag {d} (v ← v·(1 − dt·{d}))"),
        };
        let _ = writeln!(o, "  velocity damping: {damping}");
        let _ = writeln!(
            o,
            "  particles: {} ({} pinned)",
            self.particle_count(),
            self.pinned_count()
        );
        let (st, sh, be) = self.springs_by_family();
        let mut fam = Vec::new();
        for (n, name) in [
            (self.springs.len(), "custom"),
            (st, "structural"),
            (sh, "shear"),
            (be, "bending"),
        ] {
            if n > 0 {
                fam.push(format!("{n} {name}"));
            }
        }
        let fam = if fam.is_empty() {
            String::new()
        } else {
            format!(" ({})", fam.join(", "))
        };
        let _ = writeln!(o, "  springs: {}{fam}", self.spring_count());
        let mut bodies = Vec::new();
        if !self.particles.is_empty() {
            bodies.push(format!("{} loose particles", self.particles.len()));
        }
        for r in &self.ropes {
            bodies.push(format!("rope '{}' ({} segments)", r.name, r.segments));
        }
        for c in &self.cloths {
            bodies.push(format!("cloth '{}' ({} x {})", c.name, c.width, c.height));
        }
        bodies.extend(self.soft.describe());
        let _ = writeln!(
            o,
            "  bodies: {}",
            if bodies.is_empty() {
                "none".into()
            } else {
                bodies.join(", ")
            }
        );
        let forces: Vec<String> = self
            .forces
            .iter()
            .map(|f| match f {
                ForceSpec::Gravity { g } => format!("gravity g = {}", fmt_vec(*g)),
                ForceSpec::Drag { linear, quadratic } => {
                    format!("drag (linear {linear}, quadratic {quadratic})")
                }
                ForceSpec::Control {
                    target,
                    profile: ControlSpec::Constant(f),
                } => {
                    format!("control {} N on {}", fmt_vec(*f), target.description)
                }
                ForceSpec::Control {
                    target,
                    profile: ControlSpec::Keyframes(k),
                } => {
                    let (t0, t1) = (k[0].0, k[k.len() - 1].0);
                    format!(
                        "control keyframes ({} keys, t = {t0}..{t1} s) on {}",
                        k.len(),
                        target.description
                    )
                }
                other => crate::physics::describe(other).unwrap_or_default(),
            })
            .collect();
        let _ = writeln!(
            o,
            "  forces: {}",
            if forces.is_empty() {
                "none".into()
            } else {
                forces.join("; ")
            }
        );
        let mut events: Vec<String> = self
            .events
            .iter()
            .map(|e| match e.what {
                Discontinuity::Impulse(j) => format!(
                    "t = {} s: impulse {} N·s on {}",
                    e.time,
                    fmt_vec(j),
                    e.target.description
                ),
                Discontinuity::Teleport(d) => format!(
                    "t = {} s: teleport by {} m of {}",
                    e.time,
                    fmt_vec(d),
                    e.target.description
                ),
            })
            .collect();
        events.extend(
            self.explosions
                .iter()
                .map(crate::physics::describe_explosion),
        );
        let charged = self.charges.iter().filter(|&&q| q != 0.0).count();
        if charged > 0 {
            let _ = writeln!(o, "  charged particles: {charged}");
        }
        for line in self
            .soft
            .describe_limits()
            .into_iter()
            .chain(self.contact.describe())
            .chain(crate::rigid::describe(&self.rigid_clusters))
        {
            let _ = writeln!(o, "  {line}");
        }
        let _ = write!(
            o,
            "  events: {}",
            if events.is_empty() {
                "none".into()
            } else {
                events.join("; ")
            }
        );
        o
    }
}
