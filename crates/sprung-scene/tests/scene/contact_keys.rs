//! The scene keys of deformable bodies and contact: [[colliders]], [collisions],
//! [[soft_bodies]], [[hair]], [[attachments]] and the plasticity and breaking keys of spring
//! families. Every new scene loads, builds in f32 and f64, and steps; bad values give a
//! message with file:line:column, the key, what was expected and what is allowed.

use std::path::PathBuf;

use crate::common::{base, err, has, line_of, parse};
use sprung_scene::Scene;

const NEW_SCENES: [&str; 9] = [
    "bouncing_ball",
    "cloth_on_sphere",
    "jelly",
    "pressure_ball",
    "plastic_bar",
    "tearing_cloth",
    "hair",
    "pile",
    "soft_brick",
];

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.toml"))
}

#[test]
fn every_new_scene_loads_builds_and_steps() {
    for name in NEW_SCENES {
        let path = scene_path(name);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("# "),
            "{name}.toml should start with a comment saying what it shows"
        );
        let s = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut w32 = s.build::<f32>().unwrap();
        let mut w64 = s.build::<f64>().unwrap();
        w32.step_n(20).unwrap();
        w64.step_n(20).unwrap();
        assert_eq!(w64.model().particle_count(), s.particle_count(), "{name}");
        assert_eq!(w64.model().springs.len(), s.spring_count(), "{name}");
        let summary = s.summary();
        assert!(summary.contains(&format!("scene '{name}'")), "{summary}");
    }
}

/// `base()` plus `extra` at the end.
fn plus(extra: &str) -> String {
    format!("{}\n{extra}", base())
}

#[test]
fn colliders_are_checked() {
    let ok = plus(
        "[[colliders]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nrestitution = 0.5\nfriction = { static = 0.4, dynamic = 0.3 }\nkeyframes = [[0, 0, 0, 0], [1, 1, 0, 0]]\n",
    );
    let s = parse(&ok).unwrap();
    assert_eq!(s.contact.colliders.len(), 1);
    assert!(
        s.summary()
            .contains("sphere 'collider0' (e = 0.5, μ = 0.4/0.3, moving)")
    );
    s.build::<f64>().unwrap();

    let text = plus("[[colliders]]\ntype = \"cone\"\n");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.line, Some(line_of(&text, "type = \"cone\"")));
    has(
        &e.to_string(),
        &[
            "bad.toml:",
            "colliders[0].type: unknown collider type 'cone'; expected one of: plane, sphere, box, capsule",
        ],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n",
        )),
        &["colliders[0].radius: missing key 'radius' in colliders[0]"],
    );
    has(
        &err(&plus("[[colliders]]\ntype = \"plane\"\nradius = 1\n")),
        &[
            "colliders[0].radius: unknown key 'radius' in colliders[0]; allowed keys: type, name, restitution, friction, keyframes, point, normal",
        ],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"plane\"\nrestitution = 1.5\n",
        )),
        &["colliders[0].restitution: must be in [0, 1]", "found 1.5"],
    );
    has(
        &err(&plus("[[colliders]]\ntype = \"plane\"\nfriction = -1\n")),
        &["colliders[0].friction: must be a number >= 0, found -1"],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"plane\"\nnormal = [0, 0, 0]\n",
        )),
        &["colliders[0].normal: must be a non-zero direction"],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"box\"\ncenter = [0, 0, 0]\nhalf_extents = [1, 0, 1]\n",
        )),
        &["colliders[0].half_extents: each half extent must be > 0"],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"plane\"\nkeyframes = [[1, 0, 0, 0], [0, 1, 0, 0]]\n",
        )),
        &["colliders[0].keyframes[1]: keyframe times must increase strictly; 0 follows 1"],
    );
    has(
        &err(&plus(
            "[[colliders]]\ntype = \"plane\"\nname = \"a\"\n[[colliders]]\ntype = \"plane\"\nname = \"a\"\n",
        )),
        &["a collider called 'a' already exists"],
    );
}

