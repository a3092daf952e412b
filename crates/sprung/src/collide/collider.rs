//! Colliders: a shape, a contact material, and optional kinematic motion along keyframes;
//! and the impulse of one contact (physics.md §5).

use glam::DVec3;

use super::shape::Shape;
use crate::error::{Error, Result, finite3};
use crate::forces::interpolate;

/// Restitution and Coulomb friction of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Restitution e in [0, 1]: after a hit the particle leaves the surface at e·v_c, where
    /// v_c is the speed at which it reached the surface (physics.md §5.5); with no
    /// acceleration along the normal, v_c is the approach speed.
    pub restitution: f64,
    /// Static friction μ_s >= 0: a tangential speed up to μ_s·Δv_n is stopped.
    pub static_friction: f64,
    /// Dynamic friction μ_d >= 0: otherwise the tangential speed drops by μ_d·Δv_n.
    pub dynamic_friction: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            restitution: 0.0,
            static_friction: 0.0,
            dynamic_friction: 0.0,
        }
    }
}

impl Material {
    /// Restitution `e` and one friction coefficient `mu` for both static and dynamic friction.
    #[must_use]
    pub fn new(restitution: f64, mu: f64) -> Self {
        Self {
            restitution,
            static_friction: mu,
            dynamic_friction: mu,
        }
    }

    /// The same material with static friction μ_s and dynamic friction μ_d.
    #[must_use]
    pub fn with_friction(mut self, static_friction: f64, dynamic_friction: f64) -> Self {
        self.static_friction = static_friction;
        self.dynamic_friction = dynamic_friction;
        self
    }

    /// Checks the ranges; `what` names the material in the message.
    pub fn validate(&self, what: &str) -> Result<()> {
        let e = self.restitution;
        if !(0.0..=1.0).contains(&e) {
            return Err(Error::invalid(
                format!("{what} restitution"),
                format!("must be in [0, 1], got {e}"),
            ));
        }
        for (k, mu) in [
            ("static friction", self.static_friction),
            ("dynamic friction", self.dynamic_friction),
        ] {
            if !(mu.is_finite() && mu >= 0.0) {
                return Err(Error::invalid(
                    format!("{what} {k}"),
                    format!("must be a finite number >= 0, got {mu}"),
                ));
            }
        }
        Ok(())
    }
}

/// A static or kinematic obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider {
    /// Name (scene files and drawing refer to it).
    pub name: String,
    /// The shape at offset zero.
    pub shape: Shape,
    /// Restitution and friction.
    pub material: Material,
    /// `(time, offset)` keys, offsets in metres added to the shape, times strictly
    /// increasing; linear in between, held outside. Empty: the collider does not move.
    pub keyframes: Vec<(f64, [f64; 3])>,
}

impl Collider {
    /// A static collider with no restitution and no friction.
    #[must_use]
    pub fn new(name: impl Into<String>, shape: Shape) -> Self {
        Self {
            name: name.into(),
            shape,
            material: Material::default(),
            keyframes: Vec::new(),
        }
    }

    /// The same collider with `material`.
    #[must_use]
    pub fn with_material(mut self, material: Material) -> Self {
        self.material = material;
        self
    }

    /// The same collider moving along `keys` (time s, offset m); times must increase strictly.
    pub fn with_keyframes(mut self, keys: Vec<(f64, [f64; 3])>) -> Result<Self> {
        check_keyframes(&format!("collider '{}' keyframes", self.name), &keys)?;
        self.keyframes = keys;
        Ok(self)
    }

    /// Whether it moves.
    #[must_use]
    pub fn is_moving(&self) -> bool {
        self.keyframes.len() >= 2
    }

    /// Offset at time `t`, metres.
    #[must_use]
    pub fn offset_at(&self, t: f64) -> [f64; 3] {
        interpolate(&self.keyframes, t)
    }

    /// Mean velocity over the step ending at `t`, m/s.
    #[must_use]
    pub fn velocity_at(&self, t: f64, dt: f64) -> [f64; 3] {
        if !self.is_moving() {
            return [0.0; 3];
        }
        let (a, b) = (self.offset_at(t - dt), self.offset_at(t));
        [0, 1, 2].map(|k| (b[k] - a[k]) / dt)
    }

    /// The shape where it is at time `t`.
    #[must_use]
    pub fn shape_at(&self, t: f64) -> Shape {
        if self.keyframes.is_empty() {
            self.shape
        } else {
            self.shape.translated(self.offset_at(t))
        }
    }
}

/// Keys must be finite with strictly increasing times.
pub(crate) fn check_keyframes(what: &str, keys: &[(f64, [f64; 3])]) -> Result<()> {
    for (t, p) in keys {
        if !t.is_finite() {
            return Err(Error::invalid(
                what,
                format!("times must be finite, got {t}"),
            ));
        }
        finite3(what, *p)?;
    }
    for w in keys.windows(2) {
        if w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater) {
            return Err(Error::invalid(
                what,
                format!(
                    "times must increase strictly, got {} then {}",
                    w[0].0, w[1].0
                ),
            ));
        }
    }
    Ok(())
}

