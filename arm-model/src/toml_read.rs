//! Key-by-key reading of an arm TOML document into `ArmParams`, with errors that name the
//! file and the field (serde alone would say neither which `[[link]]` nor which file).

use toml::{Table, Value};

use crate::error::ParamError;
use crate::params::{ArmParams, Link};

const TOP_KEYS: &str = "name, gravity, link";
const LINK_KEYS: &str = "length, mass, com, inertia, damping";

/// Parse `text` into `ArmParams` without range checks (those are in `validate`).
pub(crate) fn read(text: &str, origin: &str) -> Result<ArmParams, ParamError> {
    let top: Table = text
        .parse()
        .map_err(|e: toml::de::Error| ParamError::Syntax {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
    reject_unknown(origin, &top, "", &["name", "gravity", "link"], TOP_KEYS)?;

    let name = match require(origin, &top, "name", "name", "a string, the arm's name")? {
        Value::String(s) => s.clone(),
        other => return Err(wrong_type(origin, "name", other, "a string")),
    };
    let gravity = number(
        origin,
        &top,
        "gravity",
        "gravity",
        "a number in m/s^2, e.g. gravity = 9.81 or 0.0",
    )?;
    let links = match require(
        origin,
        &top,
        "link",
        "link",
        "two [[link]] tables, shoulder link first",
    )? {
        Value::Array(items) => items,
        other => {
            return Err(wrong_type(
                origin,
                "link",
                other,
                "an array of tables, written as two [[link]] sections",
            ))
        }
    };
    if links.len() != 2 {
        return Err(ParamError::LinkCount {
            origin: origin.to_string(),
            count: links.len(),
        });
    }
    let mut link = Vec::with_capacity(2);
    for (n, item) in links.iter().enumerate() {
        let prefix = format!("link[{n}]");
        let table = match item {
            Value::Table(t) => t,
            other => return Err(wrong_type(origin, &prefix, other, "a [[link]] table")),
        };
        link.push(read_link(origin, table, &prefix)?);
    }
    Ok(ArmParams {
        name,
        gravity,
        link,
    })
}

fn read_link(origin: &str, table: &Table, prefix: &str) -> Result<Link, ParamError> {
    const KEYS: [&str; 5] = ["length", "mass", "com", "inertia", "damping"];
    reject_unknown(origin, table, prefix, &KEYS, LINK_KEYS)?;
    let get = |key: &str, what: &'static str| {
        number(origin, table, key, &format!("{prefix}.{key}"), what)
    };
    Ok(Link {
        length: get("length", "a number in m")?,
        mass: get("mass", "a number in kg")?,
        com: get("com", "a number in m, joint to centre of mass")?,
        inertia: get("inertia", "a number in kg m^2, about the centre of mass")?,
        damping: get("damping", "a number in N m s/rad")?,
    })
}

fn reject_unknown(
    origin: &str,
    table: &Table,
    prefix: &str,
    known: &[&str],
    allowed: &'static str,
) -> Result<(), ParamError> {
    match table.keys().find(|k| !known.contains(&k.as_str())) {
        None => Ok(()),
        Some(key) => Err(ParamError::UnknownKey {
            origin: origin.to_string(),
            field: if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            },
            allowed,
        }),
    }
}

fn require<'t>(
    origin: &str,
    table: &'t Table,
    key: &str,
    field: &str,
    expected: &'static str,
) -> Result<&'t Value, ParamError> {
    table.get(key).ok_or_else(|| ParamError::MissingKey {
        origin: origin.to_string(),
        field: field.to_string(),
        expected,
    })
}

/// A TOML float or integer as f64 (`gravity = 0` is accepted like `gravity = 0.0`).
fn number(
    origin: &str,
    table: &Table,
    key: &str,
    field: &str,
    expected: &'static str,
) -> Result<f64, ParamError> {
    match require(origin, table, key, field, expected)? {
        Value::Float(x) => Ok(*x),
        // Exact for every integer a parameter file plausibly holds (|i| < 2^53).
        Value::Integer(i) => Ok(*i as f64),
        other => Err(wrong_type(origin, field, other, expected)),
    }
}

fn wrong_type(origin: &str, field: &str, found: &Value, expected: &'static str) -> ParamError {
    ParamError::WrongType {
        origin: origin.to_string(),
        field: field.to_string(),
        found: found.type_str(),
        expected,
    }
}