#[test]
fn collisions_and_attachments_are_checked() {
    let s = parse(&plus(
        "[collisions]\nparticles = true\nthickness = 0.02\nfriction = 0.2\niterations = 3\n",
    ))
    .unwrap();
    let c = s.contact.collisions.unwrap();
    assert_eq!((c.thickness, c.iterations), (0.02, 3));
    has(
        &err(&plus("[collisions]\nparticles = \"yes\"\n")),
        &["collisions.particles: expected a boolean (true or false), found a string"],
    );
    has(
        &err(&plus("[collisions]\nparticles = true\niterations = 0\n")),
        &["collisions.iterations: must be an integer >= 1, found 0"],
    );
    has(
        &err(&plus("[collisions]\nthicknes = 1\n")),
        &[
            "unknown key 'thicknes' in collisions",
            "did you mean 'thickness'?",
        ],
    );

    let s = parse(&plus(
        "[[attachments]]\ntype = \"point\"\nbody = \"rope\"\nindices = [0]\nrelease = 0.05\n",
    ))
    .unwrap();
    assert_eq!(s.contact.attachments[0].release, Some(0.05));
    let mut w = s.build::<f64>().unwrap();
    w.step_n(100).unwrap();
    assert!(
        s.summary()
            .contains("pinned at a point, released at t = 0.05 s")
    );
    parse(&plus(
        "[[attachments]]\ntype = \"particle\"\nparticles = [1]\nto = 3\n",
    ))
    .unwrap()
    .build::<f32>()
    .unwrap();
    parse(&plus("[[attachments]]\ntype = \"path\"\nbody = \"flag\"\nindices = [[0, 0]]\nkeyframes = [[0, 0, 0, 0], [1, 0, 1, 0]]\n")).unwrap().build::<f64>().unwrap();
    has(
        &err(&plus("[[attachments]]\ntype = \"glue\"\nparticles = [1]\n")),
        &[
            "attachments[0].type: unknown attachment type 'glue'; expected one of: point, particle, path",
        ],
    );
    has(
        &err(&plus(
            "[[attachments]]\ntype = \"particle\"\nparticles = [1]\nto = 99\n",
        )),
        &["attachments[0].to: particle 99 does not exist"],
    );
    has(
        &err(&plus(
            "[[attachments]]\ntype = \"particle\"\nparticles = [1]\nto = 1\n",
        )),
        &["particle 1 cannot be attached to itself"],
    );
    has(
        &err(&plus(
            "[[attachments]]\ntype = \"point\"\nparticles = [0, 1]\npoint = [0, 0, 0]\n",
        )),
        &["attachments[0].point: one point cannot hold several particles"],
    );
    has(
        &err(&plus(
            "[[attachments]]\ntype = \"path\"\nparticles = [1]\nfollow = \"nothing\"\n",
        )),
        &["attachments[0].follow: unknown collider 'nothing'"],
    );
    has(
        &err(&plus("[[attachments]]\ntype = \"path\"\nparticles = [1]\n")),
        &["missing key 'keyframes' or 'follow' in attachments[0]"],
    );
    has(
        &err(&plus(
            "[[attachments]]\ntype = \"point\"\nbody = \"sail\"\n",
        )),
        &["attachments[0].body: unknown body 'sail'; expected one of: rope, flag"],
    );
}

