//! Mass-spring bodies (physics.md §6): ropes ("particles along a polyline, a spring between
//! neighbours, optional bending springs between i and i+2") and cloth ("a W×H grid;
//! structural springs (horizontal, vertical), shear springs (diagonals), bending springs
//! (two apart); triangles …; pins (w = 0) anywhere"), and their statics under gravity.

use crate::common;
use crate::common::cloth;
use sprung::forces::{Force, ForceContext, Gravity, SpringForces};
use sprung::real::to_f64;
use sprung::{
    BodyKind, IntegratorKind, ModelBuilder, RopeDesc, SpringFamily, SpringParams, Vec3,
    VelocityDamping, World,
};

fn rope_desc(segments: usize, bending: bool) -> RopeDesc {
    RopeDesc {
        name: "rope".into(),
        start: [0.0, 0.0, 0.0],
        end: [0.0, -1.0, 0.0],
        segments,
        particle_mass: 0.1,
        radius: 0.01,
        stretch: SpringParams::new(100.0, 0.2),
        bending: bending.then(|| SpringParams::new(10.0, 0.0)),
        pin_start: true,
        pin_end: false,
    }
}

fn count(families: &[SpringFamily], f: SpringFamily) -> usize {
    families.iter().filter(|&&g| g == f).count()
}

#[test]
fn rope_has_n_plus_one_particles_n_structural_and_n_minus_one_bending_springs() {
    for n in [1, 2, 7, 30] {
        let mut b = ModelBuilder::new();
        let mut d = rope_desc(n, true);
        d.pin_end = true;
        let h = b.rope(&d).unwrap();
        let (model, _) = b.finalize::<f64>().unwrap();
        assert_eq!(model.particle_count(), n + 1);
        assert_eq!(h.particles, 0..n + 1);
        let fam = &model.springs.family;
        assert_eq!(count(fam, SpringFamily::Structural), n, "n = {n}");
        assert_eq!(count(fam, SpringFamily::Bending), n - 1, "n = {n}");
        assert_eq!(model.springs.len(), 2 * n - 1);
        let seg = 1.0 / n as f64;
        for (s, family) in fam.iter().enumerate() {
            let (a, c) = (model.springs.a[s] as usize, model.springs.b[s] as usize);
            let (want_gap, want_rest) = match family {
                SpringFamily::Structural => (1, seg),
                SpringFamily::Bending => (2, 2.0 * seg),
                f => panic!("unexpected family {f:?}"),
            };
            assert_eq!(c - a, want_gap, "spring {s}");
            assert!(
                (model.springs.rest_length[s] - want_rest).abs() < 1e-15,
                "spring {s}"
            );
        }
        // Pinned ends have inverse mass 0; the others 1/m.
        assert_eq!(model.inv_mass[0], 0.0);
        assert_eq!(model.inv_mass[n], 0.0);
        for i in 1..n {
            assert!((model.inv_mass[i] - 10.0).abs() < 1e-12);
        }
        assert_eq!(model.bodies[0].kind, BodyKind::Rope);
    }
}

#[test]
fn cloth_has_the_right_counts_of_particles_springs_and_triangles() {
    for (w, h) in [(2, 2), (3, 2), (5, 4), (9, 7)] {
        let world = cloth::<f64>(
            w,
            h,
            vec![(0, 0), (w - 1, h - 1)],
            IntegratorKind::Leapfrog,
            1e-3,
        );
        let m = world.model();
        let fam = &m.springs.family;
        assert_eq!(m.particle_count(), w * h);
        assert_eq!(
            count(fam, SpringFamily::Structural),
            (w - 1) * h + w * (h - 1),
            "{w}x{h}"
        );
        assert_eq!(
            count(fam, SpringFamily::Shear),
            2 * (w - 1) * (h - 1),
            "{w}x{h}"
        );
        assert_eq!(
            count(fam, SpringFamily::Bending),
            (w - 2) * h + w * (h - 2),
            "{w}x{h}"
        );
        assert_eq!(m.triangles.len(), 2 * (w - 1) * (h - 1), "{w}x{h}");
        // Rest lengths: spacing, spacing·√2, 2·spacing.
        let s = 0.02;
        for (k, family) in fam.iter().enumerate() {
            let want = match family {
                SpringFamily::Structural => s,
                SpringFamily::Shear => s * 2f64.sqrt(),
                SpringFamily::Bending => 2.0 * s,
                f => panic!("unexpected family {f:?}"),
            };
            assert!(
                (m.springs.rest_length[k] - want).abs() < 1e-15,
                "spring {k}: {family:?}"
            );
        }
        // The triangles tile the sheet: each has area s²/2, together (W−1)(H−1)·s².
        let x = world.positions();
        let area: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (x[t[0] as usize], x[t[1] as usize], x[t[2] as usize]);
                let ar = 0.5 * (b - a).cross(c - a).length();
                assert!((ar - 0.5 * s * s).abs() < 1e-15);
                ar
            })
            .sum();
        assert!((area - ((w - 1) * (h - 1)) as f64 * s * s).abs() < 1e-14);
        // Pins: (0, 0) and (W−1, H−1) only; particle (i, j) is j·W + i.
        for i in 0..m.particle_count() {
            let pinned = i == 0 || i == w * h - 1;
            assert_eq!(m.is_pinned(i), pinned, "particle {i}");
        }
        assert_eq!(
            m.bodies[0].kind,
            BodyKind::Cloth {
                width: w,
                height: h
            }
        );
    }
}

