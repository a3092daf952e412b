//! Plasticity and breaking (physics.md §6; the creep rule is in sprung::plasticity): below
//! yield a spring springs back, above it the permanent strain is what the rule predicts; a
//! bent bar stays bent; a cloth pulled apart tears the same way on every run.

use sprung::forces::{ControlForce, Gravity};
use sprung::{
    Attachment, ClothDesc, IntegratorKind, LatticeDesc, ModelBuilder, Particle, SpringFamily,
    SpringLimits, SpringParams, Vec3, VelocityDamping, World, vec3,
};

/// Two pinned particles 1 m apart joined by one spring with `limits`.
fn held_spring(limits: SpringLimits, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0; 3], 1.0).pinned());
    let c = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0).pinned());
    let s = b.add_spring(a, c, SpringParams::new(100.0, 0.0), None);
    b.set_spring_limits(s..s + 1, None, limits).unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, IntegratorKind::SymplecticEuler, dt).unwrap()
}

fn stretch_to(w: &mut World<f64>, len: f64) {
    let x: Vec<Vec3<f64>> = vec![vec3::<f64>(0.0, 0.0, 0.0), vec3::<f64>(len, 0.0, 0.0)];
    w.set_positions(&x).unwrap();
}

#[test]
fn below_yield_the_rest_length_does_not_change() {
    let mut w = held_spring(SpringLimits::plastic(0.1, 5.0, 0.5), 1e-3);
    stretch_to(&mut w, 1.09);
    w.step_n(500).unwrap();
    stretch_to(&mut w, 0.92);
    w.step_n(500).unwrap();
    stretch_to(&mut w, 1.0);
    w.step_n(10).unwrap();
    assert_eq!(w.model().springs.rest_length[0], 1.0);
}

#[test]
fn above_yield_the_permanent_strain_is_the_creep_rule() {
    let (ey, c, cap) = (0.1, 5.0, 0.5);
    for (len, n) in [(1.3, 200u32), (0.6, 300), (1.25, 1)] {
        let dt = 1e-3;
        let mut w = held_spring(SpringLimits::plastic(ey, c, cap), dt);
        stretch_to(&mut w, len);
        w.step_n(u64::from(n)).unwrap();
        // Unloaded: the spring at its new rest length (strain 0) creeps no more.
        let rest = w.model().springs.rest_length[0];
        stretch_to(&mut w, rest);
        w.step_n(100).unwrap();
        // ℓ(t) = ℓ* + (ℓ₀ − ℓ*)·exp(−c·t), ℓ* = L / (1 ± ε_y).
        let sign = if len > 1.0 { 1.0 } else { -1.0 };
        let target = len / (1.0 + sign * ey);
        let want = target + (1.0 - target) * (-c * dt * f64::from(n)).exp();
        let got = w.model().springs.rest_length[0];
        assert!(
            (got - want).abs() < 1e-12,
            "L = {len}: rest {got}, rule {want}"
        );
        eprintln!(
            "L = {len} for {n} steps: permanent strain {:.6} (rule {:.6})",
            got - 1.0,
            want - 1.0
        );
    }
    // The cap: held far beyond yield for long, the plastic strain stops at ε_max.
    let mut w = held_spring(SpringLimits::plastic(ey, c, cap), 1e-3);
    stretch_to(&mut w, 3.0);
    w.step_n(3000).unwrap();
    assert_eq!(w.model().springs.rest_length[0], 1.5);
    // Plastic work is dissipated.
    assert!(w.energy().dissipated > 0.0);
}

