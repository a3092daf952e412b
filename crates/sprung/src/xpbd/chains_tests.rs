//! The chain solve against a dense solve of its linearised system, and its lanes.

use super::*;
use crate::builder::ModelBuilder;
use crate::model::SpringParams;

/// A rope of `m` constraints from a pin, its particles displaced.
fn rope(m: usize, copies: usize) -> (Model<f64>, Vec<Vec3<f64>>) {
    let mut b = ModelBuilder::new();
    for c in 0..copies {
        b.rope(&crate::builder::RopeDesc {
            name: format!("r{c}"),
            start: [0.0, 0.0, c as f64],
            end: [m as f64, 0.0, c as f64],
            segments: m,
            particle_mass: 1.0,
            radius: 0.0,
            stretch: SpringParams::new(1e6, 0.0),
            bending: None,
            pin_start: true,
            pin_end: false,
        })
        .unwrap();
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut x = state.x.clone();
    for (i, p) in x.iter_mut().enumerate() {
        let k = (i % (m + 1)) as f64;
        p[1] += 0.1 * (k * 1.3).sin();
        p[0] *= 1.0 + 0.05 * (k * 0.7).cos();
    }
    (model, x)
}

#[test]
fn one_solve_is_the_linearised_system_and_lanes_agree() {
    let m = 6;
    let (model, x0) = rope(m, 9);
    let alpha = vec![0.0; model.springs.len()];
    let mut ch = Chains::build(&model, &alpha);
    assert_eq!(ch.len(), 9 * m);
    let mut x = x0.clone();
    let s = Solve {
        w: &model.inv_mass,
        inv_h2: 1.0,
        first: true,
    };
    solve_all(&mut ch, &mut x, s, false);
    // Dense reference for the first rope (particles 0..=m).
    let w: Vec<f64> = model.inv_mass[..=m].to_vec();
    let n: Vec<[f64; 3]> = (0..m)
        .map(|k| {
            let d = x0[k + 1] - x0[k];
            let l = d.length();
            [d[0] / l, d[1] / l, d[2] / l]
        })
        .collect();
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let mut a = vec![vec![0.0; m]; m];
    let mut r = vec![0.0; m];
    for k in 0..m {
        a[k][k] = w[k] + w[k + 1];
        if k > 0 {
            a[k][k - 1] = -w[k] * dot(n[k - 1], n[k]);
            a[k - 1][k] = a[k][k - 1];
        }
        r[k] = -((x0[k + 1] - x0[k]).length() - 1.0);
    }
    // Gaussian elimination.
    for i in 0..m {
        for j in i + 1..m {
            let f = a[j][i] / a[i][i];
            let pivot = a[i].clone();
            for (x, p) in a[j].iter_mut().zip(&pivot) {
                *x -= f * p;
            }
            r[j] -= f * r[i];
        }
    }
    let mut dl = vec![0.0; m];
    for i in (0..m).rev() {
        let s: f64 = (i + 1..m).map(|c| a[i][c] * dl[c]).sum();
        dl[i] = (r[i] - s) / a[i][i];
    }
    for k in 0..=m {
        let mut want = x0[k];
        for q in 0..3 {
            let from_prev = if k > 0 { n[k - 1][q] * dl[k - 1] } else { 0.0 };
            let from_next = if k < m { n[k][q] * dl[k] } else { 0.0 };
            want[q] += w[k] * (from_prev - from_next);
        }
        assert!(
            (x[k] - want).length() < 1e-12,
            "particle {k}: {:?} vs {want:?}",
            x[k]
        );
    }
    // The ninth rope went through the one-lane path, the first eight through the lanes:
    // identical ropes, identical bits.
    for c in 1..9 {
        for k in 0..=m {
            let (p, q) = (x[k], x[c * (m + 1) + k]);
            assert_eq!([p[0], p[1]], [q[0], q[1]], "rope {c} particle {k}");
        }
    }
}
