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
    let lanes: Vec<usize> = ch.groups.iter().map(|g| g.lanes).collect();
    assert_eq!(lanes, [LANES, 1]);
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

#[test]
fn whole_register_loads_give_the_gathered_bits() {
    // A 17 × 9 cloth: its columns lie side by side (consecutive particles at each step,
    // loaded as whole registers: 8, 8, then one), its rows do not.
    let mut b = ModelBuilder::new();
    let p = SpringParams::new(1e4, 0.0);
    b.cloth(&crate::builder::ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 17,
        height: 9,
        spacing: 0.1,
        particle_mass: 0.01,
        radius: 0.0,
        structural: p,
        shear: None,
        bending: None,
        pins: vec![(0, 0), (16, 0)],
    })
    .unwrap();
    let (model, state) = b.finalize::<f32>().unwrap();
    let mut x0 = state.x.clone();
    for (i, p) in x0.iter_mut().enumerate() {
        p[1] += 0.02 * ((i as f32) * 0.37).sin();
        p[2] *= 1.0 + 0.03 * ((i as f32) * 0.11).cos();
    }
    let alpha = vec![1e-4; model.springs.len()];
    let whole = Chains::build(&model, &alpha);
    let consecutive: Vec<(usize, bool)> = whole
        .groups
        .iter()
        .map(|g| (g.lanes, g.consecutive))
        .collect();
    assert!(consecutive.contains(&(LANES, true)) && consecutive.contains(&(1, true)));
    assert!(
        consecutive.contains(&(LANES, false)),
        "the rows are gathered"
    );
    let mut gathered = whole.clone();
    for g in &mut gathered.groups {
        g.consecutive = false;
    }
    let run = |mut ch: Chains<f32>| {
        let mut x = x0.clone();
        for first in [true, false] {
            let s = Solve {
                w: &model.inv_mass,
                inv_h2: 1e4,
                first,
            };
            solve_all(&mut ch, &mut x, s, false);
        }
        let bits: Vec<u32> = x
            .iter()
            .flat_map(|p| [0, 1, 2].map(|q| p[q].to_bits()))
            .collect();
        (
            bits,
            ch.lambda.iter().map(|l| l.to_bits()).collect::<Vec<_>>(),
        )
    };
    let (a, b) = (run(whole), run(gathered));
    assert_eq!(a.0, b.0, "positions");
    assert_eq!(a.1, b.1, "multipliers");
    assert_ne!(
        a.0,
        x0.iter()
            .flat_map(|p| [0, 1, 2].map(|q| p[q].to_bits()))
            .collect::<Vec<_>>(),
        "the solve moved nothing"
    );
}
