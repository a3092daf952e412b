//! What drawing needs of a world, in plain arrays: springs, triangles, pins and colliders,
//! taken at the end of a run (torn springs and triangles are gone, plastic rest lengths set).

use sprung::{Real, Shape, World};
use sprung_render::{ColliderShape, ColliderView};

use crate::commands::Topology;

fn f32s(a: [f64; 3]) -> [f32; 3] {
    a.map(|c| c as f32)
}

/// The collider as the renderer draws it.
fn view(c: &sprung::Collider) -> ColliderView {
    let shape = match c.shape {
        Shape::Plane { point, normal } => ColliderShape::Plane {
            point: f32s(point),
            normal: f32s(normal),
        },
        Shape::Sphere { center, radius } => ColliderShape::Sphere {
            center: f32s(center),
            radius: radius as f32,
        },
        Shape::Box {
            center,
            half_extents,
            rotation,
        } => ColliderShape::Box {
            center: f32s(center),
            half_extents: f32s(half_extents),
            axes: rotation.map(f32s),
        },
        Shape::Capsule { a, b, radius } => ColliderShape::Capsule {
            a: f32s(a),
            b: f32s(b),
            radius: radius as f32,
        },
    };
    ColliderView {
        shape,
        keyframes: c.keyframes.iter().map(|&(t, o)| (t, f32s(o))).collect(),
    }
}

/// The topology of `world` now; `springs` is the spring count to report (at the start).
pub fn topology<R: Real>(world: &World<R>, springs: usize) -> Topology {
    let m = world.model();
    let on_path: std::collections::BTreeSet<usize> = world
        .attachments()
        .filter(|(a, _)| matches!(a.target, sprung::AttachTarget::Path(_)))
        .map(|(a, _)| a.particle)
        .collect();
    Topology {
        edges: m
            .springs
            .a
            .iter()
            .zip(&m.springs.b)
            .map(|(&a, &b)| [a, b])
            .collect(),
        rest_lengths: m
            .springs
            .rest_length
            .iter()
            .map(|l| l.as_f64() as f32)
            .collect(),
        triangles: m.triangles.clone(),
        // A particle moved along a path (a hair root) is kinematic, not a pin: drawn plain.
        pinned: (0..m.particle_count())
            .map(|i| m.is_pinned(i) && !on_path.contains(&i))
            .collect(),
        colliders: world.colliders().iter().map(view).collect(),
        springs,
    }
}
