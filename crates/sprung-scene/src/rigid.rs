//! `[[rigid_clusters]]`: groups of particles matched to their shape every step (the engine's
//! shape_match.rs), rigid at stiffness 1, soft below.
//!
//! ```toml
//! [[rigid_clusters]]
//! particles = [0, 1, 2, 3]     # global indices; or body = "name" (all its particles),
//!                              # or body + indices, as for control forces
//! stiffness = 1.0              # (0, 1], default 1 (rigid)
//! ```

use sprung::{Real, World};

use crate::control::{BodyInfo, target};
use crate::format::{RigidClusterSpec, RigidClusters, Scene};
use crate::reader::{Res, Table};
use crate::spans::SceneError;

const KEYS: [&str; 4] = ["particles", "body", "indices", "stiffness"];

/// Parses every `[[rigid_clusters]]` table (after every body).
pub(crate) fn parse(root: &Table, count: usize, bodies: &[BodyInfo]) -> Res<RigidClusters> {
    let mut out = RigidClusters::default();
    for t in root.tables("rigid_clusters")? {
        t.check_keys(&KEYS)?;
        let target = target(&t, count, bodies)?;
        let stiffness = t.or("stiffness", 1.0, |i| {
            let s = i.number()?;
            if s > 0.0 && s <= 1.0 {
                Ok(s)
            } else {
                Err(i.err(format!("must be in (0, 1] (1: rigid), found {s}")))
            }
        })?;
        out.clusters.push(RigidClusterSpec { target, stiffness });
        out.locs.push(t.loc());
    }
    Ok(out)
}

/// Adds the clusters to a built world (after its attachments, which may pin particles).
pub(crate) fn apply<R: Real>(scene: &Scene, world: &mut World<R>) -> Result<(), SceneError> {
    let rc = &scene.rigid_clusters;
    for (c, loc) in rc.clusters.iter().zip(&rc.locs) {
        let particles: Vec<usize> = c.target.particles.iter().map(|&p| p as usize).collect();
        world
            .add_rigid_cluster(&particles, c.stiffness)
            .map_err(|e| loc.error(&scene.origin, format!("{}: {e}", c.target.description)))?;
    }
    Ok(())
}

