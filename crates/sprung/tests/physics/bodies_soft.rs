//! Soft bodies, hair and attachments (physics.md §6): lattice and mesh builders, a pressure
//! ball that keeps its volume, hair that follows its moving root, pins that let go.

use sprung::forces::{Ambient, Gravity, Pressure, enclosed_volume};
use sprung::real::to_f64;
use sprung::{
    Attachment, BodyKind, Collider, Curl, HairDesc, IntegratorKind, LatticeDesc, Material,
    MeshDesc, ModelBuilder, Particle, Scalp, Shape, SpringFamily, SpringParams, VelocityDamping,
    World,
};

/// An icosphere of radius `r`: the icosahedron subdivided `n` times, projected on the sphere.
fn icosphere(r: f64, n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut mid = std::collections::BTreeMap::new();
        let mut split = |a: u32, b: u32, v: &mut Vec<[f64; 3]>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (v[a as usize], v[b as usize]);
                v.push([0, 1, 2].map(|k| (p[k] + q[k]) / 2.0));
                (v.len() - 1) as u32
            })
        };
        let mut g = Vec::new();
        for [a, b, c] in f {
            let (ab, bc, ca) = (
                split(a, b, &mut v),
                split(b, c, &mut v),
                split(c, a, &mut v),
            );
            g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    for p in &mut v {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = p.map(|c| c * r / l);
    }
    (v, f)
}

#[test]
fn a_pressure_ball_keeps_its_volume_on_the_ground() {
    let (mut v, f) = icosphere(0.3, 2);
    for p in &mut v {
        p[1] += 0.6;
    }
    let mut b = ModelBuilder::new();
    let d = MeshDesc {
        name: "ball".into(),
        vertices: v,
        triangles: f,
        tetrahedra: Vec::new(),
        particle_mass: 0.01,
        radius: 0.01,
        velocity: [0.0; 3],
        structural: SpringParams::new(300.0, 0.5),
        bending: Some(SpringParams::new(30.0, 0.1)),
    };
    let h = b.mesh(&d).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    assert_eq!(model.bodies[0].kind, BodyKind::Mesh);
    assert_eq!(h.particles.len(), 162);
    assert_eq!(model.triangles.len(), 320);
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 5e-4).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    let p = Pressure::for_body(w.model(), w.positions(), "ball", 1000.0, Ambient::Rest).unwrap();
    let (faces, v0) = (p.faces().to_vec(), p.rest_volume());
    assert!((v0 - 4.0 / 3.0 * std::f64::consts::PI * 0.027).abs() < 0.05 * v0);
    w.add_force(Box::new(p));
    w.set_damping(VelocityDamping::Exact(0.5)).unwrap();
    let ground = Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).unwrap();
    w.add_collider(Collider::new("ground", ground).with_material(Material::new(0.2, 0.5)))
        .unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        w.step().unwrap();
        let vol = enclosed_volume::<f64>(&faces, w.positions());
        worst = worst.max((vol - v0).abs() / v0);
    }
    let low = w.positions().iter().map(|p| p.y).fold(f64::MAX, f64::min);
    assert!(
        low < 0.02,
        "the ball should rest on the ground (lowest point {low})"
    );
    eprintln!("pressure ball: largest volume error {:.2} %", 100.0 * worst);
    assert!(
        worst < 0.05,
        "the volume strayed {:.1} % from rest",
        100.0 * worst
    );
    assert!(w.energy().potential_term("pressure").is_some());
}

#[test]
fn the_lattice_has_the_springs_of_a_box() {
    let p = SpringParams::new(100.0, 0.0);
    let d = LatticeDesc {
        name: "jelly".into(),
        origin: [0.0; 3],
        size: [3, 4, 2],
        spacing: 0.1,
        particle_mass: 0.01,
        radius: 0.01,
        velocity: [0.0; 3],
        structural: Some(p),
        shear: Some(p),
        bending: Some(p),
        jitter: 0.0,
    };
    let mut b = ModelBuilder::new();
    b.lattice(&d).unwrap();
    let (m, _) = b.finalize::<f64>().unwrap();
    let n = |f| m.springs.family.iter().filter(|&&x| x == f).count();
    let (x, y, z) = (3, 4, 2);
    assert_eq!(
        n(SpringFamily::Structural),
        (x - 1) * y * z + x * (y - 1) * z + x * y * (z - 1)
    );
    let faces = 2 * ((x - 1) * (y - 1) * z + (x - 1) * y * (z - 1) + x * (y - 1) * (z - 1));
    assert_eq!(
        n(SpringFamily::Shear),
        faces + 4 * (x - 1) * (y - 1) * (z - 1)
    );
    assert_eq!(n(SpringFamily::Bending), (x - 2) * y * z + x * (y - 2) * z);
    assert_eq!(
        m.triangles.len(),
        2 * 2 * ((x - 1) * (y - 1) + (x - 1) * (z - 1) + (y - 1) * (z - 1))
    );
    assert_eq!(m.bodies[0].kind, BodyKind::Lattice { size: [3, 4, 2] });
}