#[test]
fn tetrahedral_meshes_come_from_tetgen_files_or_the_scene() {
    // scenes/meshes/brick.{node,ele}: a 6 x 3 x 3 brick of cubes, six tetrahedra each.
    let s = Scene::from_file(&scene_path("soft_brick")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.particle_count(), 7 * 4 * 4);
    // Unique edges: the grid's (96 + 84 + 84), one diagonal per square (72 + 72 + 63), one
    // per cube (54).
    assert_eq!(s.spring_count(), 264 + 207 + 54);
    let w = s.build::<f64>().unwrap();
    // The surface drawn is the boundary: two triangles per outer square.
    assert_eq!(w.model().triangles.len(), 2 * 2 * (6 * 3 + 6 * 3 + 3 * 3));
    let x = w.positions();
    let len = x.iter().map(|p| p.x).fold(f64::MIN, f64::max)
        - x.iter().map(|p| p.x).fold(f64::MAX, f64::min);
    assert!((len - 0.6).abs() < 1e-9, "scaled to 0.6 m, found {len}");

    // One tetrahedron written in the scene.
    let tet = "[[soft_bodies]]\ntype = \"mesh\"\nname = \"t\"\nvertices = [[0, 1, 0], [0.1, 1, 0], [0, 1.1, 0], [0, 1, 0.1]]\ntetrahedra = [[0, 1, 2, 3]]\nparticle_mass = 0.01\nstructural = { stiffness = 100 }\n";
    let s = parse(&plus(tet)).unwrap();
    assert_eq!(s.particle_count(), 12 + 4);
    assert_eq!(s.spring_count(), 1 + 3 + 7 + 6);
    s.build::<f32>().unwrap().step_n(5).unwrap();
    has(
        &err(&plus(&tet.replace("[[0, 1, 2, 3]]", "[[0, 1, 2, 4]]"))),
        &[
            "soft_bodies[0].tetrahedra[0][3]: vertex 4 does not exist: there are 4 vertices (0 to 3)",
        ],
    );
    has(
        &err(&plus(&tet.replace("[[0, 1, 2, 3]]", "[[0, 1, 2]]"))),
        &["soft_bodies[0].tetrahedra[0]: a tetrahedron has 4 vertex indices, found 3"],
    );
    has(
        &err(&plus(&tet.replace("tetrahedra = [[0, 1, 2, 3]]\n", ""))),
        &[
            "soft_bodies[0].vertices: the vertices need 'triangles' (a surface) or 'tetrahedra' (a volume) to join them",
        ],
    );
    has(
        &err(&plus(
            &tet.replace("vertices =", "path = \"a.obj\"\nvertices ="),
        )),
        &["soft_bodies[0].vertices: give either 'path' (a mesh file) or 'vertices'"],
    );
    has(
        &err(&plus(&tet.replace(
            "vertices = [[0, 1, 0], [0.1, 1, 0], [0, 1.1, 0], [0, 1, 0.1]]",
            "path = \"a.obj\"",
        ))),
        &["soft_bodies[0].tetrahedra: 'tetrahedra' goes with 'vertices'"],
    );
    has(
        &err(&plus(&tet.replace("vertices = [[0, 1, 0], [0.1, 1, 0], [0, 1.1, 0], [0, 1, 0.1]]\ntetrahedra = [[0, 1, 2, 3]]\n", ""))),
        &["missing key 'path' in soft_bodies[0] (an OBJ surface, or a TetGen .node/.ele mesh)"],
    );
    has(
        &err(&plus(&tet.replace("vertices = [[0, 1, 0], [0.1, 1, 0], [0, 1.1, 0], [0, 1, 0.1]]\ntetrahedra = [[0, 1, 2, 3]]\n", "path = \"no/such.ele\"\n"))),
        &["soft_bodies[0].path: cannot read the mesh file no/such.node"],
    );
}

