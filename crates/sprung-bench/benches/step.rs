//! Criterion benches: the spring force evaluation alone, a cloth step for every integrator in
//! f32 and f64, a full symplectic-Euler cloth step at 64², 256² and 1024² particles (fused
//! and generic), and the fixed-step loop overhead on a tiny scene. The cloth is the one of
//! bench/cloth.toml. Run with `cargo bench -p sprung-bench --bench step`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sprung::forces::{Force, ForceContext, Gravity, SpringForces};
use sprung::{ClothDesc, IntegratorKind, ModelBuilder, Real, Vec3, World};

fn cloth<R: Real>(n: usize, kind: IntegratorKind) -> World<R> {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc::bench(n)).expect("valid cloth");
    let (model, state) = b.finalize::<R>().expect("valid model");
    let mut w = World::new(model, state, kind, 1.0 / 600.0).expect("valid world");
    w.add_force(Box::new(Gravity::earth()));
    w.set_energy_tracking(false);
    w
}

fn spring_forces(c: &mut Criterion) {
    let mut g = c.benchmark_group("spring_forces_accumulate");
    for n in [64usize, 256] {
        let mut w = cloth::<f32>(n, IntegratorKind::SymplecticEuler);
        w.step_n(20).expect("stable"); // stretched springs, moving ends
        let v = w.velocities();
        let mut f = vec![Vec3::<f32>::ZERO; w.model().particle_count()];
        let mut springs = SpringForces::<f32>::new();
        g.throughput(Throughput::Elements(w.model().springs.len() as u64));
        g.bench_function(BenchmarkId::new("f32", n), |b| {
            b.iter(|| {
                let ctx = ForceContext {
                    model: w.model(),
                    t: 0.0,
                    x: w.positions(),
                    v: &v,
                };
                springs.accumulate(&ctx, &mut f);
            })
        });
    }
    g.finish();
}

fn integrators(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloth_64x64_step");
    let n = 64;
    for kind in IntegratorKind::ALL {
        let mut w32 = cloth::<f32>(n, kind);
        g.throughput(Throughput::Elements(w32.model().springs.len() as u64));
        g.bench_function(BenchmarkId::new(kind.name(), "f32"), |b| {
            b.iter(|| w32.step().expect("stable"))
        });
        let mut w64 = cloth::<f64>(n, kind);
        g.bench_function(BenchmarkId::new(kind.name(), "f64"), |b| {
            b.iter(|| w64.step().expect("stable"))
        });
    }
    g.finish();
}

fn sizes(c: &mut Criterion) {
    let mut g = c.benchmark_group("cloth_step_symplectic_euler");
    g.sample_size(10);
    for n in [64usize, 256, 1024] {
        for fused in [true, false] {
            let mut w = cloth::<f32>(n, IntegratorKind::SymplecticEuler);
            w.set_fused_step(fused);
            let label = if fused { "f32_fused" } else { "f32_generic" };
            g.throughput(Throughput::Elements(w.model().particle_count() as u64));
            g.bench_function(BenchmarkId::new(label, n), |b| {
                b.iter(|| w.step().expect("stable"))
            });
        }
        let mut w = cloth::<f64>(n, IntegratorKind::SymplecticEuler);
        g.bench_function(BenchmarkId::new("f64_fused", n), |b| {
            b.iter(|| w.step().expect("stable"))
        });
    }
    g.finish();
}

fn fixed_step_loop(c: &mut Criterion) {
    let mut w = cloth::<f32>(2, IntegratorKind::SymplecticEuler);
    let mut lp = sprung::FixedStepLoop::new(1.0 / 600.0, 8).expect("valid loop");
    c.bench_function("fixed_step_loop_tiny_frame", |b| {
        b.iter(|| w.advance_frame(&mut lp, 1.0 / 60.0).expect("stable"))
    });
}

criterion_group!(benches, spring_forces, integrators, sizes, fixed_step_loop);
criterion_main!(benches);