#[test]
fn hanging_rope_comes_to_rest_stretched_by_the_weight_below_each_spring() {
    // Statics: the spring between particles k and k+1 carries the weight of the n − k
    // particles below it, so its extension is (n − k)·m·g / stiffness; the lowest particle
    // hangs straight below the pin at −(L + m·g·n(n+1)/(2·stiffness)).
    let (n, m, k, g) = (10, 0.1, 100.0, 9.81);
    let mut b = ModelBuilder::new();
    b.rope(&rope_desc(n, false)).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 2e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.set_damping(VelocityDamping::Exact(0.99)).unwrap();
    w.step_n(5_000).unwrap(); // 10 s: the slowest mode has decayed by ~e^-23
    let x = w.positions().to_vec();
    assert_eq!(x[0], Vec3::<f64>::ZERO, "the pin moved");
    for s in 0..n {
        let ext = (x[s + 1] - x[s]).length() - 1.0 / n as f64;
        let want = (n - s) as f64 * m * g / k;
        assert!(
            (ext / want - 1.0).abs() < 1e-3,
            "spring {s}: extension {ext}, statics {want}"
        );
    }
    let lowest = x
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.y.total_cmp(&b.1.y))
        .unwrap();
    assert_eq!(lowest.0, n, "the free end is the lowest point");
    let depth = 1.0 + m * g * (n * (n + 1)) as f64 / (2.0 * k);
    assert!(
        (lowest.1.y + depth).abs() < 1e-3 * depth,
        "lowest y {} vs {}",
        lowest.1.y,
        -depth
    );
    assert!(
        lowest.1.x.abs() < 1e-9 && lowest.1.z.abs() < 1e-9,
        "not below the pin"
    );
    assert!(
        w.velocities().iter().all(|v| v.length() < 1e-6),
        "not at rest"
    );
}

#[test]
fn f32_cloth_in_free_fall_keeps_its_shape_and_its_centre_falls_as_g_t2_over_2() {
    // No pins: the springs are internal, so the centre of mass falls exactly as g·t²/2; the
    // cloth starts at rest length, so it just falls rigidly.
    let mut w = cloth::<f32>(12, 12, vec![], IntegratorKind::Leapfrog, 1.0 / 600.0);
    let x0: Vec<[f64; 3]> = w.positions().iter().map(|&p| to_f64::<f32>(p)).collect();
    w.step_n(300).unwrap();
    let t = w.time();
    let drop = -0.5 * 9.81 * t * t;
    let n = x0.len() as f64;
    let com_y: f64 = w.positions().iter().map(|p| f64::from(p.y)).sum::<f64>() / n;
    assert!(
        (com_y - drop).abs() < 1e-4,
        "centre at {com_y}, closed form {drop}"
    );
    for (p, q) in w.positions().iter().zip(&x0) {
        let expected = [q[0], q[1] + drop, q[2]];
        let d = common::norm(common::sub(to_f64::<f32>(*p), expected));
        assert!(d < 1e-4, "a particle left the rigid fall by {d} m");
    }
}

#[test]
fn f32_hanging_cloth_settles_with_its_pins_carrying_the_weight() {
    // A vertical 10 × 10 f32 cloth pinned at its two top corners, damped to rest. Statics:
    // the spring forces on the pins add up to the weight of the free particles (downward),
    // and the free particles feel no net force.
    let (side, m, g) = (10, 0.01, 9.81);
    let mut b = ModelBuilder::new();
    b.cloth(&sprung::ClothDesc {
        name: "banner".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, -1.0, 0.0],
        width: side,
        height: side,
        spacing: 0.02,
        particle_mass: m,
        radius: 0.0,
        structural: SpringParams::new(20.0, 0.01),
        shear: Some(SpringParams::new(5.0, 0.005)),
        bending: Some(SpringParams::new(1.0, 0.0)),
        pins: vec![(0, 0), (side - 1, 0)],
    })
    .unwrap();
    let (model, state) = b.finalize::<f32>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 1.0 / 600.0).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.set_damping(VelocityDamping::Exact(0.99)).unwrap();
    w.step_n(6_000).unwrap();
    let v = w.velocities();
    let ctx = ForceContext {
        model: w.model(),
        t: w.time(),
        x: w.positions(),
        v: &v,
    };
    let mut f = vec![Vec3::<f32>::ZERO; v.len()];
    SpringForces::<f32>::new().accumulate(&ctx, &mut f);
    let pins = [0, side - 1];
    let pin_force: f64 = pins.iter().map(|&i| f64::from(f[i].y)).sum();
    let weight = (side * side - 2) as f64 * m * g;
    assert!(
        (pin_force + weight).abs() < 1e-2 * weight,
        "pins pulled by {pin_force}, weight {weight}"
    );
    for (i, fi) in f.iter().enumerate() {
        if pins.contains(&i) {
            continue;
        }
        let net = (*fi + Vec3::<f32>::new(0.0, -(m * g) as f32, 0.0)).length();
        assert!(
            f64::from(net) < 1e-2 * m * g,
            "particle {i}: net force {net}"
        );
    }
    assert!(w.positions().iter().all(|p| p.is_finite()));
}
