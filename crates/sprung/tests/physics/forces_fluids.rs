//! Forces of air and water (physics.md §3–4): buoyancy (Archimedes, its potential energy),
//! wind on triangles and lone particles, quadratic air drag.

use sprung::forces::{AirDrag, Buoyancy, Force, ForceContext, Gravity, Wind, WindParams};
use sprung::{ClothDesc, IntegratorKind, Model, ModelBuilder, Particle, SpringParams, Vec3, World};
use std::f64::consts::PI;

const G: f64 = 9.81;

/// A sphere of radius `r` and density `rho` (kg/m³) at height `y`.
fn sphere(r: f64, rho: f64, y: f64, kind: IntegratorKind, dt: f64) -> World<f64> {
    let mass = rho * 4.0 / 3.0 * PI * r.powi(3);
    let mut b = ModelBuilder::new();
    let mut p = Particle::at([0.0, y, 0.0], mass);
    p.radius = r;
    b.add_particle(p);
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

/// The sum over particles of one evaluation of `force` at rest (or at velocities `v`).
fn total_force<F: Force<f64>>(
    force: &mut F,
    model: &Model<f64>,
    x: &[Vec3<f64>],
    v: &[Vec3<f64>],
) -> Vec<Vec3<f64>> {
    let ctx = ForceContext {
        model,
        t: 0.0,
        x,
        v,
    };
    let mut f = vec![Vec3::<f64>::ZERO; x.len()];
    force.accumulate(&ctx, &mut f);
    f
}

#[test]
fn floating_spheres_settle_at_the_archimedes_depth() {
    // Weight ρ_s·V·g = buoyancy ρ_f·V_sub·g: the submerged fraction is ρ_s/ρ_f. Dropped from
    // 0.3 m above the water, with fluid drag.
    for rho_s in [250.0, 500.0, 800.0] {
        let r = 0.1;
        let mut w = sphere(r, rho_s, 0.3, IntegratorKind::Leapfrog, 1e-3);
        w.add_force(Box::new(Gravity::earth()));
        w.add_force(Box::new(Buoyancy {
            drag: 20.0,
            ..Buoyancy::water(0.0)
        }));
        w.step_n(20_000).unwrap();
        let y = w.positions()[0].y;
        let fraction = Buoyancy::submerged_volume(r, -(y - r)) / (4.0 / 3.0 * PI * r.powi(3));
        println!(
            "ρ_s = {rho_s}: submerged fraction {fraction:.6}, expected {}",
            rho_s / 1000.0
        );
        assert!(
            (fraction - rho_s / 1000.0).abs() < 1e-3,
            "ρ_s = {rho_s}: fraction {fraction}"
        );
        assert!(w.velocities()[0].length() < 1e-3);
    }
}

#[test]
fn a_dense_sphere_sinks_and_a_submerged_one_gets_the_full_archimedes_force() {
    let r = 0.05;
    let mut w = sphere(r, 2000.0, 0.0, IntegratorKind::Leapfrog, 1e-3);
    w.add_force(Box::new(Gravity::earth()));
    w.add_force(Box::new(Buoyancy {
        drag: 5.0,
        ..Buoyancy::water(0.0)
    }));
    w.step_n(2000).unwrap();
    assert!(
        w.positions()[0].y < -0.5,
        "a sphere twice as dense as water sinks"
    );
    // Exactly ρ_f·V·g up, deep under the surface; half of it when half submerged.
    let model = w.model().clone();
    let mut b = Buoyancy::water(0.0);
    let v = [Vec3::<f64>::ZERO];
    let full = total_force(&mut b, &model, &[Vec3::<f64>::new(0.0, -3.0, 0.0)], &v)[0];
    let expected = 1000.0 * 4.0 / 3.0 * PI * r.powi(3) * G;
    assert_eq!(full.x, 0.0);
    assert!(
        (full.y / expected - 1.0).abs() < 1e-14,
        "{} vs {expected}",
        full.y
    );
    let half = total_force(&mut b, &model, &[Vec3::<f64>::ZERO], &v)[0];
    assert!((half.y / (0.5 * expected) - 1.0).abs() < 1e-14);
    let dry = total_force(&mut b, &model, &[Vec3::<f64>::new(0.0, r * 1.001, 0.0)], &v)[0];
    assert_eq!(dry, Vec3::<f64>::ZERO);
}

#[test]
fn bobbing_without_drag_conserves_gravity_plus_buoyancy_energy() {
    // The buoyancy potential ρ_f·g·∫V_sub ds makes the bobbing conservative.
    let mut w = sphere(0.1, 400.0, 0.15, IntegratorKind::Leapfrog, 1e-4);
    w.add_force(Box::new(Gravity::earth()));
    w.add_force(Box::new(Buoyancy::water(0.0)));
    let e0 = w.energy();
    let scale = e0.potential_term("gravity").unwrap().abs().max(1.0);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        w.step_n(200).unwrap();
        worst = worst.max((w.energy().total - e0.total).abs() / scale);
    }
    assert!(w.positions()[0].y < 0.15);
    assert!(worst < 1e-4, "energy error {worst}");
}

