//! Criterion benches of contact: the spatial hash's pair search at a fixed density for
//! growing N (its cost per particle stays flat: O(N)), against the O(N²) check for small N,
//! and one step of a pile of grains with particle collisions and walls.
//! Run with `cargo bench -p sprung-bench --bench contact`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sprung::collide::{SpatialHash, pairs_brute_force};
use sprung::forces::Gravity;
use sprung::{
    Collider, IntegratorKind, LatticeDesc, Material, ModelBuilder, ParticleCollisions, Shape, Vec3,
    World, vec3,
};

/// `n` particles of radius 0.01 m at random in a cube holding about 8 per 10 cm³ cell.
fn cloud(n: usize) -> (Vec<Vec3<f64>>, Vec<f64>) {
    let side = (n as f64 / 8_000.0).cbrt();
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let x = (0..n)
        .map(|_| vec3::<f64>(side * next(), side * next(), side * next()))
        .collect();
    (x, vec![0.01; n])
}

fn hash(c: &mut Criterion) {
    let mut g = c.benchmark_group("pairs");
    for n in [1_000, 4_000, 16_000, 64_000] {
        let (x, r) = cloud(n);
        let mut h = SpatialHash::new();
        let mut out = Vec::new();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("hash", n), &n, |b, _| {
            b.iter(|| h.pairs(&x, &r, 0.0, &mut out))
        });
        if n <= 4_000 {
            g.bench_with_input(BenchmarkId::new("brute_force", n), &n, |b, _| {
                b.iter(|| pairs_brute_force(&x, &r, 0.0))
            });
        }
    }
    g.finish();
}

fn pile_step(c: &mut Criterion) {
    let mut b = ModelBuilder::new();
    let d = LatticeDesc {
        name: "grains".into(),
        origin: [-0.2, 0.02, -0.2],
        size: [20, 10, 20],
        spacing: 0.022,
        particle_mass: 0.01,
        radius: 0.01,
        velocity: [0.0; 3],
        structural: None,
        shear: None,
        bending: None,
        jitter: 0.2,
    };
    b.lattice(&d).expect("valid lattice");
    let (model, state) = b.finalize::<f64>().expect("valid model");
    let mut w =
        World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3).expect("valid world");
    w.add_force(Box::new(Gravity::earth()));
    w.add_collider(Collider::new(
        "floor",
        Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).expect("plane"),
    ))
    .expect("collider");
    w.set_particle_collisions(Some(ParticleCollisions {
        material: Material::new(0.0, 0.3),
        ..Default::default()
    }))
    .expect("settings");
    w.set_energy_tracking(false);
    c.bench_function("pile_4000_step", |bch| {
        bch.iter(|| w.step().expect("stable"))
    });
}

criterion_group!(benches, hash, pile_step);
criterion_main!(benches);
