//! Each wide type against scalar IEEE arithmetic, lane by lane and bit for bit, and the
//! AVX-512 permute tables against what they are for (checked on any CPU).

use super::*;
use num_traits::{Float, Zero};

/// A cheap deterministic generator of awkward values: signed, of many magnitudes, with
/// zeros of both signs, subnormals and infinities among them.
fn values(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    (0..n)
        .map(|i| match i % 11 {
            3 => 0.0,
            5 => -0.0,
            7 => 1e-42,
            9 if i % 22 == 9 => f64::INFINITY,
            _ => {
                let m = (r() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                m * 10f64.powi((r() % 9) as i32 - 4)
            }
        })
        .collect()
}

/// The lanes of `w`, through `store3`.
fn lanes<W: Wide>(w: W) -> Vec<W::R> {
    let mut out = vec![W::R::zero(); 3 * W::LANES];
    W::store3([w, w, w], &mut out);
    out.iter().step_by(3).copied().collect()
}

fn same<R: Real>(a: R, b: R) -> bool {
    (a.is_nan() && b.is_nan()) || bytemuck::bytes_of(&a) == bytemuck::bytes_of(&b)
}

fn check_wide<W: Wide>(isa: W::Isa, seed: u64) {
    let n = W::LANES;
    let s: Vec<W::R> = values(seed, 3 * n).into_iter().map(W::R::lit).collect();
    // load3 then split3: lane q of component c is s[3q + c]; store3 puts them back.
    let xyz = W::split3(W::load3(isa, &s));
    for (c, w) in xyz.iter().enumerate() {
        let got = lanes(*w);
        for q in 0..n {
            assert!(same(got[q], s[3 * q + c]), "component {c} of vector {q}");
        }
    }
    let mut back = vec![W::R::nan(); 3 * n + 1];
    W::store3(xyz, &mut back);
    assert!(
        (0..3 * n).all(|i| same(back[i], s[i])),
        "store3 ∘ split3 ∘ load3"
    );
    assert!(back[3 * n].is_nan(), "store3 writes 3·LANES values only");
    // Arithmetic, lane by lane, against the scalar operations.
    let a: Vec<W::R> = values(seed ^ 0x55, n).into_iter().map(W::R::lit).collect();
    let b: Vec<W::R> = values(seed ^ 0xaa, n).into_iter().map(W::R::lit).collect();
    let (wa, wb) = (W::load(isa, &a), W::load(isa, &b));
    let check = |w: W, f: &dyn Fn(W::R, W::R) -> W::R, op: &str| {
        let got = lanes(w);
        for q in 0..n {
            let want = f(a[q], b[q]);
            assert!(
                same(got[q], want),
                "{op} lane {q}: {:?} vs {want:?}",
                got[q]
            );
        }
    };
    check(wa + wb, &|x, y| x + y, "+");
    check(wa - wb, &|x, y| x - y, "-");
    check(wa * wb, &|x, y| x * y, "*");
    check(wa / wb, &|x, y| x / y, "/");
    check((wa * wa).sqrt(), &|x, _| (x * x).sqrt(), "sqrt");
    check(
        wa.or_zero(wa.gt(wb)),
        &|x, y| if x > y { x } else { W::R::zero() },
        "select",
    );
    check(
        W::splat(isa, W::R::lit(0.3)),
        &|_, _| W::R::lit(0.3),
        "splat",
    );
    check(
        W::select(wa.ne(wb), wb, wa),
        &|x, y| if x != y { y } else { x },
        "select by !=",
    );
    let mut at = 0;
    check(
        W::from_fn(isa, |q| {
            assert_eq!(q, at, "lanes built in order");
            at += 1;
            b[q]
        }),
        &|_, y| y,
        "from_fn",
    );
    assert_eq!(at, n, "from_fn calls f once per lane");
    let nan = W::splat(isa, W::R::nan());
    check(
        W::select(nan.ne(nan), wa, wb),
        &|x, _| x,
        "NaN != NaN is true",
    );
    check(
        wa.or_zero(nan.gt(wb)),
        &|_, _| W::R::zero(),
        "NaN > b is false",
    );
}

#[test]
fn every_wide_type_does_ieee_arithmetic_lane_by_lane() {
    for seed in [1, 0x9e37_79b9_7f4a_7c15, 0x2545_f491_4f6c_dd1d] {
        check_wide::<Lanes<f32, 1>>((), seed);
        check_wide::<Lanes<f32, 8>>((), seed);
        check_wide::<Lanes<f64, 8>>((), seed);
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(t) = Avx2::detect() {
                check_wide::<Avx2F32>(t, seed);
            }
            if let Some(t) = Avx512::detect() {
                check_wide::<Avx512F32>(t, seed);
                check_wide::<Avx512F64>(t, seed);
            }
        }
    }
}

/// What `_mm512_permutex2var` does, on plain arrays: lane p takes lane `idx[p] mod L` of `a`
/// or, where bit log2(L) of `idx[p]` is set, of `b`.
#[cfg(target_arch = "x86_64")]
fn permute2<const L: usize>(a: [u32; L], idx: [i64; L], b: [u32; L]) -> [u32; L] {
    std::array::from_fn(|p| {
        let i = idx[p] as usize & (2 * L - 1);
        if i < L { a[i] } else { b[i - L] }
    })
}

/// The split and merge tables of the AVX-512 types, applied as the permutes apply them to
/// the lane numbers of 3·L consecutive components: split gives x, y and z of the L vectors,
/// merge gives the components back in order.
#[cfg(target_arch = "x86_64")]
fn check_tables<const L: usize>(split: [[[i64; L]; 2]; 3], merge: [[[i64; L]; 2]; 3]) {
    let m: [[u32; L]; 3] = std::array::from_fn(|r| std::array::from_fn(|p| (r * L + p) as u32));
    let xyz: [[u32; L]; 3] = std::array::from_fn(|c| {
        let t = permute2(m[0], split[c][0], m[1]);
        permute2(t, split[c][1], m[2])
    });
    for (c, comp) in xyz.iter().enumerate() {
        for (q, &g) in comp.iter().enumerate() {
            assert_eq!(g as usize, 3 * q + c, "split: component {c} of vector {q}");
        }
    }
    for (k, mk) in merge.iter().enumerate() {
        let t = permute2(xyz[0], mk[0], xyz[1]);
        assert_eq!(permute2(t, mk[1], xyz[2]), m[k], "merge: register {k}");
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx512_permute_tables_split_and_merge_xyz() {
    check_tables::<16>(x86::split_indices::<16>(), x86::merge_indices::<16>());
    check_tables::<8>(x86::split_indices::<8>(), x86::merge_indices::<8>());
}

#[test]
fn run_at_a_level_runs_the_job_there() {
    struct Width;
    impl Job for Width {
        type Out = (usize, usize);
        fn run<S: Simd>(self, _: S) -> (usize, usize) {
            (<S::F32 as Wide>::LANES, <S::F64 as Wide>::LANES)
        }
    }
    assert_eq!(run_at(Level::Portable, Width), (8, 8));
    #[cfg(target_arch = "x86_64")]
    {
        if Level::available() >= Level::Avx2 {
            assert_eq!(run_at(Level::Avx2, Width), (8, 8));
        }
        if Level::available() >= Level::Avx512 {
            assert_eq!(run_at(Level::Avx512, Width), (16, 8));
        }
    }
    assert!(level() <= Level::available());
    assert_eq!(simd_level_name(), level().name());
}