/// The velocity change of one contact and the energy it removes per unit mass (J/kg).
///
/// `v_rel` is the velocity relative to the surface, `n` its outward normal, `depth` the
/// penetration δ >= 0 and `a_n` the normal component of the relative acceleration the forces
/// gave this step (m/s², negative toward the surface). Only an approaching contact
/// (v_rel·n < 0) gets an impulse:
/// - impact speed: the particle sped up by −a_n over the last δ of its path, so the speed it
///   hit the surface with is v_c = sqrt(u² + 2·min(a_n, 0)·δ), u = −v_rel·n (clamped to
///   [0, u]). Projecting the particle out by δ then gives back exactly the potential energy
///   that overshoot took, so the projection adds no energy;
/// - normal: the normal velocity becomes +e·v_c, a jump Δv_n = u + e·v_c;
/// - friction (Coulomb): a tangential speed |v_t| <= μ_s·Δv_n stops (static); a larger one
///   drops by μ_d·Δv_n (dynamic), never reversing.
///
/// The energy removed is ½[(1 − e²)·v_c² + |v_t|² − |v_t'|²] per unit mass.
///
/// A non-finite input (a run that blew up) gives a non-finite velocity change, never a
/// panic: the contact stage reports it as instability.
#[must_use]
pub fn contact_impulse(
    v_rel: DVec3,
    n: DVec3,
    depth: f64,
    a_n: f64,
    m: &Material,
) -> Option<(DVec3, f64)> {
    if !(v_rel.is_finite() && n.is_finite() && depth.is_finite() && a_n.is_finite()) {
        return Some((DVec3::NAN, f64::NAN));
    }
    let vn = v_rel.dot(n);
    if vn >= 0.0 {
        return None;
    }
    if !vn.is_finite() {
        return Some((DVec3::NAN, f64::NAN));
    }
    let u = -vn;
    // u·u may overflow to +inf (never NaN here): the bounds of the clamp stay ordered, and
    // an overflowing sum (inf − inf) gives NaN, reported downstream.
    let vc2 = (u * u + 2.0 * a_n.min(0.0) * depth.max(0.0)).clamp(0.0, u * u);
    let e = m.restitution;
    let vc = vc2.sqrt();
    let jump = u + e * vc;
    let vt = v_rel - n * vn;
    let vt_len = vt.length();
    let vt_new = if vt_len <= m.static_friction * jump {
        DVec3::ZERO
    } else {
        vt * (1.0 - m.dynamic_friction * jump / vt_len).max(0.0)
    };
    let v_new = n * (e * vc) + vt_new;
    let lost = 0.5 * ((1.0 - e * e) * vc2 + vt_len * vt_len - vt_new.length_squared());
    Some((v_new - v_rel, lost.max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impulse_reflects_and_rubs() {
        let m = Material::new(0.5, 0.2);
        let (dv, lost) =
            contact_impulse(DVec3::new(1.0, -2.0, 0.0), DVec3::Y, 0.0, 0.0, &m).unwrap();
        // Normal: −2 → +1 (jump 3); tangential 1 − 0.2·3 = 0.4.
        assert!((dv - DVec3::new(-0.6, 3.0, 0.0)).length() < 1e-12, "{dv}");
        assert!((lost - 0.5 * (0.75 * 4.0 + 1.0 - 0.16)).abs() < 1e-12);
        assert!(contact_impulse(DVec3::new(0.0, 1.0, 0.0), DVec3::Y, 0.1, 0.0, &m).is_none());
        // Static friction stops a slow slide.
        let (dv, _) = contact_impulse(
            DVec3::new(0.1, -1.0, 0.0),
            DVec3::Y,
            0.0,
            0.0,
            &Material::new(0.0, 0.5),
        )
        .unwrap();
        assert!((dv - DVec3::new(-0.1, 1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn non_finite_contacts_give_nan_not_a_panic() {
        let m = Material::new(0.4, 0.6);
        for (v, n, depth, a_n) in [
            (DVec3::new(0.0, f64::NAN, 0.0), DVec3::Y, 0.01, -9.81),
            (DVec3::new(0.0, -1.0, 0.0), DVec3::Y, f64::NAN, -9.81),
            (
                DVec3::new(0.0, -1.0, 0.0),
                DVec3::Y,
                0.01,
                f64::NEG_INFINITY,
            ),
            (DVec3::new(0.0, -1e200, 0.0), DVec3::Y, 1e200, -1e300),
            (DVec3::new(0.0, f64::NEG_INFINITY, 0.0), DVec3::Y, 0.0, 0.0),
        ] {
            let (dv, _) = contact_impulse(v, n, depth, a_n, &m).expect("an approach");
            assert!(!dv.is_finite(), "{v} {depth} {a_n}: {dv}");
        }
        // A huge but finite approach that does not overflow stays exact.
        let (dv, _) =
            contact_impulse(DVec3::new(0.0, -1e100, 0.0), DVec3::Y, 0.0, 0.0, &m).unwrap();
        assert!((dv.y / 1.4e100 - 1.0).abs() < 1e-12, "{dv}");
    }

    #[test]
    fn keyframed_velocity() {
        let c = Collider::new("c", Shape::sphere([0.0; 3], 1.0).unwrap())
            .with_keyframes(vec![(0.0, [0.0; 3]), (1.0, [2.0, 0.0, 0.0])])
            .unwrap();
        assert!((c.velocity_at(0.5, 0.1)[0] - 2.0).abs() < 1e-12);
        assert!(
            Collider::new("c", c.shape)
                .with_keyframes(vec![(1.0, [0.0; 3]), (1.0, [0.0; 3])])
                .is_err()
        );
    }
}