/// Lines for `sprung check`.
pub(crate) fn describe(rc: &RigidClusters) -> Vec<String> {
    rc.clusters
        .iter()
        .map(|c| {
            format!(
                "rigid cluster: {}, stiffness {}",
                c.target.description, c.stiffness
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use sprung::IntegratorKind;

    use crate::Scene;

    const HEAD: &str =
        "[simulation]\nintegrator = \"symplectic_euler\"\ndt = 0.001\nsteps = 10\n\n";

    fn particles() -> String {
        let mut s = String::new();
        for p in ["[0, 0, 0]", "[0.1, 0, 0]", "[0, 0.1, 0]", "[0, 0, 0.1]"] {
            s += &format!("[[particles]]\nx = {p}\nmass = 1\n\n");
        }
        s += "[[ropes]]\nname = \"r\"\nstart = [0, 1, 0]\nend = [1, 1, 0]\nsegments = 2\nparticle_mass = 0.1\nstiffness = 10\n\n";
        s
    }

    fn scene(clusters: &str) -> Result<Scene, crate::SceneError> {
        Scene::from_str(&format!("{HEAD}{}{clusters}", particles()), "rc.toml")
    }

    #[test]
    fn clusters_by_particles_and_by_body_are_read_and_added() {
        let s = scene(
            "[[rigid_clusters]]\nparticles = [0, 1, 2, 3]\nstiffness = 0.5\n\n[[rigid_clusters]]\nbody = \"r\"\n",
        )
        .unwrap();
        let rc = &s.rigid_clusters.clusters;
        assert_eq!(rc.len(), 2);
        assert_eq!(rc[0].target.particles, vec![0, 1, 2, 3]);
        assert_eq!(rc[0].stiffness, 0.5);
        assert_eq!(rc[1].target.particles, vec![4, 5, 6]);
        assert_eq!(rc[1].stiffness, 1.0);
        assert!(
            s.summary()
                .contains("rigid cluster: particles [0, 1, 2, 3], stiffness 0.5")
        );
        // The rope's three particles are on one line: the engine refuses it, and the error
        // points at the table.
        let e = match s.build::<f64>() {
            Ok(_) => panic!("a rope's three particles on one line must be refused"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.starts_with("rc.toml:")
                && e.contains(
                    "body 'r' (3 particles): rigid cluster particles: they are all on one line"
                ),
            "{e}"
        );
        let s = scene("[[rigid_clusters]]\nparticles = [0, 1, 2, 3]\n").unwrap();
        let w = s.build::<f64>().unwrap();
        assert_eq!(w.rigid_clusters().len(), 1);
    }

    #[test]
    fn bad_cluster_tables_name_the_key_and_what_is_allowed() {
        let e = scene("[[rigid_clusters]]\nparticles = [0, 1, 2]\nstiffness = 1.5\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rigid_clusters[0].stiffness: must be in (0, 1] (1: rigid), found 1.5"),
            "{e}"
        );
        let e = scene("[[rigid_clusters]]\nparticles = [0, 1, 2]\nstifness = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown key 'stifness'"), "{e}");
        let e = scene("[[rigid_clusters]]\nparticles = [0, 1, 99]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rigid_clusters[0].particles"), "{e}");
        let e = scene("[[rigid_clusters]]\nbody = \"nope\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown body 'nope'"), "{e}");
    }

    fn scenes_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
    }

    #[test]
    fn the_rigid_chain_keeps_every_link_rigid_while_it_swings() {
        let s = Scene::from_file(&scenes_dir().join("rigid_chain.toml")).unwrap();
        assert_eq!(s.rigid_clusters.clusters.len(), 4);
        let mut w = s.build::<f64>().unwrap();
        let dist = |x: &[sprung::Vec3<f64>]| -> Vec<f64> {
            (0..4)
                .flat_map(|k| {
                    let l = 4 * k;
                    [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                        .map(|(i, j)| (x[l + i] - x[l + j]).length())
                })
                .collect()
        };
        let d0 = dist(w.positions());
        let y0 = w.positions()[15].y;
        // The last particle's lowest point over the swing (a full swing takes it down and up
        // the other side within the second).
        let mut lowest = y0;
        for _ in 0..100 {
            w.step_n(10).unwrap();
            lowest = lowest.min(w.positions()[15].y);
        }
        let d = dist(w.positions());
        for (a, b) in d.iter().zip(&d0) {
            assert!(
                ((a - b) / b).abs() <= 1e-6,
                "a link deformed: {a} against {b}"
            );
        }
        assert!(
            lowest < y0 - 0.3,
            "the chain did not swing down: lowest y {lowest} from {y0}"
        );
    }

    #[test]
    fn the_stiff_springs_scene_runs_implicitly_and_blows_up_explicitly() {
        let s = Scene::from_file(&scenes_dir().join("stiff_springs.toml")).unwrap();
        assert_eq!(s.simulation.integrator, IntegratorKind::ImplicitEuler);
        let mut w = s.build::<f64>().unwrap();
        w.step_n(300).unwrap();
        // Five seconds at 60 Hz: the rope fell from y = 2 and swings, almost inextensible.
        let x = w.positions();
        assert!(x[20].y < 1.6, "rope end at {:?}", x[20]);
        for i in 0..20 {
            let l = (x[i + 1] - x[i]).length();
            assert!((l - 0.05).abs() < 5e-4, "segment {i} is {l} m long");
        }
        let mut e = s.build::<f64>().unwrap();
        e.set_integrator(IntegratorKind::SymplecticEuler);
        let blew_up = match e.step_n(300) {
            Err(sprung::Error::Unstable { .. }) => true,
            Err(other) => panic!("{other}"),
            Ok(()) => e.positions().iter().any(|p| p.length() > 1e3),
        };
        assert!(blew_up, "symplectic Euler survived ω·dt ≈ 67");
    }
}
