//! The bit-reversible leapfrog (physics.md §2.13; Levesque and Verlet 1993, "Molecular
//! dynamics and time reversibility").
//!
//! Positions and velocities are held as integers on a grid: a position is X·Δx and a
//! half-step velocity V·Δx/dt, with X, V ∈ i128³. A step is the leapfrog kick and drift in
//! integers,
//!
//! A_n = round(a(X_n·Δx)·dt²/Δx),  V_{n+½} = V_{n−½} + A_n,  X_{n+1} = X_n + V_{n+½},
//!
//! where the acceleration a is computed in floating point from the decoded positions (the
//! world's forces, unchanged) and only its increment is rounded. Integer addition has no
//! rounding, and A_n is a function of X_n alone, so the map can be undone exactly: reversal
//! sets V ← −(V + A_n) = −V_{n+½}, after which every step retraces one step back, and N steps
//! forward, a reversal and N steps back give the start state bit for bit, for any N and
//! with nothing stored but the current state.
//!
//! The grid: Δx = 2^(e − 60) m, where 2^e is the smallest power of two at or above the
//! largest |coordinate| of the positions when the integrator is first started (1 m if every
//! coordinate is 0). The integers are i128: positions are resolved to 2^−60 ≈ 10⁻¹⁸ of the
//! scene's size, finer than f64 rounds there, so the grid adds no error a float leapfrog
//! would not make, and they may move to 2^64 ≈ 2·10¹⁹ times it before the range ends (far
//! beyond the runaway check's 10⁶ scene sizes); a step that would leave it makes the
//! particle's position NaN, so the world reports it as unstable. A start snaps positions to
//! the grid (by at most Δx/2); decoding is X·Δx rounded once to the world's precision.
//!
//! Limits: only forces that depend on positions alone are reversible. With a velocity
//! damping factor c < 1 the kick is V_{n+½} = round(c·V_{n−½}) + A_n, and velocity-dependent
//! forces see the predicted whole-step velocity (V_{n+½} + A_n/2)·Δx/dt as under the float
//! leapfrog: the run is deterministic and dissipative but not reversible.
//! [`check_reversible`] names the first such force of a world; the command line refuses
//! them. Stages after integration (contacts, moving attachments, breaking, creep) and a
//! change of dt also end exact reversibility (they restart the integer state).

use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::damping::VelocityDamping;
use crate::error::{Error, Result};
use crate::forces::{Electric, ForceGroup, NBodyGravity, Pressure};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};
use crate::state::{State, VelocityLayout};
use crate::world::World;

/// Bits of resolution below the scene's size: Δx = 2^(e − GRID_BITS).
pub const GRID_BITS: i32 = 60;

/// The largest |integer| a coordinate or increment may take (2^124, an eighth of the i128
/// range, so that a sum of two never overflows unnoticed).
const LIMIT: f64 = 2.126_764_793_255_865e37;

/// The leapfrog on an integer grid: exactly reversible.
#[derive(Debug, Default)]
pub struct ReversibleLeapfrog<R: Real> {
    /// Grid spacing Δx, metres (a power of two; 0 until the first start).
    pub grid: f64,
    /// The step the velocity unit Δx/dt was made for, seconds.
    pub dt: f64,
    /// Positions X, in units of Δx.
    pub positions: Vec<[i128; 3]>,
    /// Half-step velocities V_{n−½}, in units of Δx/dt.
    pub velocities: Vec<[i128; 3]>,
    /// The kick A_n at the current positions, in units of Δx/dt; valid when `fresh`.
    pub kicks: Vec<[i128; 3]>,
    /// Whether `kicks` belongs to the current positions.
    pub fresh: bool,
    /// Accelerations (scratch).
    a: Vec<Vec3<R>>,
    /// Predicted whole-step velocities (scratch).
    v_pred: Vec<Vec3<R>>,
}

/// The grid spacing for positions `x`: 2^(e − GRID_BITS), 2^e ≥ the largest |coordinate|.
#[must_use]
pub fn grid_spacing<R: Real>(x: &[Vec3<R>]) -> f64 {
    let extent = x
        .iter()
        .flat_map(|&p| to_f64::<R>(p))
        .map(f64::abs)
        .filter(|c| c.is_finite())
        .fold(0.0, f64::max);
    let extent = if extent > 0.0 { extent } else { 1.0 };
    let e = extent.log2().ceil() as i32;
    2f64.powi(e - GRID_BITS)
}

