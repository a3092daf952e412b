//! Contact with colliders (physics.md §5): restitution, Coulomb friction, projection out of
//! every shape at every integrator, and the energy a collision may only remove.

use sprung::forces::Gravity;
use sprung::real::to_f64;
use sprung::{Collider, IntegratorKind, Material, ModelBuilder, Particle, Shape, World};

const G: f64 = 9.81;

/// One ball of radius `r` at height `h` (its bottom) above the plane y = 0.
fn ball(kind: IntegratorKind, h: f64, r: f64, v: [f64; 3], m: Material, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    let mut p = Particle::at([0.0, h + r, 0.0], 0.5).with_velocity(v);
    p.radius = r;
    b.add_particle(p);
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, dt).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    let ground = Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).unwrap();
    w.add_collider(Collider::new("ground", ground).with_material(m))
        .unwrap();
    w
}

/// Heights of the bottom of the ball at the apexes after each bounce, for `t_end` seconds.
fn apexes(w: &mut World<f64>, r: f64, t_end: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut prev_vy = 0.0;
    while w.time() < t_end {
        w.step().unwrap();
        let vy = to_f64::<f64>(w.velocities()[0])[1];
        if prev_vy > 0.0 && vy <= 0.0 {
            out.push(w.positions()[0].y - r);
        }
        prev_vy = vy;
    }
    out
}

#[test]
fn a_ball_bounces_to_e_squared_h() {
    let (h, r) = (1.0, 0.05);
    for e in [0.9, 0.6] {
        for kind in IntegratorKind::ALL {
            let mut w = ball(kind, h, r, [0.0; 3], Material::new(e, 0.0), 2e-5);
            let a = apexes(&mut w, r, 1.0);
            let want = e * e * h;
            let err = (a[0] - want).abs() / want;
            assert!(
                err < 0.01,
                "{kind} e = {e}: first apex {} vs e²h = {want} ({:.3} %)",
                a[0],
                100.0 * err
            );
            eprintln!(
                "{kind} e = {e}: first bounce to {:.5} m, e²h = {want:.5} m, error {:.3} %",
                a[0],
                100.0 * err
            );
        }
    }
}

#[test]
fn with_no_restitution_a_ball_stays_on_the_ground() {
    let r = 0.05;
    for kind in IntegratorKind::ALL {
        let mut w = ball(kind, 0.5, r, [0.0; 3], Material::new(0.0, 0.0), 1e-3);
        w.step_n(1000).unwrap();
        for _ in 0..500 {
            w.step().unwrap();
            let y = w.positions()[0].y - r;
            assert!(y.abs() < 1e-4, "{kind}: bottom at {y} m after landing");
        }
        let v = to_f64::<f64>(w.velocities()[0]);
        assert!(v[1].abs() < 0.02, "{kind}: still moving, v = {v:?}");
    }
}

#[test]
fn friction_stops_a_slide_in_v2_over_2_mu_g() {
    let (r, v0, mu) = (0.05, 2.0, 0.4);
    let want = v0 * v0 / (2.0 * mu * G);
    for kind in IntegratorKind::ALL {
        let mut w = ball(kind, 0.0, r, [v0, 0.0, 0.0], Material::new(0.0, mu), 1e-4);
        let mut t = 0.0;
        while t < 2.0 * v0 / (mu * G) {
            w.step().unwrap();
            t = w.time();
        }
        let d = w.positions()[0].x;
        let err = (d - want).abs() / want;
        eprintln!(
            "{kind}: slid {d:.5} m, v²/(2μg) = {want:.5} m, error {:.3} %",
            100.0 * err
        );
        assert!(
            err < 0.02,
            "{kind}: slid {d} m, expected {want} m ({:.2} %)",
            100.0 * err
        );
        let v = to_f64::<f64>(w.velocities()[0]);
        assert!(
            v[0].abs() < 1e-9,
            "{kind}: static friction should hold it, v = {v:?}"
        );
    }
}

