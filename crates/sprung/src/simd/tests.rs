//! Each hand-written kernel against the scalar expression, bit for bit.

use super::*;

/// The portable expression (forces::springs::lane), spring by spring.
fn reference(x: &[f32], v: &[f32], i: usize, j: usize, k: &[f32; 8]) -> [f32; 24] {
    let (rest, kd) = (rest(), kd());
    let mut out = [0.0f32; 24];
    for q in 0..8 {
        let (a, b) = (3 * (i + q), 3 * (j + q));
        let d = [0, 1, 2].map(|e| x[b + e] - x[a + e]);
        let u = [0, 1, 2].map(|e| v[b + e] - v[a + e]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let inv = 1.0 / len;
        let n = d.map(|c| c * inv);
        let mag = k[q] * (len - rest[q]) + kd[q] * (n[0] * u[0] + n[1] * u[1] + n[2] * u[2]);
        let fs = if len > f32::MIN_POSITIVE {
            n.map(|c| c * mag)
        } else {
            [0.0; 3]
        };
        out[3 * q..3 * q + 3].copy_from_slice(&fs);
    }
    out
}

#[test]
fn the_avx512_block_matches_the_portable_expression_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx512f") {
        return;
    }
    let mut s = 0x1234_5678_9abc_def1u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 3.0
    };
    let n = 60;
    let k: [f32; 16] = std::array::from_fn(|q| 1.0 + 7.0 * q as f32);
    let rest: [f32; 16] = std::array::from_fn(|q| 0.05 * q as f32);
    let kd: [f32; 16] = std::array::from_fn(|q| 0.01 * (q % 5) as f32);
    for (i, j) in [(0, 16), (0, 1), (5, 3), (20, 40), (7, 7), (30, 2)] {
        let mut x: Vec<f32> = (0..3 * n).map(|_| r()).collect();
        let v: Vec<f32> = (0..3 * n).map(|_| r()).collect();
        x.copy_within(3 * (i + 4)..3 * (i + 5), 3 * (j + 4));
        let mut got = [f32::NAN; 48];
        // SAFETY: AVX-512F checked above; i + 16 and j + 16 are at most n; got holds 48.
        unsafe {
            spring_block16_f32(
                x.as_ptr(),
                v.as_ptr(),
                got.as_mut_ptr(),
                i,
                j,
                &k,
                &rest,
                &kd,
            );
        }
        // The reference, spring by spring, as in the eight-wide test.
        for q in 0..16 {
            let (a, b) = (3 * (i + q), 3 * (j + q));
            let d = [0, 1, 2].map(|e| x[b + e] - x[a + e]);
            let u = [0, 1, 2].map(|e| v[b + e] - v[a + e]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let inv = 1.0 / len;
            let nn = d.map(|c| c * inv);
            let mag = k[q] * (len - rest[q]) + kd[q] * (nn[0] * u[0] + nn[1] * u[1] + nn[2] * u[2]);
            let want = if len > f32::MIN_POSITIVE {
                nn.map(|c| c * mag)
            } else {
                [0.0; 3]
            };
            for e in 0..3 {
                assert_eq!(
                    got[3 * q + e].to_bits(),
                    want[e].to_bits(),
                    "block ({i}, {j}) spring {q}"
                );
            }
        }
    }
}

#[test]
fn the_avx512_f64_block_matches_the_portable_expression_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx512f") {
        return;
    }
    let mut s = 0x0bad_5eed_1234_9876u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 3.0
    };
    let n = 40;
    let k: [f64; 8] = std::array::from_fn(|q| 1.0 + 7.0 * q as f64);
    let rest: [f64; 8] = std::array::from_fn(|q| 0.05 * q as f64);
    let kd: [f64; 8] = std::array::from_fn(|q| 0.01 * (q % 5) as f64);
    for (i, j) in [(0, 8), (0, 1), (5, 3), (20, 30), (7, 7), (30, 2)] {
        let mut x: Vec<f64> = (0..3 * n).map(|_| r()).collect();
        let v: Vec<f64> = (0..3 * n).map(|_| r()).collect();
        x.copy_within(3 * (i + 4)..3 * (i + 5), 3 * (j + 4));
        let mut got = [f64::NAN; 24];
        // SAFETY: AVX-512F checked above; i + 8 and j + 8 are at most n; got holds 24.
        unsafe {
            spring_block8_f64(
                x.as_ptr(),
                v.as_ptr(),
                got.as_mut_ptr(),
                i,
                j,
                &k,
                &rest,
                &kd,
            );
        }
        for q in 0..8 {
            let (a, b) = (3 * (i + q), 3 * (j + q));
            let d = [0, 1, 2].map(|e| x[b + e] - x[a + e]);
            let u = [0, 1, 2].map(|e| v[b + e] - v[a + e]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let inv = 1.0 / len;
            let nn = d.map(|c| c * inv);
            let mag = k[q] * (len - rest[q]) + kd[q] * (nn[0] * u[0] + nn[1] * u[1] + nn[2] * u[2]);
            let want = if len > f64::MIN_POSITIVE {
                nn.map(|c| c * mag)
            } else {
                [0.0; 3]
            };
            for e in 0..3 {
                assert_eq!(
                    got[3 * q + e].to_bits(),
                    want[e].to_bits(),
                    "block ({i}, {j}) spring {q}"
                );
            }
        }
    }
}

fn rest() -> [f32; 8] {
    [0.1, 0.2, 0.05, 1.0, 0.0, 0.3, 0.01, 2.0]
}

fn kd() -> [f32; 8] {
    [0.0, 0.01, 0.5, 0.0, 3.0, 0.02, 0.1, 1.0]
}

#[test]
fn the_avx2_block_matches_the_portable_expression_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return;
    }
    // A cheap deterministic generator of awkward values.
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 3.0
    };
    let n = 40;
    let k = [50.0, 20.0, 5.0, 1e4, 0.5, 7.0, 1e-3, 100.0];
    for (i, j) in [(0, 8), (0, 1), (3, 2), (10, 30), (5, 5), (20, 12)] {
        let mut x: Vec<f32> = (0..3 * n).map(|_| r()).collect();
        let v: Vec<f32> = (0..3 * n).map(|_| r()).collect();
        // Coincident ends (i == j, and one more pair) must give zero, never NaN.
        x.copy_within(3 * (i + 2)..3 * (i + 3), 3 * (j + 2));
        let want = reference(&x, &v, i, j, &k);
        let mut got = [f32::NAN; 24];
        // SAFETY: AVX2 checked above; i + 8 and j + 8 are at most n; got holds 24.
        unsafe {
            spring_block_f32(
                x.as_ptr(),
                v.as_ptr(),
                got.as_mut_ptr(),
                i,
                j,
                &k,
                &rest(),
                &kd(),
            );
        }
        let bits = |a: &[f32]| a.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&want), "block ({i}, {j})");
        assert!(got.iter().all(|c| c.is_finite()));
    }
}