/// `c` as an integer if |c| ≤ 2^62, else `None`.
fn to_int(c: f64) -> Option<i128> {
    let r = c.round();
    (r.abs() <= LIMIT).then_some(r as i128)
}

fn add(a: [i128; 3], b: [i128; 3]) -> Option<[i128; 3]> {
    Some([
        a[0].checked_add(b[0])?,
        a[1].checked_add(b[1])?,
        a[2].checked_add(b[2])?,
    ])
}

/// (2V + A)·`unit`, computed in integers; NaN for a particle that left the range.
fn whole_velocity<R: Real>(v: [i128; 3], k: [i128; 3], unit: f64) -> Vec3<R> {
    vec3_from::<R>([0, 1, 2].map(|c| {
        v[c].checked_mul(2)
            .and_then(|w| w.checked_add(k[c]))
            .map_or(f64::NAN, |w| w as f64 * unit)
    }))
}

fn in_range(a: [i128; 3]) -> bool {
    a.iter().all(|&c| (c as f64).abs() <= LIMIT)
}

impl<R: Real> ReversibleLeapfrog<R> {
    fn decode(&self, p: [i128; 3]) -> Vec3<R> {
        vec3_from::<R>(p.map(|c| c as f64 * self.grid))
    }

    /// The whole-step velocity (2V + A)·Δx/(2·dt) of integer velocity `v` and kick `k`
    /// (2V + A in integers, so that the reversed state gives exactly the negated velocity).
    fn whole(&self, v: [i128; 3], k: [i128; 3]) -> Vec3<R> {
        whole_velocity::<R>(v, k, 0.5 * self.grid / self.dt)
    }

    /// Writes the decoded positions into `state.x` and the half-step velocities into
    /// `state.v` (what they mean: `VelocityLayout::HalfStepBehind`).
    fn publish(&self, state: &mut State<R>) {
        let unit = self.grid / self.dt;
        let (g, pos, vel) = (self.grid, &self.positions, &self.velocities);
        parallel::for_each2(&mut state.x, &mut state.v, |i, x, v| {
            if in_range(pos[i]) {
                *x = vec3_from::<R>(pos[i].map(|c| c as f64 * g));
            } else {
                *x = vec3_from::<R>([f64::NAN; 3]);
            }
            *v = vec3_from::<R>(vel[i].map(|c| c as f64 * unit));
        });
        state.layout = VelocityLayout::HalfStepBehind;
    }

    /// Computes the kicks A_n at the current positions, with velocity-dependent forces
    /// seeing `v` (whole-step velocities).
    fn compute_kicks(&mut self, sys: &mut System<R>, t: f64, x: &[Vec3<R>], v: &[Vec3<R>]) {
        let n = x.len();
        scratch(&mut self.a, n);
        sys.acceleration(t, x, v, &mut self.a);
        let q = self.dt * self.dt / self.grid;
        let a = &self.a;
        self.kicks.resize(n, [0; 3]);
        parallel::for_each(&mut self.kicks, |i, k| {
            let ai = to_f64::<R>(a[i]);
            // Out of range (or NaN): a kick the step turns into a NaN position.
            *k = match (to_int(ai[0] * q), to_int(ai[1] * q), to_int(ai[2] * q)) {
                (Some(x), Some(y), Some(z)) => [x, y, z],
                _ => [i128::MAX; 3],
            };
        });
        self.fresh = true;
    }

    fn ensure_kicks(&mut self, sys: &mut System<R>, state: &State<R>) {
        if !self.fresh || self.kicks.len() != state.len() {
            let v = self.half_step_velocities();
            self.compute_kicks(sys, state.t, &state.x, &v);
        }
    }

    /// The half-step velocities V·Δx/dt (what velocity-dependent forces see when the kicks
    /// must be computed again without a step, e.g. after an impulse).
    fn half_step_velocities(&self) -> Vec<Vec3<R>> {
        self.velocities
            .iter()
            .map(|&v| self.whole(v, [0; 3]))
            .collect()
    }

    /// Sets particle `i` from a position and whole-step velocity with kick `k`.
    fn encode(&mut self, i: usize, x: Vec3<R>, v: Vec3<R>, k: [i128; 3]) {
        let (xs, vs) = (to_f64::<R>(x), to_f64::<R>(v));
        let q = self.dt / self.grid;
        let (g, nan) = (self.grid, i128::MAX);
        self.positions[i] = xs.map(|c| to_int(c / g).unwrap_or(nan));
        self.velocities[i] =
            [0, 1, 2].map(|c| to_int(vs[c] * q - 0.5 * k[c] as f64).unwrap_or(nan));
    }
}

