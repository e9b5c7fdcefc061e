//! Arm parameter sets (`ArmParams`, `Link`): loading from TOML, and the canonical TOML form.
//!
//! File shape (see `scenarios/arms/*.toml`):
//! ```toml
//! name = "suresh"
//! gravity = 9.8        # m/s^2, acts along -y; 0 for a horizontal arm
//! [[link]]             # shoulder link first, then the elbow link
//! length = 0.3         # m
//! mass = 2.8           # kg
//! com = 0.15           # m, from the link's joint to its centre of mass
//! inertia = 0.012      # kg m^2, about the link's own centre of mass
//! damping = 0.3        # N m s/rad, viscous, at this link's joint
//! [[link]]
//! # ...
//! ```
//! Validation rules live in `validate.rs`, the key-by-key reading in `toml_read.rs`.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::ParamError;

/// One rigid link and the joint that drives it (SEEDS-SPEC §0.1 symbols in brackets).
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Joint-to-joint (or joint-to-tip) length l_n, m.
    pub length: f64,
    /// Mass m_n, kg.
    pub mass: f64,
    /// Distance a_n from the link's own joint to its centre of mass, along the link, m.
    pub com: f64,
    /// Inertia Ic_n about the link's centre of mass (axis normal to the plane), kg m^2.
    pub inertia: f64,
    /// Viscous damping at this link's joint, N m s/rad.
    pub damping: f64,
}

/// A complete 2R arm: exactly two links, shoulder first.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Preset name, e.g. "suresh".
    pub name: String,
    /// Gravitational acceleration g >= 0, m/s^2, acting along -y (0 for a horizontal arm).
    pub gravity: f64,
    /// The two links (TOML `[[link]]` array), shoulder link first.
    pub link: Vec<Link>,
}

impl ArmParams {
    /// Parse and validate the TOML text of an arm file; `origin` (usually the file name)
    /// starts every error message.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ArmParams, ParamError> {
        let params = crate::toml_read::read(text, origin)?;
        params.validate(origin)?;
        Ok(params)
    }

    /// Read, parse and validate an arm file.
    pub fn load(path: &Path) -> Result<ArmParams, ParamError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ParamError::Read {
            origin: origin.clone(),
            source,
        })?;
        ArmParams::from_toml_str(&text, &origin)
    }

    /// The canonical TOML form of these parameters. It parses back (with
    /// [`ArmParams::from_toml_str`]) to an identical value: floats are written in Rust's
    /// shortest round-trip form.
    pub fn to_toml_string(&self) -> String {
        let mut out = String::new();
        // `write!` into a String cannot fail; the results are ignored deliberately.
        let _ = writeln!(out, "name = {}", toml::Value::String(self.name.clone()));
        let _ = writeln!(
            out,
            "gravity = {}  # m/s^2, acts along -y; 0 for a horizontal arm",
            toml_float(self.gravity)
        );
        for (n, link) in self.link.iter().enumerate() {
            let which = if n == 0 {
                "shoulder link"
            } else {
                "elbow link"
            };
            let _ = writeln!(out, "\n[[link]]  # {which}");
            let _ = writeln!(out, "length = {}  # m", toml_float(link.length));
            let _ = writeln!(out, "mass = {}  # kg", toml_float(link.mass));
            let _ = writeln!(
                out,
                "com = {}  # m, from the link's joint to its centre of mass",
                toml_float(link.com)
            );
            let _ = writeln!(
                out,
                "inertia = {}  # kg m^2, about the link's own centre of mass",
                toml_float(link.inertia)
            );
            let _ = writeln!(
                out,
                "damping = {}  # N m s/rad, viscous, at this link's joint",
                toml_float(link.damping)
            );
        }
        out
    }
}

/// A TOML float literal that reads back to exactly `x` (Rust's `{:?}` is shortest round-trip;
/// TOML spells the specials `nan`, `inf`, `-inf`).
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x:?}")
    }
}
