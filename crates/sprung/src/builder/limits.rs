//! Per-family yield, creep and break limits (physics.md §6; the rule is in `crate::plasticity`).

use super::ModelBuilder;
use crate::error::{Error, Result};
use crate::model::SpringFamily;
use crate::plasticity::SpringLimits;

impl ModelBuilder {
    /// Gives the springs with indices in `springs` (e.g. a body's `BodyHandle::springs`) and
    /// family `family` (`None`: every family) the yield, creep and break `limits`.
    pub fn set_spring_limits(
        &mut self,
        springs: std::ops::Range<usize>,
        family: Option<SpringFamily>,
        limits: SpringLimits,
    ) -> Result<()> {
        let what = family.map_or("springs", SpringFamily::name);
        limits.validate(what)?;
        if springs.end > self.spring_ends.len() {
            return Err(Error::OutOfRange {
                what: "spring limits range end".into(),
                index: springs.end,
                count: self.spring_ends.len(),
            });
        }
        for s in springs {
            if family.is_none_or(|f| self.spring_family[s] == f) {
                self.spring_limits.push((s, limits));
            }
        }
        Ok(())
    }
}