impl<R: Real> Integrator<R> for ReversibleLeapfrog<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::ReversibleLeapfrog
    }

    fn save_state(&self, w: &mut crate::snapshot::SnapshotWriter) {
        w.f64(self.grid);
        w.f64(self.dt);
        w.bool(self.fresh);
        for v in [&self.positions, &self.velocities, &self.kicks] {
            let bytes: Vec<u8> = v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
            w.bytes(&bytes);
        }
    }

    fn load_state(
        &mut self,
        r: &mut crate::snapshot::SnapshotReader,
        particles: usize,
    ) -> Result<()> {
        let what = "reversible leapfrog state";
        let grid = r.f64(what)?;
        let dt = r.f64(what)?;
        if !(grid.is_finite() && grid >= 0.0 && dt.is_finite() && dt >= 0.0) {
            return Err(r.error(
                what,
                format!("grid {grid} m and dt {dt} s must be finite and >= 0"),
            ));
        }
        let fresh = r.bool(what)?;
        let mut arrays = Vec::with_capacity(3);
        for _ in 0..3 {
            let b = r.bytes(what)?;
            let values: Vec<[i128; 3]> = b
                .chunks_exact(48)
                .map(|c| {
                    std::array::from_fn(|k| {
                        i128::from_le_bytes(c[16 * k..16 * k + 16].try_into().expect("16 bytes"))
                    })
                })
                .collect();
            if b.len() % 48 != 0 || !(values.is_empty() || values.len() == particles) {
                return Err(r.error(
                    what,
                    format!(
                        "holds {} bytes; allowed are none or {particles} particles of 48",
                        b.len()
                    ),
                ));
            }
            arrays.push(values);
        }
        self.kicks = arrays.pop().expect("three arrays");
        self.velocities = arrays.pop().expect("three arrays");
        self.positions = arrays.pop().expect("three arrays");
        (self.grid, self.dt, self.fresh) = (grid, dt, fresh);
        Ok(())
    }

    fn start(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R) {
        let n = state.len();
        state.x_prev.clear();
        self.dt = dt.as_f64();
        // The grid is chosen once; a later start keeps it unless the positions outgrew it.
        let fits = self.grid > 0.0
            && state
                .x
                .iter()
                .flat_map(|&p| to_f64::<R>(p))
                .all(|c| (c / self.grid).abs() <= LIMIT / 4.0);
        if !fits {
            self.grid = grid_spacing::<R>(&state.x);
        }
        self.positions.resize(n, [0; 3]);
        self.velocities.resize(n, [0; 3]);
        // Snap the positions to the grid first, so that the kicks are those of the grid.
        let g = self.grid;
        for (p, x) in self.positions.iter_mut().zip(&state.x) {
            *p = to_f64::<R>(*x).map(|c| to_int(c / g).unwrap_or(i128::MAX));
        }
        let x: Vec<Vec3<R>> = self.positions.iter().map(|&p| self.decode(p)).collect();
        let v = state.v.clone();
        self.compute_kicks(sys, state.t, &x, &v);
        for i in 0..n {
            self.encode(i, x[i], v[i], self.kicks[i]);
        }
        self.publish(state);
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        self.ensure_kicks(sys, state);
        let n = state.len();
        let c = damping.as_f64();
        let kicks = &self.kicks;
        // The kick and the drift, in integers (checked: leaving the range is a NaN position).
        parallel::for_each2(&mut self.positions, &mut self.velocities, |i, p, v| {
            let carried = if c == 1.0 {
                Some(*v)
            } else {
                let s = v.map(|x| to_int(x as f64 * c));
                match s {
                    [Some(a), Some(b), Some(d)] => Some([a, b, d]),
                    _ => None,
                }
            };
            let next = carried
                .filter(|_| in_range(kicks[i]))
                .and_then(|w| add(w, kicks[i]))
                .filter(|w| in_range(*w));
            match next.and_then(|w| add(*p, w).map(|q| (w, q))) {
                Some((w, q)) => {
                    *v = w;
                    *p = q;
                }
                None => *p = [i128::MAX; 3],
            }
        });
        // Velocity-dependent forces see the predicted whole-step velocity (V_{n+½} + A_n/2).
        scratch(&mut self.v_pred, n);
        let unit = 0.5 * self.grid / self.dt;
        let (vel, kk) = (&self.velocities, &self.kicks);
        parallel::for_each(&mut self.v_pred, |i, o| {
            *o = whole_velocity::<R>(vel[i], kk[i], unit);
        });
        self.publish(state);
        let v_pred = std::mem::take(&mut self.v_pred);
        self.compute_kicks(sys, state.t + dt.as_f64(), &state.x, &v_pred);
        self.v_pred = v_pred;
        Finite::Unchecked
    }

    fn invalidate(&mut self) {
        self.fresh = false;
    }

    fn velocity(&mut self, sys: &mut System<R>, state: &State<R>, _dt: R, out: &mut [Vec3<R>]) {
        self.ensure_kicks(sys, state);
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.whole(self.velocities[i], self.kicks[i]);
        }
    }

    fn add_velocity(&mut self, state: &mut State<R>, i: usize, dv: Vec3<R>, _dt: R) {
        let q = self.dt / self.grid;
        let d = to_f64::<R>(dv).map(|c| to_int(c * q).unwrap_or(i128::MAX));
        self.velocities[i] = add(self.velocities[i], d).unwrap_or([i128::MAX; 3]);
        self.publish(state);
    }

    fn set_particle(
        &mut self,
        sys: &mut System<R>,
        state: &mut State<R>,
        i: usize,
        x: Vec3<R>,
        v: Vec3<R>,
        _dt: R,
    ) {
        self.ensure_kicks(sys, state);
        self.encode(i, x, v, self.kicks[i]);
        state.x[i] = self.decode(self.positions[i]);
        state.v[i] = self.whole(self.velocities[i], [0; 3]);
    }

    fn teleport(&mut self, state: &mut State<R>, i: usize, d: Vec3<R>) {
        let g = self.grid;
        let di = to_f64::<R>(d).map(|c| to_int(c / g).unwrap_or(i128::MAX));
        self.positions[i] = add(self.positions[i], di).unwrap_or([i128::MAX; 3]);
        self.fresh = false;
        self.publish(state);
    }

    fn change_dt(
        &mut self,
        sys: &mut System<R>,
        state: &mut State<R>,
        _old: R,
        new: R,
    ) -> Result<()> {
        // The velocity unit Δx/dt changes: restart from whole-step velocities.
        let mut v = vec![Vec3::<R>::ZERO; state.len()];
        self.velocity(sys, state, new, &mut v);
        state.v = v;
        self.start(sys, state, new);
        Ok(())
    }

    fn reverse_exactly(&mut self, sys: &mut System<R>, state: &mut State<R>) -> bool {
        self.ensure_kicks(sys, state);
        let kicks = &self.kicks;
        parallel::for_each(&mut self.velocities, |i, v| {
            *v = add(*v, kicks[i])
                .filter(|w| in_range(*w))
                .map_or([i128::MAX; 3], |w| w.map(|c| -c));
        });
        // The kicks are a function of the positions, which did not change: kept.
        self.publish(state);
        true
    }
}

