//! Particle–particle contacts (physics.md §5): the spatial hash finds exactly the pairs of
//! the O(N²) check; a pile stacks; results are the same for 1 and 2 threads.

use sprung::collide::{SpatialHash, pairs_brute_force};
use sprung::forces::Gravity;
use sprung::{
    Collider, IntegratorKind, LatticeDesc, Material, ModelBuilder, ParticleCollisions, Shape, Vec3,
    World, vec3,
};

/// A fixed simple PRNG (xorshift64*), numbers in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn the_hash_finds_exactly_the_brute_force_pairs() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut hash = SpatialHash::new();
    let mut out = Vec::new();
    for (n, side, rmax, thickness) in [
        (300, 1.0, 0.05, 0.0),
        (800, 2.0, 0.04, 0.06),
        (500, 0.3, 0.02, 0.0),
        (64, 10.0, 1.0, 0.0),
    ] {
        let x: Vec<Vec3<f64>> = (0..n)
            .map(|_| {
                vec3::<f64>(
                    side * (rng.next() - 0.5),
                    side * rng.next(),
                    -side * rng.next(),
                )
            })
            .collect();
        let r: Vec<f64> = (0..n).map(|_| rmax * rng.next()).collect();
        hash.pairs(&x, &r, thickness, &mut out);
        let brute = pairs_brute_force(&x, &r, thickness);
        assert_eq!(out, brute, "n = {n}, side = {side}");
        assert!(!brute.is_empty(), "the test sets should touch somewhere");
        // f32 too.
        let x32: Vec<Vec3<f32>> = x.iter().map(|p| vec3::<f32>(p.x, p.y, p.z)).collect();
        let r32: Vec<f32> = r.iter().map(|&v| v as f32).collect();
        let mut out32 = Vec::new();
        hash.pairs(&x32, &r32, thickness, &mut out32);
        assert_eq!(out32, pairs_brute_force(&x32, &r32, thickness));
    }
}

/// `n × n × layers` particles of radius `r` above a walled floor.
fn pile(kind: IntegratorKind, n: usize, layers: usize, r: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    let d = LatticeDesc {
        name: "grains".into(),
        origin: [-(n as f64) * r, 2.0 * r, -(n as f64) * r],
        size: [n, layers, n],
        spacing: 2.2 * r,
        particle_mass: 0.01,
        radius: r,
        velocity: [0.0; 3],
        structural: None,
        shear: None,
        bending: None,
        jitter: 0.2,
    };
    b.lattice(&d).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, 1e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    let m = Material::new(0.1, 0.4);
    let half = 1.2 * n as f64 * r;
    for (p, nrm) in [
        ([0.0; 3], [0.0, 1.0, 0.0]),
        ([-half, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([half, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ([0.0, 0.0, -half], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, half], [0.0, 0.0, -1.0]),
    ] {
        w.add_collider(Collider::new("wall", Shape::plane(p, nrm).unwrap()).with_material(m))
            .unwrap();
    }
    let pc = ParticleCollisions {
        thickness: 0.0,
        material: Material::new(0.0, 0.3),
        iterations: 4,
    };
    w.set_particle_collisions(Some(pc)).unwrap();
    w
}

#[test]
fn a_pile_of_particles_stacks() {
    let r = 0.02;
    let mut w = pile(IntegratorKind::SymplecticEuler, 6, 6, r);
    w.step_n(1500).unwrap();
    let x = w.positions();
    let model = w.model();
    let pairs = pairs_brute_force(x, &model.radius, 0.0);
    let worst = pairs
        .iter()
        .map(|&[i, j]| 2.0 * r - (x[j as usize] - x[i as usize]).length())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.3 * r,
        "particles overlap by up to {worst} m (radius {r})"
    );
    let top = x.iter().map(|p| p.y).fold(f64::MIN, f64::max);
    // 216 grains in a 0.29 m square: at least three layers stay stacked.
    assert!(top > 5.0 * r, "the pile collapsed flat: top at {top}");
    let v = w.velocities();
    let fastest = v.iter().map(|p| p.length()).fold(0.0, f64::max);
    assert!(
        fastest < 0.2,
        "the pile should have settled, fastest {fastest} m/s"
    );
    let e = w.energy();
    assert!(e.dissipated > 0.0);
}

#[test]
fn contacts_are_the_same_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            // Enough particles for the parallel paths (PARALLEL_THRESHOLD).
            let mut w = pile(IntegratorKind::Verlet, 26, 25, 0.01);
            w.step_n(60).unwrap();
            let e = w.energy();
            (
                w.positions().to_vec(),
                w.velocities(),
                e.dissipated.to_bits(),
            )
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.0.len() > 16_384);
    assert!(
        a.0 == b.0 && a.1 == b.1 && a.2 == b.2,
        "results differ between 1 and 2 threads"
    );
}
