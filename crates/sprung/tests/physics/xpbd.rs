//! The XPBD solver (src/xpbd): inextensible ropes at 60 Hz, stiffness independent of the
//! iteration count, convergence to the spring solution as the substeps grow, heavy mass
//! ratios, tethers, energy books, and the same bits for one and two threads.

use crate::common::{assert_order, observed_orders};
use sprung::forces::Gravity;
use sprung::parallel::PARALLEL_THRESHOLD;
use sprung::real::to_f64;
use sprung::{
    ClothDesc, IntegratorKind, ModelBuilder, Particle, Real, RopeDesc, SpringParams, Vector3,
    VelocityDamping, World, XpbdSettings,
};

pub(super) const G: f64 = 9.81;

/// A rope of `segments` pinned at its start, horizontal along x, 1 m long, particles of
/// `mass`, the last one `end_mass`, neighbour springs of stiffness `k`, with gravity.
fn rope<R: Real>(segments: usize, mass: f64, end_mass: f64, k: f64, dt: f64) -> World<R> {
    let mut b = ModelBuilder::new();
    b.rope(&RopeDesc {
        name: "rope".into(),
        start: [0.0, 0.0, 0.0],
        end: [1.0, 0.0, 0.0],
        segments,
        particle_mass: mass,
        radius: 0.0,
        stretch: SpringParams::new(k, 0.0),
        bending: None,
        pin_start: true,
        pin_end: false,
    })
    .unwrap();
    let (mut model, state) = b.finalize::<R>().unwrap();
    let last = model.particle_count() - 1;
    model.mass[last] = R::lit(end_mass);
    model.inv_mass[last] = R::lit(1.0 / end_mass);
    let mut w = World::new(model, state, IntegratorKind::Xpbd, dt).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w
}

fn settings(
    substeps: u32,
    iterations: u32,
    compliance: Option<f64>,
    springs: usize,
) -> XpbdSettings {
    XpbdSettings {
        substeps,
        iterations,
        tethers: false,
        chains: false,
        compliance: compliance.map_or(Vec::new(), |a| vec![Some(a); springs]),
    }
}

/// The largest |L − ℓ|/ℓ over the springs.
fn max_strain<R: Real>(w: &World<R>) -> f64 {
    max_strain_of(w, |_| true)
}

/// The largest |L − ℓ|/ℓ over the springs of the families `keep` accepts.
pub(super) fn max_strain_of<R: Real>(
    w: &World<R>,
    keep: impl Fn(sprung::SpringFamily) -> bool,
) -> f64 {
    let sp = &w.model().springs;
    let x = w.positions();
    (0..sp.len())
        .filter(|&s| keep(sp.family[s]))
        .map(|s| {
            let l = (x[sp.a[s] as usize] - x[sp.b[s] as usize])
                .length()
                .as_f64();
            let r = sp.rest_length[s].as_f64();
            ((l - r) / r).abs()
        })
        .fold(0.0, f64::max)
}

/// A rope of 100 segments of compliance 0 hanging from a pin, its end mass 100 times a
/// particle's, released at rest at 60 Hz × 20 substeps: the largest strain over 2 s.
fn inextensible_rope<R: Real>(tethers: bool) -> f64 {
    inextensible_rope_at::<R>(20, tethers, false)
}

/// As [`inextensible_rope`], with `substeps` and chains on or off.
pub(super) fn inextensible_rope_at<R: Real>(substeps: u32, tethers: bool, chains: bool) -> f64 {
    let mut b = ModelBuilder::new();
    b.rope(&RopeDesc {
        name: "rope".into(),
        start: [0.0, 0.0, 0.0],
        end: [0.0, -1.0, 0.0],
        segments: 100,
        particle_mass: 0.01,
        radius: 0.0,
        stretch: SpringParams::new(100.0, 0.0),
        bending: None,
        pin_start: true,
        pin_end: false,
    })
    .unwrap();
    let (mut model, state) = b.finalize::<R>().unwrap();
    model.mass[100] = R::lit(1.0);
    model.inv_mass[100] = R::lit(1.0);
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 1.0 / 60.0).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    let mut s = settings(substeps, 1, Some(0.0), 100);
    s.tethers = tethers;
    s.chains = chains;
    w.set_xpbd(s).unwrap();
    let pin = w.positions()[0];
    let mut worst = 0.0f64;
    for _ in 0..120 {
        w.step().unwrap();
        worst = worst.max(max_strain(&w));
    }
    assert_eq!(w.positions()[0], pin, "the pin moved");
    worst
}

