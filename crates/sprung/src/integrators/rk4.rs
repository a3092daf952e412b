//! Classic fourth-order Runge–Kutta on (p, v) (physics.md §2). Four force evaluations per
//! step; order 4; not symplectic (its energy error drifts slowly downward on an oscillator).

use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::state::State;

/// RK4.
#[derive(Debug, Default)]
pub struct Rk4<R: Real> {
    xt: Vec<Vec3<R>>,
    vt: Vec<Vec3<R>>,
    a: Vec<Vec3<R>>,
    dx: Vec<Vec3<R>>,
    dv: Vec<Vec3<R>>,
}

impl<R: Real> Integrator<R> for Rk4<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Rk4
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let n = state.len();
        for b in [
            &mut self.xt,
            &mut self.vt,
            &mut self.a,
            &mut self.dx,
            &mut self.dv,
        ] {
            scratch(b, n);
        }
        let t = state.t;
        let half = dt * R::lit(0.5);
        let two = R::lit(2.0);
        let (x, v) = (&state.x, &state.v);

        // Stage 1: k1 = (v, a(x, v)).
        sys.acceleration(t, x, v, &mut self.a);
        // Stage 2 at x + k1·dt/2.
        {
            let a = &self.a;
            parallel::for_each3(&mut self.xt, &mut self.vt, &mut self.dx, |i, xt, vt, dx| {
                *xt = x[i] + v[i] * half;
                *vt = v[i] + a[i] * half;
                *dx = v[i] + *vt * two;
            });
            parallel::for_each(&mut self.dv, |i, dv| *dv = a[i]);
        }
        sys.acceleration(t + half.as_f64(), &self.xt, &self.vt, &mut self.a);
        // Stage 3 at x + k2·dt/2.
        {
            let a = &self.a;
            parallel::for_each3(&mut self.xt, &mut self.vt, &mut self.dv, |i, xt, vt, dv| {
                *xt = x[i] + *vt * half;
                *dv += a[i] * two;
                *vt = v[i] + a[i] * half;
            });
            let vt = &self.vt;
            parallel::for_each(&mut self.dx, |i, dx| *dx += vt[i] * two);
        }
        sys.acceleration(t + half.as_f64(), &self.xt, &self.vt, &mut self.a);
        // Stage 4 at x + k3·dt.
        {
            let a = &self.a;
            parallel::for_each3(&mut self.xt, &mut self.vt, &mut self.dv, |i, xt, vt, dv| {
                *xt = x[i] + *vt * dt;
                *dv += a[i] * two;
                *vt = v[i] + a[i] * dt;
            });
            let vt = &self.vt;
            parallel::for_each(&mut self.dx, |i, dx| *dx += vt[i]);
        }
        sys.acceleration(t + dt.as_f64(), &self.xt, &self.vt, &mut self.a);
        let sixth = dt / R::lit(6.0);
        let (a, dx, dv) = (&self.a, &self.dx, &self.dv);
        parallel::for_each2(&mut state.x, &mut state.v, |i, x, v| {
            *x += dx[i] * sixth;
            *v = (*v + (dv[i] + a[i]) * sixth) * damping;
        });
        Finite::Unchecked
    }
}
