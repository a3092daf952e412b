//! Snapshots (world/snapshot.rs): restoring then stepping gives the bits of never having
//! stopped, for every integrator, at 1 and 2 threads, in a world where everything a step
//! keeps is in use (cached accelerations, springs breaking and creeping, queued and
//! scheduled discontinuities, an explosion in flight, contacts, an attachment that lets go,
//! a rigid cluster); a bad snapshot is refused with a message naming what, and leaves the
//! world as it was.

use sprung::collide::Collider;
use sprung::forces::{ControlForce, Drag, Gravity};
use sprung::{
    Attachment, ClothDesc, Discontinuity, Explosion, IntegratorKind, Material, ModelBuilder, Real,
    ScheduledEvent, Shape, Snapshot, SpringLimits, SpringParams, VelocityDamping, World,
};

const DT: f64 = 1.0 / 600.0;

/// An 8 × 8 cloth (every family; structural springs creep and break) pinned at two corners,
/// under gravity and drag, falling on a plane with friction; particle 63 lets go of its
/// attachment at t = 0.06 s, an explosion at t = 0.04 s passes with a wide shell, an impulse
/// is scheduled at t = 0.07 s, particles 0, 1, 8 form a rigid cluster.
pub fn rich<R: Real>(kind: IntegratorKind) -> World<R> {
    let mut b = ModelBuilder::new();
    let cloth = b
        .cloth(&ClothDesc {
            name: "cloth".into(),
            origin: [0.0, 0.0, 0.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: 8,
            height: 8,
            spacing: 0.02,
            particle_mass: 0.01,
            radius: 0.005,
            structural: SpringParams::new(20.0, 0.01),
            shear: Some(SpringParams::new(5.0, 0.005)),
            bending: Some(SpringParams::new(1.0, 0.0)),
            pins: vec![(0, 7), (7, 7)],
        })
        .expect("valid cloth");
    b.set_spring_limits(
        cloth.springs,
        Some(sprung::SpringFamily::Structural),
        SpringLimits {
            yield_strain: 0.002,
            creep_rate: 20.0,
            max_plastic_strain: 0.5,
            break_strain: 0.02,
        },
    )
    .expect("valid limits");
    let (model, state) = b.finalize::<R>().expect("valid model");
    let mut w = World::new(model, state, kind, DT).expect("valid world");
    w.add_force(Box::new(Gravity::earth()));
    w.add_force(Box::new(Drag::new(0.001, 0.0)));
    w.set_damping(VelocityDamping::Exact(0.1)).unwrap();
    w.add_collider(
        Collider::new(
            "floor",
            Shape::Plane {
                point: [0.0, -0.03, 0.0],
                normal: [0.0, 1.0, 0.0],
            },
        )
        .with_material(Material::new(0.3, 0.4)),
    )
    .unwrap();
    w.attach(Attachment::point(63, [0.14, 0.01, 0.14]).released_at(0.06))
        .unwrap();
    w.add_explosion(Explosion {
        shell_width: 0.1,
        ..Explosion::new([0.07, -0.1, 0.07], 0.04, 2.0, 1e-5)
    })
    .unwrap();
    w.schedule(ScheduledEvent {
        time: 0.07,
        particles: vec![20, 21, 22],
        what: Discontinuity::Impulse([0.0, 0.002, 0.001]),
    })
    .unwrap();
    w.add_rigid_cluster(&[0, 1, 8], 0.5).unwrap();
    if kind == IntegratorKind::Xpbd {
        // With the long-range constraints, which a restored world rebuilds from its model.
        w.set_xpbd(sprung::XpbdSettings {
            tethers: true,
            ..Default::default()
        })
        .unwrap();
    }
    w
}

/// Steps a rich world 30 steps, queues an impulse, snapshots, steps 60 more; then steps a
/// second world (moved elsewhere first) from the snapshot, and rewinds the first to it.
/// Returns the final snapshot's bytes after checking all three agree.
fn replay<R: Real>(kind: IntegratorKind) -> Vec<u8> {
    let mut a = rich::<R>(kind);
    a.step_n(30).unwrap();
    a.queue_impulse(40, [0.001, 0.0, 0.0]).unwrap();
    let snap = a.snapshot();
    a.step_n(60).unwrap();
    let end = a.snapshot();
    let energy = a.energy();
    // Something was going on: springs broke, contacts and the schedule acted.
    assert!(!a.broken_springs().is_empty(), "{kind}: no spring broke");
    assert!(a.contact_dissipated() > 0.0, "{kind}: no contact");
    assert_eq!(a.control().next_event, 1, "{kind}: event not applied");

    let mut b = rich::<R>(kind);
    b.step_n(7).unwrap();
    b.restore(&snap).unwrap();
    assert!(
        b.snapshot() == snap,
        "{kind}: restore then snapshot differs"
    );
    b.step_n(60).unwrap();
    assert!(
        b.snapshot() == end,
        "{kind}: a world restored from the snapshot steps differently"
    );
    assert_eq!(b.energy(), energy, "{kind}: energy report differs");

    a.restore(&snap).unwrap();
    a.step_n(60).unwrap();
    assert!(
        a.snapshot() == end,
        "{kind}: rewinding and replaying differs"
    );
    end.into_bytes()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn restore_then_step_is_bit_identical_for_every_integrator_at_1_and_2_threads() {
    for kind in IntegratorKind::ALL {
        let one = in_pool(1, || replay::<f64>(kind));
        let two = in_pool(2, || replay::<f64>(kind));
        assert!(one == two, "{kind}: 1 and 2 threads differ");
    }
}

#[test]
fn restore_then_step_is_bit_identical_in_f32() {
    for kind in [IntegratorKind::SymplecticEuler, IntegratorKind::Verlet] {
        replay::<f32>(kind);
    }
}

#[test]
fn restore_switches_to_the_snapshots_integrator_and_dt() {
    let mut a = rich::<f64>(IntegratorKind::Xpbd);
    a.set_dt(DT / 2.0).unwrap();
    a.step_n(10).unwrap();
    let snap = a.snapshot();
    let mut b = rich::<f64>(IntegratorKind::Leapfrog);
    b.restore(&snap).unwrap();
    assert_eq!(b.integrator(), IntegratorKind::Xpbd);
    assert_eq!(b.dt(), DT / 2.0);
    a.step_n(5).unwrap();
    b.step_n(5).unwrap();
    assert!(a.snapshot() == b.snapshot());
}

fn refused(w: &mut World<f64>, s: &Snapshot) -> String {
    let before = w.snapshot();
    let e = w.restore(s).expect_err("a bad snapshot is refused");
    assert!(
        w.snapshot() == before,
        "a refused restore changed the world"
    );
    e.to_string()
}

#[test]
fn a_truncated_snapshot_is_refused_at_every_length_and_changes_nothing() {
    let mut a = rich::<f64>(IntegratorKind::Leapfrog);
    a.step_n(5).unwrap();
    let bytes = a.snapshot().into_bytes();
    let mut w = rich::<f64>(IntegratorKind::Leapfrog);
    for len in (0..bytes.len()).step_by(13).chain([bytes.len() - 1]) {
        let msg = refused(&mut w, &Snapshot::from_bytes(bytes[..len].to_vec()));
        assert!(msg.starts_with("snapshot "), "{len}: {msg}");
    }
    let mut long = bytes.clone();
    long.push(0);
    assert_eq!(
        refused(&mut w, &Snapshot::from_bytes(long)),
        format!(
            "snapshot end: 1 bytes follow the end of the data (at byte {})",
            bytes.len()
        )
    );
    assert_eq!(
        refused(&mut w, &Snapshot::from_bytes(Vec::new())),
        "snapshot layout: the data ends early: 4 bytes needed at byte 0, 0 left (truncated or not a snapshot)"
    );
}

#[test]
fn a_snapshot_of_another_world_is_refused_with_what_differs() {
    let mut w = rich::<f64>(IntegratorKind::Leapfrog);
    // Another layout.
    let mut bytes = w.snapshot().into_bytes();
    bytes[0] = 9;
    assert_eq!(
        refused(&mut w, &Snapshot::from_bytes(bytes)),
        "snapshot layout: is 9; this sprung reads layout 3"
    );
    // Another precision.
    let s32 = rich::<f32>(IntegratorKind::Leapfrog).snapshot();
    assert_eq!(
        refused(&mut w, &s32),
        "snapshot precision: is of 4-byte reals; this world is f64 (build it in the snapshot's precision)"
    );
    // Other particles.
    let small = {
        let mut b = ModelBuilder::new();
        b.add_particle(sprung::Particle::at([0.0; 3], 1.0));
        let (m, s) = b.finalize::<f64>().unwrap();
        World::new(m, s, IntegratorKind::Leapfrog, DT).unwrap()
    };
    assert_eq!(
        refused(&mut w, &small.snapshot()),
        "snapshot particles: has 1 particles but this world has 64"
    );
    // Other forces.
    let mut other = rich::<f64>(IntegratorKind::Leapfrog);
    other.add_force(Box::new(Drag::new(0.5, 0.0)));
    assert_eq!(
        refused(&mut w, &other.snapshot()),
        "snapshot forces: are [spring, gravity, drag, drag] but this world's are [spring, gravity, drag]"
    );
    // Other control forces.
    let mut other = rich::<f64>(IntegratorKind::Leapfrog);
    other
        .add_control_force(ControlForce::constant(vec![3], [0.0, 1.0, 0.0]))
        .unwrap();
    assert_eq!(
        refused(&mut w, &other.snapshot()),
        "snapshot control forces: has 1 entries but this world has 0"
    );
}

#[test]
fn corrupted_snapshots_never_panic() {
    // Flipping any byte gives an error or a world that still steps or errors: never a panic.
    let mut a = rich::<f64>(IntegratorKind::Leapfrog);
    a.step_n(3).unwrap();
    let bytes = a.snapshot().into_bytes();
    let mut w = rich::<f64>(IntegratorKind::Leapfrog);
    let mut refusals = 0;
    for i in (0..bytes.len()).step_by(11) {
        let mut b = bytes.clone();
        b[i] ^= 0xA5;
        match w.restore(&Snapshot::from_bytes(b)) {
            Err(_) => refusals += 1,
            Ok(()) => {
                let _ = w.step();
            }
        }
    }
    assert!(refusals > 0);
}