/// Whether `world` can run reversibly under the reversible leapfrog: every force depends on
/// positions alone (gravity, springs without damping, n-body gravity, electric forces,
/// pressure), there is no velocity damping and no control force. The error names the first
/// force that is not so and what is allowed.
pub fn check_reversible<R: Real>(world: &World<R>) -> Result<()> {
    let refuse = |what: String| {
        Err(Error::Unsupported {
            integrator: "reversible_leapfrog",
            message: format!(
                "{what}, so reversing time does not retrace the run; allowed are forces of positions alone: gravity, springs without damping, nbody, electric (static), pressure"
            ),
        })
    };
    if world.damping() != VelocityDamping::None {
        return refuse("the scene's velocity damping (drag) depends on velocity".into());
    }
    for (group, f) in world.forces().kinds() {
        match group {
            ForceGroup::Springs => {
                let sp = &world.model().springs;
                if let Some(s) = sp.damping.iter().position(|&d| d != R::zero()) {
                    return refuse(format!(
                        "spring {s} has damping {} N·s/m, which depends on velocity",
                        sp.damping[s].as_f64()
                    ));
                }
            }
            ForceGroup::Uniform => {}
            ForceGroup::Magnetic | ForceGroup::Other => {
                let any = f.as_any();
                let positional = any.is::<NBodyGravity<R>>()
                    || any.is::<Electric<R>>()
                    || any.is::<Pressure<R>>();
                if !positional || f.is_external() {
                    return refuse(format!("force `{}` depends on velocity or time", f.name()));
                }
            }
        }
    }
    if !world.forces().control().is_empty() {
        return refuse("a control force depends on time".into());
    }
    Ok(())
}