/// A 12 × 3 × 3 cantilever clamped at x = 0, pushed down at its tip for 1 s, then let go.
/// Tip deflection (m) under the load and after it is removed.
fn bar(limits: Option<SpringLimits>) -> (f64, f64) {
    let mut b = ModelBuilder::new();
    let p = SpringParams::new(4000.0, 2.0);
    let d = LatticeDesc {
        name: "bar".into(),
        origin: [0.0; 3],
        size: [12, 3, 3],
        spacing: 0.05,
        particle_mass: 0.01,
        radius: 0.01,
        velocity: [0.0; 3],
        structural: Some(p),
        shear: Some(p),
        bending: Some(SpringParams::new(1000.0, 0.5)),
        jitter: 0.0,
    };
    let h = b.lattice(&d).unwrap();
    for k in 0..3 {
        for j in 0..3 {
            b.pin(h.particles.start + (k * 3 + j) * 12);
        }
    }
    if let Some(l) = limits {
        b.set_spring_limits(h.springs.clone(), None, l).unwrap();
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 2e-4).unwrap();
    w.set_damping(VelocityDamping::Exact(0.95)).unwrap();
    let tip: Vec<u32> = (0..9)
        .map(|kj| (h.particles.start + kj * 12 + 11) as u32)
        .collect();
    let keys = vec![
        (0.0, [0.0, -1.0, 0.0]),
        (1.0, [0.0, -1.0, 0.0]),
        (1.01, [0.0; 3]),
    ];
    w.add_control_force(ControlForce::keyframes(tip.clone(), keys).unwrap())
        .unwrap();
    w.add_force(Box::new(Gravity::new([0.0, 0.0, 0.0])));
    w.step_n(5000).unwrap(); // loaded for 1 s
    let y0 = 0.05; // rest height of the middle of the tip face
    let loaded = y0 - w.positions()[tip[4] as usize].y;
    w.step_n(10_000).unwrap(); // then 2 s to settle
    (loaded, y0 - w.positions()[tip[4] as usize].y)
}

#[test]
fn a_bar_bent_past_yield_stays_bent() {
    let (load_e, elastic) = bar(None);
    let (load_p, plastic) = bar(Some(SpringLimits::plastic(0.01, 50.0, 0.3)));
    eprintln!(
        "tip deflection loaded / unloaded: elastic {load_e:.4} / {elastic:.4} m, plastic {load_p:.4} / {plastic:.4} m"
    );
    assert!(
        elastic.abs() < 0.05 * load_e,
        "the elastic bar should spring back: {load_e} m loaded, {elastic} m after"
    );
    assert!(
        plastic > 0.5 * load_p,
        "the plastic bar should stay bent: {load_p} m loaded, only {plastic} m after"
    );
}

/// (step, a, b) of each broken spring; springs and triangles left; strains at breaking.
type Torn = (Vec<(u64, u32, u32)>, usize, usize, Vec<f64>);

/// A 16 × 8 cloth whose left and right columns are pulled apart at 0.5 m/s each, and its
/// structural springs break at 25 % strain, its shear ones at 35 %.
fn tearing_cloth() -> World<f64> {
    let (wd, ht) = (16, 8);
    let p = SpringParams::new(500.0, 0.2);
    let d = ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 1.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, -1.0, 0.0],
        width: wd,
        height: ht,
        spacing: 0.05,
        particle_mass: 0.01,
        radius: 0.01,
        structural: p,
        shear: Some(SpringParams::new(200.0, 0.1)),
        bending: None,
        pins: Vec::new(),
    };
    let mut b = ModelBuilder::new();
    let h = b.cloth(&d).unwrap();
    b.set_spring_limits(
        h.springs.clone(),
        Some(SpringFamily::Structural),
        SpringLimits::breaking(0.25),
    )
    .unwrap();
    b.set_spring_limits(
        h.springs.clone(),
        Some(SpringFamily::Shear),
        SpringLimits::breaking(0.35),
    )
    .unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::VelocityVerlet, 5e-4).unwrap();
    for j in 0..ht {
        // A slight slant, so that the tear starts somewhere definite.
        let pull = 0.5 + 0.02 * j as f64;
        w.attach(Attachment::path(
            j * wd,
            vec![(0.0, [0.0; 3]), (1.0, [-pull, 0.0, 0.0])],
        ))
        .unwrap();
        w.attach(Attachment::path(
            j * wd + wd - 1,
            vec![(0.0, [0.0; 3]), (1.0, [pull, 0.0, 0.0])],
        ))
        .unwrap();
    }
    w
}

