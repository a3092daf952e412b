//! XPBD with chains solved directly (src/xpbd/chains.rs, physics.md §2.12): an inextensible
//! rope held by two substeps, a compliant chain at its closed-form stretch, the energy
//! books, and the same bits for one and two threads.

use super::xpbd::{
    G, cloth_of, hanging_stretch_with, in_pool, inextensible_rope_at, max_strain_of,
    rope_books_with,
};
use sprung::{Real, SpringParams, Vector3, XpbdSettings};

#[test]
fn chains_keep_an_inextensible_rope_at_its_length_with_two_substeps() {
    // One tridiagonal solve per chain carries the end mass's weight to the pin within the
    // substep: two substeps at 60 Hz hold the 100:1 rope within 0.1 %, where the projection
    // one constraint at a time stretches it by far more even with twenty.
    let chains = inextensible_rope_at::<f64>(2, false, true);
    assert!(chains < 1e-3, "with chains a segment strained {chains}");
    let one_by_one = inextensible_rope_at::<f64>(20, false, false);
    assert!(
        one_by_one > 30.0 * chains.max(1e-6),
        "strain {one_by_one} one by one at 20 substeps, {chains} with chains at 2"
    );
    let f32 = inextensible_rope_at::<f32>(2, false, true);
    assert!(f32 < 1e-3, "f32: with chains a segment strained {f32}");
}

#[test]
fn a_compliant_chain_hangs_at_the_closed_form_stretch() {
    let alpha = 1e-3;
    let exact = alpha * 0.1 * G * 55.0;
    let five = hanging_stretch_with(5, alpha, true);
    let fifty = hanging_stretch_with(50, alpha, true);
    for (it, got) in [(5, five), (50, fifty)] {
        assert!(
            ((got - exact) / exact).abs() < 0.05,
            "stretch {got} at {it} iterations with chains, closed form {exact}"
        );
    }
}

#[test]
fn energy_books_hold_with_chains() {
    let (d, b) = rope_books_with(8, true);
    assert!(d > 0.0, "dissipated {d}");
    assert!(b.abs() < 1e-9, "balance {b}");
}

/// A stiff cloth (no spring damping, so that its rows and columns are chains) of 130²,
/// chains and tethers on: its positions' bits after a few steps.
fn chain_cloth_bits<R: Real>() -> Vec<u64> {
    let side = 130;
    let rigid = SpringParams::new(1e6, 0.0);
    let s = XpbdSettings {
        substeps: 6,
        iterations: 1,
        tethers: true,
        chains: true,
        compliance: Vec::new(),
    };
    let bending = SpringParams::new(100.0, 0.0);
    let mut w = cloth_of::<R>(
        side,
        s,
        [rigid, rigid, bending],
        vec![(0, 0), (side - 1, 0)],
    );
    w.step_n(5).unwrap();
    // Every structural spring is in a chain: 2·n·(n − 1).
    assert_eq!(w.xpbd_chain_constraints(), 2 * side * (side - 1));
    let strain = max_strain_of(&w, |f| f == sprung::SpringFamily::Structural);
    assert!(strain < 0.02, "structural strain {strain}");
    w.positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(|c| c.as_f64().to_bits())
        .collect()
}

#[test]
fn chains_give_the_same_bits_for_one_and_two_threads() {
    let one = in_pool(1, chain_cloth_bits::<f64>);
    let two = in_pool(2, chain_cloth_bits::<f64>);
    assert!(one == two, "f64: 1 and 2 threads differ");
    let one = in_pool(1, chain_cloth_bits::<f32>);
    let two = in_pool(2, chain_cloth_bits::<f32>);
    assert!(one == two, "f32: 1 and 2 threads differ");
}