#[test]
fn soft_bodies_and_hair_are_checked() {
    let lattice = "[[soft_bodies]]\ntype = \"lattice\"\nname = \"jelly\"\norigin = [0, 5, 0]\nsize = [3, 3, 3]\nspacing = 0.1\nparticle_mass = 0.01\nstructural = { stiffness = 100 }\npins = [\"y_max\", [0, 0, 0]]\n";
    let s = parse(&plus(lattice)).unwrap();
    assert_eq!(s.particle_count(), 12 + 27);
    assert_eq!(s.pinned_count(), 1 + 9 + 1);
    s.build::<f64>().unwrap().step_n(5).unwrap();
    // The lattice is a body: forces and events find it.
    parse(&plus(&format!(
        "{lattice}[[events]]\ntype = \"impulse\"\ntime = 0\nbody = \"jelly\"\nimpulse = [0, 1, 0]\n"
    )))
    .unwrap();
    has(
        &err(&plus("[[soft_bodies]]\ntype = \"blob\"\n")),
        &["soft_bodies[0].type: unknown soft body type 'blob'; expected one of: lattice, mesh"],
    );
    has(
        &err(&plus(
            &lattice.replace("size = [3, 3, 3]", "size = [3, 0, 3]"),
        )),
        &["soft_bodies[0].size: each count must be a whole number >= 1"],
    );
    has(
        &err(&plus(&lattice.replace("\"y_max\"", "\"top\""))),
        &[
            "soft_bodies[0].pins[0]: unknown lattice face 'top'; expected one of: x_min, x_max, y_min, y_max, z_min, z_max",
        ],
    );
    has(
        &err(&plus(&lattice.replace("[0, 0, 0]]", "[0, 0, 7]]"))),
        &["soft_bodies[0].pins[1]: [0, 0, 7] is outside the 3 x 3 x 3 lattice"],
    );
    has(
        &err(&plus(&format!("{lattice}pressure = {{ nrt = 1 }}\n"))),
        &["soft_bodies[0].pressure: pressure needs a closed mesh"],
    );
    let mesh = "[[soft_bodies]]\ntype = \"mesh\"\npath = \"no/such.obj\"\nparticle_mass = 0.01\nstructural = { stiffness = 100 }\n";
    has(
        &err(&plus(mesh)),
        &["soft_bodies[0].path: cannot read the mesh no/such.obj"],
    );

    let hair = "[[hair]]\nname = \"hair\"\nscalp = { center = [0, 1, 0], radius = 0.1, cap = 60 }\nstrands = 5\nsegments = 4\nlength = 0.2\nparticle_mass = 0.001\nstructural = { stiffness = 10 }\nbending = { stiffness = 1 }\n";
    let s = parse(&plus(hair)).unwrap();
    assert_eq!(s.particle_count(), 12 + 25);
    assert_eq!(s.spring_count(), 1 + 3 + 7 + 5 * 4 + 5 * (3 + 2));
    s.build::<f32>().unwrap().step_n(5).unwrap();
    has(
        &err(&plus(&hair.replace("cap = 60", "cap = 200"))),
        &["hair[0].scalp.cap: must be in (0, 180] degrees, found 200"],
    );
    has(
        &err(&plus(&format!("{hair}follow = \"head\"\n"))),
        &["hair[0].follow: unknown collider 'head'"],
    );
    has(
        &err(&plus(&hair.replace("strands = 5", "strands = 0"))),
        &["hair[0].strands: must be an integer >= 1, found 0"],
    );
}

#[test]
fn plasticity_and_breaking_keys_are_checked() {
    let cloth = base().replace(
        "structural = { stiffness = 100 }",
        "structural = { stiffness = 100, yield_strain = 0.1, creep_rate = 5, max_plastic_strain = 0.5, break_strain = 0.8 }",
    );
    let s = parse(&cloth).unwrap();
    assert_eq!(s.soft.limits.len(), 1);
    assert!(s.summary().contains("structural springs of 'flag': yield strain 0.1, creep rate 5 /s, max plastic strain 0.5, break strain 0.8"));
    let m = s.build::<f64>().unwrap();
    assert!(
        m.model()
            .springs
            .limits
            .iter()
            .any(|l| l.break_strain == 0.8)
    );
    let rope = base().replace(
        "stiffness = 100\n\n[[cloths]]",
        "stiffness = 100\nbreak_strain = 0.5\n\n[[cloths]]",
    );
    assert_eq!(parse(&rope).unwrap().soft.limits[0].body, "rope");
    has(
        &err(&base().replace(
            "structural = { stiffness = 100 }",
            "structural = { stiffness = 100, break_strain = 0 }",
        )),
        &["cloths[0].structural.break_strain: must be a positive number (> 0), found 0"],
    );
    has(
        &err(&base().replace(
            "structural = { stiffness = 100 }",
            "structural = { stiffness = 100, creep_rate = 1 }",
        )),
        &["cloths[0].structural.creep_rate: creep_rate needs yield_strain"],
    );
    has(
        &err(&base().replace(
            "structural = { stiffness = 100 }",
            "structural = { stiffness = 100, yeld_strain = 1 }",
        )),
        &[
            "unknown key 'yeld_strain' in cloths[0].structural; allowed keys: stiffness, damping, yield_strain, creep_rate, max_plastic_strain, break_strain",
            "did you mean 'yield_strain'?",
        ],
    );
}