#[test]
fn a_tetrahedral_mesh_has_its_edges_and_boundary() {
    let v = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    let d = MeshDesc {
        name: "tets".into(),
        vertices: v,
        triangles: Vec::new(),
        tetrahedra: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
        particle_mass: 0.1,
        radius: 0.0,
        velocity: [0.0; 3],
        structural: SpringParams::new(10.0, 0.0),
        bending: None,
    };
    let mut b = ModelBuilder::new();
    b.mesh(&d).unwrap();
    let (m, _) = b.finalize::<f64>().unwrap();
    assert_eq!(m.springs.len(), 9);
    assert_eq!(m.triangles.len(), 6);
    let bad = MeshDesc {
        tetrahedra: vec![[0, 1, 2, 9]],
        ..d
    };
    assert!(
        ModelBuilder::new()
            .mesh(&bad)
            .unwrap_err()
            .to_string()
            .contains("vertex 9")
    );
}

#[test]
fn hair_follows_its_moving_root_and_keeps_its_curl() {
    let d = HairDesc {
        name: "hair".into(),
        scalp: Scalp::Sphere {
            center: [0.0, 1.0, 0.0],
            radius: 0.2,
            cap_deg: 60.0,
        },
        strands: 30,
        segments: 10,
        length: 0.3,
        particle_mass: 0.001,
        radius: 0.01,
        structural: SpringParams::new(50.0, 0.05),
        bending: Some(SpringParams::new(5.0, 0.01)),
        curl: Some(Curl {
            radius: 0.02,
            turns: 2.0,
        }),
    };
    let mut b = ModelBuilder::new();
    let h = b.hair(&d).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    assert_eq!(h.particles.len(), 30 * 11);
    let mut w = World::new(model, state, IntegratorKind::Verlet, 1e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.set_damping(VelocityDamping::Exact(0.9)).unwrap();
    let head = Shape::sphere([0.0, 1.0, 0.0], 0.2).unwrap();
    let keys = vec![(0.0, [0.0; 3]), (1.0, [0.5, 0.0, 0.0])];
    w.add_collider(
        Collider::new("head", head)
            .with_keyframes(keys.clone())
            .unwrap(),
    )
    .unwrap();
    let roots = d.roots(&h);
    let start: Vec<[f64; 3]> = roots
        .iter()
        .map(|&r| to_f64::<f64>(w.positions()[r]))
        .collect();
    for &r in &roots {
        w.attach(Attachment::path(r, keys.clone())).unwrap();
    }
    w.step_n(1500).unwrap();
    for (k, &r) in roots.iter().enumerate() {
        let p = to_f64::<f64>(w.positions()[r]);
        assert!(
            (p[0] - start[k][0] - 0.5).abs() < 1e-12 && (p[1] - start[k][1]).abs() < 1e-12,
            "root {k} at {p:?}"
        );
    }
    // The tips followed the head, and none is inside it.
    let tips: Vec<usize> = roots.iter().map(|&r| r + 10).collect();
    let mean_x = tips.iter().map(|&t| w.positions()[t].x).sum::<f64>() / 30.0;
    assert!(
        mean_x > 0.35,
        "the hair did not follow the head (tips at x = {mean_x})"
    );
    let c = w.colliders()[0].shape_at(w.time());
    for (i, p) in w.positions().iter().enumerate().skip(1) {
        assert!(c.distance(*p, glam::DVec3::ZERO).0 >= 0.01 * (1.0 - 1e-6) || roots.contains(&i));
    }
    assert!(w.adds_energy());
}

#[test]
fn pins_hold_and_let_go() {
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0, 1.0, 0.0], 1.0));
    let c = b.add_particle(Particle::at([1.0, 1.0, 0.0], 1.0));
    let d = b.add_particle(Particle::at([2.0, 1.0, 0.0], 2.0).with_velocity([0.0, 3.0, 0.0]));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.attach(Attachment::point(a, [0.0, 1.0, 0.0]).released_at(0.5))
        .unwrap();
    w.attach(Attachment::to_particle(d, c)).unwrap();
    w.step_n(500).unwrap();
    assert_eq!(to_f64::<f64>(w.positions()[a]), [0.0, 1.0, 0.0]);
    // Released at t = 0.5: free fall from rest.
    w.step_n(300).unwrap();
    let y = w.positions()[a].y;
    let want = 1.0 - 0.5 * 9.81 * 0.3f64.powi(2);
    assert!(
        (y - want).abs() < 1e-3,
        "released particle at y = {y}, free fall says {want}"
    );
    // c and d move together at their offset, with the momentum they had: (0 + 2·3)/3 = 2 m/s up.
    let (pc, pd) = (
        to_f64::<f64>(w.positions()[c]),
        to_f64::<f64>(w.positions()[d]),
    );
    assert!((pd[0] - pc[0] - 1.0).abs() < 1e-9 && (pd[1] - pc[1]).abs() < 1e-9);
    let vc = to_f64::<f64>(w.velocities()[c]);
    let want_v = 2.0 - 9.81 * 0.8;
    assert!(
        (vc[1] - want_v).abs() < 0.02,
        "joined velocity {vc:?}, momentum says {want_v}"
    );
    assert!(w.energy().dissipated > 0.0, "the inelastic join dissipates");
}