/// [`tearing_cloth`] after 1200 steps on `threads` threads.
fn torn_cloth(threads: usize) -> Torn {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = tearing_cloth();
        w.step_n(1200).unwrap();
        let broken = w
            .broken_springs()
            .iter()
            .map(|b| (b.step, b.a, b.b))
            .collect();
        let strains = w.broken_springs().iter().map(|b| b.strain).collect();
        (
            broken,
            w.model().springs.len(),
            w.model().triangles.len(),
            strains,
        )
    })
}

#[test]
fn a_cloth_pulled_apart_tears_the_same_way_every_time() {
    let (broken, springs, triangles, strains) = torn_cloth(1);
    assert!(!broken.is_empty(), "the cloth should tear");
    assert!(
        triangles < 2 * 15 * 7,
        "torn triangles should go ({triangles} left)"
    );
    let structural = 15 * 8 + 16 * 7;
    let shear = 2 * 15 * 7;
    assert_eq!(springs + broken.len(), structural + shear);
    for (s, &(_, a, b)) in strains.iter().zip(&broken) {
        let is_shear = (a as i64 - b as i64).abs() == 15 || (a as i64 - b as i64).abs() == 17;
        let limit = if is_shear { 0.35 } else { 0.25 };
        assert!(
            *s > limit,
            "spring {a}-{b} broke at strain {s}, below its break strain {limit}"
        );
    }
    let again = torn_cloth(1);
    let two = torn_cloth(2);
    assert_eq!(broken, again.0, "a second run broke other springs");
    assert_eq!(broken, two.0, "two threads broke other springs");
    assert_eq!((springs, triangles), (two.1, two.2));
    eprintln!("{} springs broke, {triangles} triangles left", broken.len());
}

#[test]
fn springs_keep_their_ids_when_others_break() {
    let mut w = tearing_cloth();
    let sp = &w.model().springs;
    let ends: Vec<(u32, u32)> = sp.a.iter().copied().zip(sp.b.iter().copied()).collect();
    assert!(
        sp.id.is_empty(),
        "no spring removed yet: ids are the indices"
    );
    assert_eq!((sp.id(7), sp.index_of(7)), (7, Some(7)));
    w.step_n(1200).unwrap();
    let broken = w.broken_springs().to_vec();
    assert!(
        broken.len() > 10,
        "the cloth should tear ({} broke)",
        broken.len()
    );
    let sp = &w.model().springs;
    // Every spring left has the ends its id had when the world was made, and back.
    for s in 0..sp.len() {
        let id = sp.id(s);
        assert_eq!((sp.a[s], sp.b[s]), ends[id as usize], "spring {s}, id {id}");
        assert_eq!(sp.index_of(id), Some(s));
    }
    // A broken spring's id is the one it was made with, and is gone.
    for b in &broken {
        assert_eq!((b.a, b.b), ends[b.id as usize], "broken spring id {}", b.id);
        assert_eq!(sp.index_of(b.id), None, "id {} is still there", b.id);
    }
    // The ids left and the broken ones are every id once.
    let mut all: Vec<u32> = (0..sp.len()).map(|s| sp.id(s)).collect();
    all.extend(broken.iter().map(|b| b.id));
    all.sort_unstable();
    assert_eq!(all, (0..ends.len() as u32).collect::<Vec<_>>());
    // A snapshot keeps them.
    let ids = sp.id.clone();
    let snap = w.snapshot();
    let mut again = tearing_cloth();
    again.restore(&snap).unwrap();
    assert_eq!(again.model().springs.id, ids);
    assert_eq!(
        again
            .broken_springs()
            .iter()
            .map(|b| b.id)
            .collect::<Vec<_>>(),
        broken.iter().map(|b| b.id).collect::<Vec<_>>()
    );
}