#[test]
fn rope_of_compliance_zero_keeps_its_length_at_60_hz_f64() {
    let with = inextensible_rope::<f64>(true);
    assert!(with < 1e-3, "a segment strained {with}");
    // Without tethers one projection per substep cannot carry the end mass's weight up 100
    // links: the rope stretches.
    let without = inextensible_rope::<f64>(false);
    assert!(
        without > 10.0 * with.max(1e-5),
        "strain {without} without tethers, {with} with"
    );
}

#[test]
fn rope_of_compliance_zero_keeps_its_length_at_60_hz_f32() {
    let with = inextensible_rope::<f32>(true);
    assert!(with < 1e-3, "a segment strained {with}");
}

/// The stretch (ΣL − ℓ_total)/ℓ_total of a hanging rope of compliance `alpha` after it
/// settled (velocity damping on).
fn hanging_stretch(iterations: u32, alpha: f64) -> f64 {
    hanging_stretch_with(iterations, alpha, false)
}

/// As [`hanging_stretch`], with chains on or off.
pub(super) fn hanging_stretch_with(iterations: u32, alpha: f64, chains: bool) -> f64 {
    let segments = 10;
    let mut b = ModelBuilder::new();
    b.rope(&RopeDesc {
        name: "rope".into(),
        start: [0.0, 0.0, 0.0],
        end: [0.0, -1.0, 0.0],
        segments,
        particle_mass: 0.1,
        radius: 0.0,
        stretch: SpringParams::new(1.0, 0.0),
        bending: None,
        pin_start: true,
        pin_end: false,
    })
    .unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 1.0 / 60.0).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.set_damping(VelocityDamping::Exact(0.9)).unwrap();
    let mut s = settings(10, iterations, Some(alpha), segments);
    s.chains = chains;
    w.set_xpbd(s).unwrap();
    if chains {
        assert_eq!(
            w.xpbd_chain_constraints(),
            segments,
            "the rope is one chain"
        );
    }
    w.step_n(600).unwrap();
    let x = w.positions();
    let total: f64 = (0..segments).map(|s| (x[s + 1] - x[s]).length()).sum();
    total - 1.0
}

#[test]
fn stiffness_does_not_depend_on_the_iteration_count() {
    let alpha = 1e-3;
    let five = hanging_stretch(5, alpha);
    let fifty = hanging_stretch(50, alpha);
    // Closed form: segment j from the bottom carries j particles: ΔL = α·m·g·N(N+1)/2.
    let exact = alpha * 0.1 * G * 55.0;
    assert!(
        ((five - fifty) / fifty).abs() < 0.05,
        "stretch {five} at 5 iterations, {fifty} at 50"
    );
    assert!(
        ((fifty - exact) / exact).abs() < 0.05,
        "stretch {fifty} at 50 iterations, closed form {exact}"
    );
}

/// Phase-space error at t = 1 s of a bob on a spring (rest 1 m, k = 1/α, no gravity)
/// released 0.2 m stretched, against x(t) = 1 + 0.2·cos(ωt), solved with `substeps`.
fn spring_error(substeps: u32) -> f64 {
    let (m, k): (f64, f64) = (1.0, 40.0);
    let omega: f64 = (k / m).sqrt();
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
    let bob = b.add_particle(Particle::at([1.2, 0.0, 0.0], m));
    b.add_spring(a, bob, SpringParams::new(k, 0.0), Some(1.0));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 0.05).unwrap();
    w.set_xpbd(settings(substeps, 1, Some(1.0 / k), 1)).unwrap();
    w.step_n(20).unwrap();
    let t = w.time();
    let x = w.positions()[1].x;
    let v = w.velocities()[1].x;
    let (xe, ve) = (
        1.0 + 0.2 * (omega * t).cos(),
        -0.2 * omega * (omega * t).sin(),
    );
    ((x - xe).powi(2) + ((v - ve) / omega).powi(2)).sqrt()
}

#[test]
fn compliance_converges_to_the_spring_at_first_order_in_the_substep() {
    let errors: Vec<f64> = [8, 16, 32, 64].map(spring_error).to_vec();
    assert!(
        errors.windows(2).all(|e| e[1] < e[0]),
        "errors do not decrease: {errors:?} ({:?})",
        observed_orders(&errors)
    );
    assert_order("xpbd substeps", &errors, 1.0, 0.15);
}

#[test]
fn a_thousand_to_one_mass_ratio_rope_does_not_blow_up() {
    let mut w = rope::<f32>(20, 0.001, 1.0, 100.0, 1.0 / 60.0);
    let n = w.model().springs.len();
    w.set_xpbd(settings(20, 1, Some(0.0), n)).unwrap();
    for _ in 0..180 {
        w.step().unwrap();
    }
    let strain = max_strain(&w);
    let end = to_f64::<f32>(w.positions()[20]);
    let r = (end[0] * end[0] + end[1] * end[1]).sqrt();
    assert!(strain < 0.05, "a segment strained {strain}");
    // The heavy end swung down and stayed within the rope's length of the pin.
    assert!(end[1] < -0.5 && r < 1.0 + 0.05, "end at {end:?}");
}