/// One triangle (unit right triangle, area ½, normal +z) and one lone particle.
fn triangle_model() -> (Model<f64>, Vec<Vec3<f64>>) {
    let mut b = ModelBuilder::new();
    let cloth = ClothDesc {
        name: "square".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 1.0, 0.0],
        width: 2,
        height: 2,
        spacing: 1.0,
        particle_mass: 1.0,
        radius: 0.0,
        structural: SpringParams::new(1.0, 0.0),
        shear: None,
        bending: None,
        pins: Vec::new(),
    };
    b.cloth(&cloth).unwrap();
    let mut lone = Particle::at([5.0, 0.0, 0.0], 1.0);
    lone.radius = 0.1;
    b.add_particle(lone);
    let (model, state) = b.finalize::<f64>().unwrap();
    (model, state.x)
}

#[test]
fn wind_on_a_triangle_follows_the_formula_and_its_orientation() {
    // A 1 m square cloth (two triangles, normal ±z), ρ = 1.2, C = 1, |u| = 10 m/s face-on:
    // each triangle ½·ρ·C·A·(n·u)·|u|·n = ½·1.2·0.5·100 = 30 N along the wind.
    let (model, x) = triangle_model();
    let v = vec![Vec3::<f64>::ZERO; x.len()];
    let sum = |f: &[Vec3<f64>]| f[..4].iter().fold(Vec3::<f64>::ZERO, |a, &b| a + b);
    let mut face_on = Wind::<f64>::new(WindParams::constant([0.0, 0.0, 10.0])).unwrap();
    let f = total_force(&mut face_on, &model, &x, &v);
    assert!(
        (sum(&f) - Vec3::<f64>::new(0.0, 0.0, 60.0)).length() < 1e-12,
        "{:?}",
        sum(&f)
    );
    // Shared equally: corner 0 is in both triangles, corner 1 in one.
    assert!((f[0].z - 20.0).abs() < 1e-12 && (f[1].z - 10.0).abs() < 1e-12);
    // Lone particle: ½·ρ·C·π r²·|u|·u.
    assert!((f[4].z - 0.5 * 1.2 * PI * 0.01 * 100.0).abs() < 1e-12);
    // Edge-on: nothing on the cloth.
    let mut edge_on = Wind::<f64>::new(WindParams::constant([10.0, 0.0, 0.0])).unwrap();
    assert!(sum(&total_force(&mut edge_on, &model, &x, &v)).length() < 1e-12);
    // Reversed wind, reversed force; at 45° the normal force is (n·u)|u| = 10·cos45°·10.
    let mut reversed = Wind::<f64>::new(WindParams::constant([0.0, 0.0, -10.0])).unwrap();
    assert!((sum(&total_force(&mut reversed, &model, &x, &v)) + sum(&f)).length() < 1e-12);
    let d = 10.0 / 2f64.sqrt();
    let mut oblique = Wind::<f64>::new(WindParams::constant([d, 0.0, d])).unwrap();
    let fo = sum(&total_force(&mut oblique, &model, &x, &v));
    assert!(
        fo.x.abs() < 1e-12 && (fo.z - 60.0 / 2f64.sqrt()).abs() < 1e-12,
        "{fo:?}"
    );
    // The cloth moving with the wind feels nothing.
    let moving = vec![Vec3::<f64>::new(0.0, 0.0, 10.0); x.len()];
    assert!(
        total_force(&mut face_on, &model, &x, &moving)
            .iter()
            .all(|f| f.length() < 1e-12)
    );
}

