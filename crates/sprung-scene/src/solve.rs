//! The rest state of a scene (physics.md §8) by one method or both: the table `sprung solve`
//! prints and Python's `sprung.solve` returns. The scene is built in f64 whatever its
//! precision, once per method.

use sprung::statics::{StaticMethod, StaticResult, StaticSettings, solve};
use sprung::{Error, Real, World};

use crate::Scene;

/// The names `--method` takes.
pub const METHOD_CHOICES: [&str; 3] = ["damped", "newton", "both"];

/// `damped`, `newton` or `both` (Newton first) as the methods to run.
pub fn parse_methods(name: &str) -> Result<Vec<StaticMethod>, String> {
    match name {
        "both" => Ok(vec![StaticMethod::Newton, StaticMethod::Damped]),
        "damped" => Ok(vec![StaticMethod::Damped]),
        "newton" => Ok(vec![StaticMethod::Newton]),
        other => Err(format!(
            "unknown method '{other}'; expected one of: {}",
            METHOD_CHOICES.join(", ")
        )),
    }
}

/// What solving a scene gave.
#[derive(Clone, Debug)]
pub struct SolveReport {
    /// The scene's name.
    pub scene: String,
    /// The tolerance on the residual, N.
    pub tolerance: f64,
    /// One result per method run, in order.
    pub rows: Vec<StaticResult>,
    /// Methods that refused this scene, with why (only when more than one was asked for).
    pub refused: Vec<(StaticMethod, String)>,
    /// The largest distance between the rest states of two methods that both converged, m,
    /// where they are comparable: not where friction holds one of them (Newton finds the
    /// frictionless rest state, physics.md §8.3).
    pub max_difference: Option<f64>,
    /// Why two converged rest states were not compared: the frictionless residual (N) of
    /// the method that friction holds.
    pub held_by_friction: Option<(StaticMethod, f64)>,
}

impl SolveReport {
    /// Whether every method run converged.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.rows.iter().all(|r| r.converged)
    }

    /// The first method that did not converge, as its error message.
    #[must_use]
    pub fn failure(&self) -> Option<String> {
        self.rows
            .iter()
            .find_map(|r| r.check(self.tolerance).err().map(|e| e.to_string()))
    }

    /// The table: method, iterations or steps, residual, potential energy, wall time.
    #[must_use]
    pub fn table(&self) -> String {
        let mut s = format!(
            "solve: {} — rest state, tolerance {:e} N on the largest net force on a free particle\n",
            self.scene, self.tolerance
        );
        s.push_str(&format!(
            "  {:<8} {:>22} {:>13} {:>18} {:>10}  {}\n",
            "method", "iterations or steps", "residual (N)", "potential (J)", "wall (s)", "status"
        ));
        for r in &self.rows {
            let count = match r.method {
                StaticMethod::Newton => format!("{} ({} CG)", r.iterations, r.linear_iterations),
                StaticMethod::Damped => format!("{} steps", r.iterations),
            };
            s.push_str(&format!(
                "  {:<8} {:>22} {:>13.3e} {:>18.10e} {:>10.4}  {}\n",
                r.method.name(),
                count,
                r.residual,
                r.potential_energy,
                r.wall_seconds,
                if r.converged {
                    "converged"
                } else {
                    "NOT converged"
                }
            ));
        }
        for (m, why) in &self.refused {
            s.push_str(&format!("  {:<8} refused: {why}\n", m.name()));
        }
        if let Some((m, f)) = self.held_by_friction {
            s.push_str(&format!(
                "  not compared: friction holds the {} rest state (without friction its residual is {f:.3e} N), and Newton finds the frictionless one\n",
                m.name()
            ));
        }
        if let Some(d) = self.max_difference {
            s.push_str(&format!(
                "  the rest states differ by at most {d:.3e} m (largest distance between a particle's positions)\n"
            ));
        }
        s
    }
}

/// Solves `scene` (built in f64) by each of `methods` ([`solve_world`]).
pub fn solve_scene(
    scene: &Scene,
    methods: &[StaticMethod],
    settings: &StaticSettings,
) -> Result<SolveReport, String> {
    let mut world = scene.build::<f64>().map_err(|e| e.to_string())?;
    solve_world(&mut world, &scene.name, methods, settings)
}

/// Solves `world` by each of `methods`, each from the world's present state; the world is
/// left at the rest state of the last method run. Errors (a message) for a world with no
/// rest state, and for a method that refuses it when it is the only one asked for; with
/// several, a refusal of one method is reported and the others run.
pub fn solve_world<R: Real>(
    world: &mut World<R>,
    name: &str,
    methods: &[StaticMethod],
    settings: &StaticSettings,
) -> Result<SolveReport, String> {
    let start = world.snapshot();
    let mut rows = Vec::new();
    let mut refused = Vec::new();
    for (i, &method) in methods.iter().enumerate() {
        if i > 0 {
            world.restore(&start).map_err(|e| e.to_string())?;
        }
        match solve(world, method, settings) {
            Ok(r) => rows.push(r),
            // A method's own refusal (Newton and colliders, a force without a potential).
            Err(Error::Unsupported {
                integrator,
                message,
            }) if methods.len() > 1 && integrator == method.name() => {
                refused.push((method, format!("{integrator}: {message}")));
            }
            Err(e) => return Err(e.to_string()),
        }
    }
    if rows.is_empty() {
        // Every method refused: the last one's reason is the error.
        if let Some((_, why)) = refused.pop() {
            return Err(why);
        }
    }
    let converged: Vec<&StaticResult> = rows.iter().filter(|r| r.converged).collect();
    let held_by_friction = converged
        .iter()
        .find(|r| r.frictionless_residual > settings.tolerance)
        .map(|r| (r.method, r.frictionless_residual));
    let comparable = converged.len() >= 2 && held_by_friction.is_none();
    let held_by_friction = held_by_friction.filter(|_| converged.len() >= 2);
    let max_difference = comparable.then(|| {
        let (a, b) = (&converged[0].positions, &converged[1].positions);
        a.iter()
            .zip(b)
            .map(|(p, q)| {
                let d = [0, 1, 2].map(|k| p[k] - q[k]);
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .fold(0.0, f64::max)
    });
    Ok(SolveReport {
        scene: name.to_string(),
        tolerance: settings.tolerance,
        rows,
        refused,
        max_difference,
        held_by_friction,
    })
}
