//! A model whose public fields were changed into something the step cannot run (a spring
//! end past the particle count, arrays of the wrong length, a NaN parameter) is refused with
//! an error naming what is wrong, by `Model::from_parts` and again by `World::new`, before
//! any spring sum reads a particle.

use sprung::{
    ClothDesc, Error, IntegratorKind, Model, ModelBuilder, SpringFamily, SpringParams, Springs,
    State, World,
};

/// A cloth over two chunks of the spring sum (9797 particles, chunks of 8192).
fn cloth() -> (Model<f32>, State<f32>) {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 101,
        height: 97,
        spacing: 0.01,
        particle_mass: 0.001,
        radius: 0.0,
        structural: SpringParams::new(50.0, 0.01),
        shear: Some(SpringParams::new(20.0, 0.005)),
        bending: Some(SpringParams::new(5.0, 0.0)),
        pins: vec![],
    })
    .expect("valid cloth");
    b.finalize::<f32>().expect("valid model")
}

#[test]
fn a_crossing_spring_end_past_the_particles_is_an_error_from_world_new() {
    let (mut model, state) = cloth();
    let n = model.particle_count();
    assert_eq!(n, 9797);
    let sp = &model.springs;
    // Sixteen consecutive springs across the chunk boundary with consecutive ends: the
    // run the wide kernels load whole registers of.
    let s = (0..sp.len() - 16)
        .find(|&s| {
            (sp.a[s] as usize) < 8192
                && sp.b[s] as usize >= 8192
                && (1..16)
                    .all(|q| sp.a[s + q] == sp.a[s] + q as u32 && sp.b[s + q] == sp.b[s] + q as u32)
        })
        .expect("a run of crossing springs");
    // Its b end moved past the last particle, but still inside the second chunk's range.
    let bad = n as u32 + 100;
    model.springs.b[s] = bad;
    let err = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3)
        .map(drop)
        .expect_err("refused");
    assert_eq!(
        err,
        Error::OutOfRange {
            what: format!("spring {s} end"),
            index: bad as usize,
            count: n,
        }
    );
    assert_eq!(
        err.to_string(),
        format!("spring {s} end: index {bad} is out of range (there are {n})")
    );
}

#[test]
fn an_internal_spring_end_past_the_particles_is_an_error_from_world_new() {
    let (mut model, state) = cloth();
    let n = model.particle_count();
    // The last spring lies in the second chunk; its end n + 3 is inside that chunk's index
    // range (below 2 · 8192), so the plan would have taken it as a local end.
    let s = model.springs.len() - 1;
    model.springs.a[s] = n as u32 + 3;
    let err = World::new(model, state, IntegratorKind::Leapfrog, 1e-3)
        .map(drop)
        .expect_err("refused");
    assert!(matches!(err, Error::OutOfRange { index, count, .. } if index == n + 3 && count == n));
}

#[test]
fn other_changes_world_new_refuses() {
    type Change = fn(&mut Model<f32>);
    let cases: [(Change, &str); 6] = [
        (
            |m| m.springs.stiffness[7] = f32::NAN,
            "spring 7 stiffness: must be a finite number >= 0, got NaN",
        ),
        (
            |m| m.springs.damping[3] = -1.0,
            "spring 3 damping: must be a finite number >= 0, got -1",
        ),
        (
            |m| m.springs.a[5] = m.springs.b[5],
            "spring 5: joins particle",
        ),
        (
            |m| {
                m.springs.rest_length.pop();
            },
            "springs.rest_length has",
        ),
        (
            |m| {
                m.inv_mass.pop();
            },
            "inv_mass has 9796 entries but there are 9797 particles",
        ),
        (
            |m| m.inv_mass[2] = f32::INFINITY,
            "particle 2 inv_mass: must be a finite number >= 0 (0: pinned), got inf",
        ),
    ];
    for (change, want) in cases {
        let (mut model, state) = cloth();
        change(&mut model);
        let err = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3)
            .map(drop)
            .expect_err("refused");
        assert!(
            err.to_string().contains(want),
            "{err} does not say {want:?}"
        );
    }
}

