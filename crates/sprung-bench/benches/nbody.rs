//! Criterion benches of n-body gravity (physics.md §4): one force evaluation of Barnes–Hut
//! (θ = 0.5) from 10³ to 10⁶ bodies, which should grow as N log N, and of the direct sum from
//! 10³ to 3·10⁴, which grows as N². Bodies are uniform in the unit cube (a fixed PRNG), f64.
//! Run with `cargo bench -p sprung-bench --bench nbody` (the 10⁶ case takes seconds per sample;
//! `-- barnes_hut/1000000` or `-- direct` picks one group).

use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use sprung::forces::{Force, ForceContext, NBodyGravity, NBodyMethod, NBodyParams};
use sprung::{Model, ModelBuilder, Particle, Vec3};
use std::time::Duration;

/// `n` bodies uniform in the unit cube, unit masses; the model and the positions.
fn bodies(n: usize) -> (Model<f64>, Vec<Vec3<f64>>) {
    let mut s: u64 = 12345;
    let mut next = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut b = ModelBuilder::new();
    for _ in 0..n {
        b.add_particle(Particle::at([next(), next(), next()], 1.0));
    }
    let (model, state) = b.finalize::<f64>().expect("valid bodies");
    (model, state.x)
}

fn run(c: &mut Criterion, group: &str, method: NBodyMethod, sizes: &[usize]) {
    let mut g = c.benchmark_group(group);
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    for &n in sizes {
        let (model, x) = bodies(n);
        let v = vec![Vec3::<f64>::ZERO; n];
        let mut f = vec![Vec3::<f64>::ZERO; n];
        let mut force =
            NBodyGravity::<f64>::new(NBodyParams::new(1.0, 1e-3, method)).expect("valid");
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                let ctx = ForceContext {
                    model: &model,
                    t: 0.0,
                    x: &x,
                    v: &v,
                };
                force.accumulate(&ctx, &mut f);
            })
        });
    }
    g.finish();
}

fn barnes_hut(c: &mut Criterion) {
    run(
        c,
        "barnes_hut",
        NBodyMethod::BarnesHut { theta: 0.5 },
        &[1_000, 10_000, 100_000, 1_000_000],
    );
}

fn direct(c: &mut Criterion) {
    run(
        c,
        "direct",
        NBodyMethod::Direct,
        &[1_000, 3_000, 10_000, 30_000],
    );
}

criterion_group!(benches, barnes_hut, direct);
criterion_main!(benches);