/// A cloth of `side`² in the x–z plane, 1 cm apart, 0.1 kg each, pinned at two corners, all
/// three families, with gravity.
fn cloth<R: Real>(side: usize, s: XpbdSettings) -> World<R> {
    let damped = SpringParams::new(1e4, 1.0);
    cloth_of(
        side,
        s,
        [damped, damped, SpringParams::new(100.0, 0.1)],
        vec![(0, side - 1), (side - 1, side - 1)],
    )
}

/// As [`cloth`], with these structural, shear and bending springs and pins.
pub(super) fn cloth_of<R: Real>(
    side: usize,
    s: XpbdSettings,
    [structural, shear, bending]: [SpringParams; 3],
    pins: Vec<(usize, usize)>,
) -> World<R> {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: side,
        height: side,
        spacing: 0.01,
        particle_mass: 0.1,
        radius: 0.0,
        structural,
        shear: Some(shear),
        bending: Some(bending),
        pins,
    })
    .unwrap();
    let (model, state) = b.finalize::<R>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 1.0 / 60.0).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w.set_xpbd(s).unwrap();
    w
}

pub(super) fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn cloth_bits<R: Real>() -> (Vec<u64>, u64) {
    let s = XpbdSettings {
        substeps: 4,
        iterations: 2,
        tethers: true,
        chains: false,
        compliance: Vec::new(),
    };
    let mut w = cloth::<R>(130, s);
    assert!(w.model().particle_count() > PARALLEL_THRESHOLD);
    w.set_damping(VelocityDamping::Exact(0.2)).unwrap();
    w.step_n(4).unwrap();
    let e = w.energy();
    assert!(e.dissipated > 0.0);
    let bits = w
        .positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(|c| c.as_f64().to_bits())
        .collect();
    (bits, e.dissipated.to_bits())
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let one = in_pool(1, cloth_bits::<f64>);
    let two = in_pool(2, cloth_bits::<f64>);
    assert!(one == two, "f64: 1 and 2 threads differ");
    let one = in_pool(1, cloth_bits::<f32>);
    let two = in_pool(2, cloth_bits::<f32>);
    assert!(one == two, "f32: 1 and 2 threads differ");
}

#[test]
fn tethers_cap_the_distance_to_the_pins() {
    let side = 24;
    let rigid = |tethers| XpbdSettings {
        substeps: 2,
        iterations: 1,
        tethers,
        chains: false,
        compliance: vec![Some(0.0); 0],
    };
    let mut strains = Vec::new();
    for tethers in [false, true] {
        let mut w = cloth::<f64>(side, rigid(tethers));
        let n = w.model().springs.len();
        let mut s = rigid(tethers);
        s.compliance = vec![Some(0.0); n];
        w.set_xpbd(s).unwrap();
        w.step_n(120).unwrap();
        // The free corner far from both pins: (0, 0), 23 + 23·… along the springs; with
        // tethers no farther from its pin (0, 23) than the rest distance 0.23 m.
        let d = (w.positions()[0] - w.positions()[side * (side - 1)]).length();
        if tethers {
            assert!(d <= 0.23 * (1.0 + 1e-9), "corner at {d} m from its pin");
        }
        strains.push(d / 0.23 - 1.0);
    }
    assert!(
        strains[0] > 0.01 && strains[1] < strains[0] / 10.0,
        "corner stretch without and with tethers: {strains:?}"
    );
}

/// (dissipated, (total + dissipated − E₀)/(m·g·L)) after 2 s of a rope swinging from horizontal
/// (k = 1000 N/m as compliance 1/k, no damping).
fn rope_books(substeps: u32) -> (f64, f64) {
    rope_books_with(substeps, false)
}

/// As [`rope_books`], with chains on or off.
pub(super) fn rope_books_with(substeps: u32, chains: bool) -> (f64, f64) {
    let mut w = rope::<f64>(10, 0.1, 0.1, 1000.0, 1.0 / 60.0);
    let mut s = settings(substeps, 1, None, 10);
    s.chains = chains;
    w.set_xpbd(s).unwrap();
    let e0 = w.energy().total;
    w.step_n(120).unwrap();
    let e = w.energy();
    // The scale: the rope's weight (1.1 kg) falling its length (1 m).
    let scale = 1.1 * G;
    (e.dissipated, (e.total + e.dissipated - e0) / scale)
}