#[test]
fn spring_ids_must_be_one_per_spring_and_increase() {
    let mut sp = springs(vec![0, 1], vec![1, 2]);
    sp.id = vec![4];
    assert_eq!(
        parts(sp.clone()).unwrap_err().to_string(),
        "model: springs.id has 1 entries but there are 2 springs (one entry each)"
    );
    sp.id = vec![4, 4];
    assert_eq!(
        parts(sp.clone()).unwrap_err().to_string(),
        "spring 1 id: ids must increase with the index, got 4 after 4"
    );
    sp.id = vec![3, 9];
    let m = parts(sp).unwrap();
    assert_eq!(
        (
            m.springs.id(1),
            m.springs.index_of(9),
            m.springs.index_of(4)
        ),
        (9, Some(1), None)
    );
}

fn springs(a: Vec<u32>, b: Vec<u32>) -> Springs<f64> {
    let m = a.len();
    Springs {
        a,
        b,
        rest_length: vec![1.0; m],
        stiffness: vec![10.0; m],
        damping: vec![0.0; m],
        family: vec![SpringFamily::Custom; m],
        limits: Vec::new(),
        rest_length0: Vec::new(),
        id: Vec::new(),
    }
}

fn parts(sp: Springs<f64>) -> sprung::Result<Model<f64>> {
    Model::from_parts(
        vec![1.0; 3],
        vec![1.0; 3],
        vec![0.0; 3],
        vec![0.0; 3],
        sp,
        vec![[0, 1, 2]],
        Vec::new(),
    )
}

#[test]
fn from_parts_refuses_a_spring_end_past_the_particles() {
    let err = parts(springs(vec![0, 1], vec![1, 3])).expect_err("refused");
    assert_eq!(
        err.to_string(),
        "spring 1 end: index 3 is out of range (there are 3)"
    );
    // Ends as u32 indices far past the particles, on either side.
    let err = parts(springs(vec![u32::MAX], vec![0])).expect_err("refused");
    assert!(matches!(err, Error::OutOfRange { index, count: 3, .. } if index == u32::MAX as usize));
    let err = parts(springs(vec![0, 1], vec![1])).expect_err("refused");
    assert!(
        err.to_string()
            .contains("springs.b has 1 entries but there are 2 springs"),
        "{err}"
    );
}

#[test]
fn from_parts_accepts_a_valid_model_and_it_steps() {
    let model = parts(springs(vec![0, 1], vec![1, 2])).expect("valid");
    assert_eq!(model.spring_plan().chunks(), 1);
    let x = vec![
        sprung::vec3::<f64>(0.0, 0.0, 0.0),
        sprung::vec3::<f64>(1.5, 0.0, 0.0),
        sprung::vec3::<f64>(3.0, 0.0, 0.0),
    ];
    let state = State::new(x, vec![sprung::vec3::<f64>(0.0, 0.0, 0.0); 3]);
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3).expect("valid");
    w.step().expect("stable");
    // Both springs stretched by 0.5: the ends are pulled in by k·0.5 = 5 N, the middle not.
    let v = w.velocities();
    assert!(
        (v[0].x - 5.0 * 1e-3).abs() < 1e-12 && v[1].x == 0.0,
        "{v:?}"
    );
}

#[test]
fn from_parts_refuses_bad_triangles_and_masses() {
    let mut sp = springs(vec![0], vec![1]);
    sp.rest_length[0] = f64::INFINITY;
    let err = parts(sp).expect_err("refused");
    assert_eq!(
        err.to_string(),
        "spring 0 rest_length: must be a finite number >= 0, got inf"
    );
    let err = Model::from_parts(
        vec![1.0, 0.0, 1.0],
        vec![1.0; 3],
        vec![0.0; 3],
        vec![0.0; 3],
        springs(vec![], vec![]),
        Vec::new(),
        Vec::new(),
    )
    .expect_err("refused");
    assert_eq!(
        err.to_string(),
        "particle 1 mass: must be a positive finite number, got 0"
    );
    let err = Model::<f64>::from_parts(
        vec![1.0; 3],
        vec![1.0; 3],
        vec![0.0; 3],
        vec![0.0; 3],
        springs(vec![], vec![]),
        vec![[0, 1, 9]],
        Vec::new(),
    )
    .expect_err("refused");
    assert_eq!(
        err.to_string(),
        "triangle 0 corner: index 9 is out of range (there are 3)"
    );
}
