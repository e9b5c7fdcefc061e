//! `ArmParams::validate`: the physical plausibility rules for an arm parameter set.

use crate::error::ParamError;
use crate::params::{ArmParams, Link};

impl ArmParams {
    /// Check every value; the first violation is returned, naming `origin` and the field.
    ///
    /// Rules: `name` non-empty; `gravity` finite and >= 0; exactly 2 links; per link
    /// `length` finite > 0, `mass` finite > 0, `com` finite in [0, length], `inertia`
    /// finite >= 0, `damping` finite >= 0, and the link must have some inertia about its
    /// own joint (`com > 0` or `inertia > 0`), otherwise the mass matrix is singular.
    pub fn validate(&self, origin: &str) -> Result<(), ParamError> {
        if self.name.trim().is_empty() {
            return Err(ParamError::EmptyName {
                origin: origin.to_string(),
                value: self.name.clone(),
            });
        }
        check(
            origin,
            "gravity",
            self.gravity,
            self.gravity >= 0.0,
            "a finite number >= 0 m/s^2 (it acts along -y; 0 for a horizontal arm)",
        )?;
        if self.link.len() != 2 {
            return Err(ParamError::LinkCount {
                origin: origin.to_string(),
                count: self.link.len(),
            });
        }
        for (n, link) in self.link.iter().enumerate() {
            validate_link(origin, n, link)?;
        }
        Ok(())
    }
}

fn validate_link(origin: &str, n: usize, link: &Link) -> Result<(), ParamError> {
    let field = |name: &str| format!("link[{n}].{name}");
    check(
        origin,
        &field("length"),
        link.length,
        link.length > 0.0,
        "a finite number > 0 m",
    )?;
    check(
        origin,
        &field("mass"),
        link.mass,
        link.mass > 0.0,
        "a finite number > 0 kg",
    )?;
    check(
        origin,
        &field("com"),
        link.com,
        link.com >= 0.0 && link.com <= link.length,
        &format!(
            "a finite number in [0, link[{n}].length = {}] m (distance from the joint to the centre of mass)",
            link.length
        ),
    )?;
    check(
        origin,
        &field("inertia"),
        link.inertia,
        link.inertia >= 0.0,
        "a finite number >= 0 kg m^2 (about the link's centre of mass)",
    )?;
    check(
        origin,
        &field("damping"),
        link.damping,
        link.damping >= 0.0,
        "a finite number >= 0 N m s/rad",
    )?;
    // Inertia about the joint, Ic + m a^2 (SEEDS-SPEC §0.2); det M > 0 needs it > 0 for both links.
    if link.inertia + link.mass * link.com * link.com <= 0.0 {
        return Err(ParamError::OutOfRange {
            origin: origin.to_string(),
            field: field("inertia"),
            value: link.inertia,
            allowed: format!(
                "> 0 kg m^2 when link[{n}].com = 0: the link needs some inertia about its joint, \
                 otherwise the mass matrix is singular"
            ),
        });
    }
    Ok(())
}

/// `ok` must hold and `value` must be finite; otherwise an `OutOfRange` error naming the field.
fn check(origin: &str, field: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            origin: origin.to_string(),
            field: field.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}