#[test]
fn energy_books_hold_and_the_loss_shrinks_with_the_substep() {
    let (d4, b4) = rope_books(4);
    let (d16, b16) = rope_books(16);
    let (d64, b64) = rope_books(64);
    assert!(d64 > 0.0, "dissipated {d64}");
    for b in [b4, b16, b64] {
        assert!(b.abs() < 1e-9, "balance {b}");
    }
    assert!(
        d64 < d16 && d16 < d4,
        "dissipated {d4}, {d16}, {d64} at 4, 16, 64 substeps"
    );
}

#[test]
fn the_spring_potential_under_xpbd_is_half_c_squared_over_alpha() {
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
    let bob = b.add_particle(Particle::at([1.5, 0.0, 0.0], 1.0));
    b.add_spring(a, bob, SpringParams::new(10.0, 0.0), Some(1.0));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 0.01).unwrap();
    let spring = |w: &mut World<f64>| w.energy().potential[0].1;
    // α = 1/k: the same as the spring's ½·k·C².
    assert!((spring(&mut w) - 0.5 * 10.0 * 0.25).abs() < 1e-12);
    w.set_xpbd(settings(1, 1, Some(0.5), 1)).unwrap();
    assert!((spring(&mut w) - 0.5 * 0.25 / 0.5).abs() < 1e-12);
    w.set_xpbd(settings(1, 1, Some(0.0), 1)).unwrap();
    assert_eq!(spring(&mut w), 0.0);
}

#[test]
fn bad_settings_name_what_is_wrong() {
    let mut w = rope::<f64>(4, 0.1, 0.1, 100.0, 0.01);
    let err = |w: &mut World<f64>, s| w.set_xpbd(s).unwrap_err().to_string();
    assert_eq!(
        err(&mut w, settings(0, 1, None, 4)),
        "xpbd substeps: must be at least 1, got 0"
    );
    assert_eq!(
        err(&mut w, settings(1, 0, None, 4)),
        "xpbd iterations: must be at least 1, got 0"
    );
    assert_eq!(
        err(&mut w, settings(1, 1, Some(0.0), 3)),
        "xpbd compliance: expected one entry per spring (4) or none, got 3"
    );
    assert_eq!(
        err(&mut w, settings(1, 1, Some(-1.0), 4)),
        "xpbd compliance of spring 0: must be finite and >= 0 (m/N), got -1"
    );
    assert_eq!(w.integrator(), IntegratorKind::Xpbd);
    assert_eq!(
        IntegratorKind::from_name("xpbd").unwrap(),
        IntegratorKind::Xpbd
    );
}

/// An inextensible 48 × 48 cloth with no pin and no gravity, spun about its normal at
/// 5 rad/s (its corners at 1.7 m/s), at 60 Hz × 4 substeps × 1 iteration: the largest
/// structural strain over half a second. With no pin there are no tethers: only the
/// long-range limits along the rows and columns act.
fn spun_cloth(tethers: bool) -> f64 {
    let side = 48;
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: side,
        height: side,
        spacing: 0.01,
        particle_mass: 0.1,
        radius: 0.0,
        structural: SpringParams::new(1e4, 0.0),
        shear: Some(SpringParams::new(1e4, 0.0)),
        bending: None,
        pins: vec![],
    })
    .unwrap();
    let (model, state) = b.finalize::<f64>().unwrap();
    let springs = model.springs.len();
    let mut w = World::new(model, state, IntegratorKind::Xpbd, 1.0 / 60.0).unwrap();
    let centre = 0.01 * (side - 1) as f64 / 2.0;
    let v: Vec<_> = w
        .positions()
        .iter()
        .map(|p| {
            let (x, z) = (p.x - centre, p.z - centre);
            // ω = 5 rad/s about +y: v = ω × r.
            sprung::Vec3::<f64>::new(5.0 * z, 0.0, -5.0 * x)
        })
        .collect();
    w.set_velocities(&v).unwrap();
    let mut s = settings(4, 1, Some(0.0), springs);
    s.tethers = tethers;
    w.set_xpbd(s).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..30 {
        w.step().unwrap();
        worst = worst.max(max_strain_of(&w, |f| f == sprung::SpringFamily::Structural));
    }
    worst
}

#[test]
fn long_range_limits_keep_a_spinning_cloth_from_stretching() {
    let with = spun_cloth(true);
    let without = spun_cloth(false);
    // Measured: 5.0 % with the limits, 39 % without (one projection per substep carries a
    // correction about one spring along a row; the limits carry it across the row).
    assert!(
        with < 0.08 && without > 4.0 * with,
        "largest strain {with} with the limits, {without} without"
    );
}