#[test]
fn a_flag_side_on_gets_almost_nothing_and_face_on_the_most() {
    // A hanging 10 × 10 flag (plane xy, normal z) pinned along its top row, wind along z or x.
    let lateral = |wind: [f64; 3]| {
        let mut b = ModelBuilder::new();
        b.cloth(&ClothDesc {
            name: "flag".into(),
            origin: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, -1.0, 0.0],
            width: 10,
            height: 10,
            spacing: 0.1,
            particle_mass: 0.01,
            radius: 0.0,
            structural: SpringParams::new(200.0, 0.1),
            shear: Some(SpringParams::new(50.0, 0.05)),
            bending: None,
            pins: (0..10).map(|i| (i, 0)).collect(),
        })
        .unwrap();
        let (model, state) = b.finalize::<f64>().unwrap();
        let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3).unwrap();
        w.add_force(Box::new(
            Wind::<f64>::new(WindParams::constant(wind)).unwrap(),
        ));
        w.step_n(300).unwrap();
        w.positions().iter().map(|p| p.z.abs()).fold(0.0, f64::max)
    };
    let (face, side) = (lateral([0.0, 0.0, 8.0]), lateral([8.0, 0.0, 0.0]));
    assert!(face > 0.05, "face-on the flag blows out: {face}");
    assert!(side < 1e-9, "side-on it stays in its plane: {side}");
}

#[test]
fn air_drag_is_quadratic_in_speed_and_dissipates() {
    // f = −½·ρ·C_d·A·|v|·v; with A = π r².
    let mut b = ModelBuilder::new();
    let mut p = Particle::at([0.0; 3], 1.0).with_velocity([3.0, 4.0, 0.0]);
    p.radius = 0.2;
    b.add_particle(p);
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut drag = AirDrag::spheres();
    let f = total_force(&mut drag, &model, &state.x, &state.v)[0];
    let c = 0.5 * 1.2 * 0.47 * PI * 0.04;
    assert!((f - Vec3::<f64>::new(-3.0, -4.0, 0.0) * (5.0 * c)).length() < 1e-12);
    let ctx = ForceContext {
        model: &model,
        t: 0.0,
        x: &state.x,
        v: &state.v,
    };
    assert!((Force::<f64>::dissipation(&drag, &ctx) - c * 125.0).abs() < 1e-12);
    // A falling sphere reaches the terminal speed sqrt(m·g / (½·ρ·C_d·A)).
    let mut w = World::new(model, state, IntegratorKind::VelocityVerlet, 1e-3).unwrap();
    w.set_velocities(&[Vec3::<f64>::ZERO]).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.add_force(Box::new(AirDrag {
        area: Some(0.5),
        ..AirDrag::spheres()
    }));
    w.step_n(20_000).unwrap();
    let terminal = (G / (0.5 * 1.2 * 0.47 * 0.5)).sqrt();
    assert!((w.velocities()[0].length() / terminal - 1.0).abs() < 1e-6);
    let e = w.energy();
    assert!(
        e.dissipated > 0.0
            && ((e.total + e.dissipated) / e.potential_term("gravity").unwrap()).abs() < 1.0
    );
}