#[test]
fn energy_never_grows_through_a_collision() {
    let r = 0.05;
    for e in [0.0, 0.5, 1.0] {
        for kind in IntegratorKind::ALL {
            let mu = if e == 1.0 { 0.0 } else { 0.3 };
            let mut w = ball(kind, 1.0, r, [0.3, 0.0, 0.0], Material::new(e, mu), 1e-3);
            let e0 = w.energy().total;
            let mut max_total = e0;
            let mut last_balance = w.energy().balance();
            let mut removed = 0.0;
            for _ in 0..3000 {
                w.step().unwrap();
                let rep = w.energy();
                max_total = max_total.max(rep.total);
                // Contacts only ever remove energy...
                assert!(
                    w.contact_dissipated() >= removed,
                    "{kind} e = {e}: a contact added energy"
                );
                removed = w.contact_dissipated();
                // ...and what they remove is what the books say (total + dissipated kept).
                assert!(
                    (rep.balance() - last_balance).abs() < 2e-3 * e0,
                    "{kind} e = {e}: balance jumped by {}",
                    rep.balance() - last_balance
                );
                last_balance = rep.balance();
            }
            // Forward Euler gains energy in free flight by itself (physics.md §2).
            if kind != IntegratorKind::Euler {
                assert!(
                    max_total <= e0 * (1.0 + 2e-3),
                    "{kind} e = {e}: energy grew to {max_total} from {e0}"
                );
            }
            if e == 1.0 {
                assert!(
                    w.contact_dissipated() < 1e-3 * e0,
                    "{kind}: an elastic bounce removed {}",
                    w.contact_dissipated()
                );
            }
        }
    }
}

/// The shapes, each at rest or moving, and particles raining on them.
fn obstacle_course(kind: IntegratorKind) -> World<f64> {
    let mut b = ModelBuilder::new();
    let mut k = 0;
    for i in 0..6 {
        for j in 0..6 {
            let x = -1.25 + 0.5 * i as f64;
            let z = -1.25 + 0.5 * j as f64;
            let mut p = Particle::at([x, 1.5 + 0.1 * ((k * 7) % 5) as f64, z], 0.1)
                .with_velocity([0.2, -1.0, 0.1]);
            p.radius = 0.03 + 0.01 * (k % 3) as f64;
            b.add_particle(p);
            k += 1;
        }
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, 2e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    let m = Material::new(0.4, 0.3);
    let shapes = [
        Shape::plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]).unwrap(),
        Shape::sphere([-0.6, 0.4, -0.6], 0.4).unwrap(),
        Shape::aabb([0.6, 0.3, -0.6], [0.3, 0.3, 0.3]).unwrap(),
        Shape::oriented_box([0.6, 0.4, 0.6], [0.3, 0.2, 0.3], [20.0, 30.0, 10.0]).unwrap(),
        Shape::capsule([-0.9, 0.3, 0.6], [-0.3, 0.5, 0.6], 0.2).unwrap(),
    ];
    for (i, s) in shapes.into_iter().enumerate() {
        let c = Collider::new(format!("c{i}"), s).with_material(m);
        let c = if i == 1 {
            c.with_keyframes(vec![(0.0, [0.0; 3]), (1.0, [0.3, 0.2, 0.0])])
                .unwrap()
        } else {
            c
        };
        w.add_collider(c).unwrap();
    }
    w
}

#[test]
fn no_particle_ends_a_step_inside_a_collider() {
    for kind in IntegratorKind::ALL {
        let mut w = obstacle_course(kind);
        let mut hits = 0;
        for _ in 0..600 {
            w.step().unwrap();
            let t = w.time();
            let model = w.model();
            for (i, p) in w.positions().iter().enumerate() {
                let r = model.radius[i];
                for c in w.colliders() {
                    let (d, _) = c.shape_at(t).distance(*p, glam::DVec3::ZERO);
                    assert!(
                        d >= r * (1.0 - 1e-6),
                        "{kind}: particle {i} is {} m inside {} at t = {t}",
                        r - d,
                        c.name
                    );
                    if d < r * 1.05 {
                        hits += 1;
                    }
                }
            }
        }
        assert!(
            hits > 300,
            "{kind}: the particles should be resting on the shapes ({hits})"
        );
    }
}
