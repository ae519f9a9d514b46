//! serde field adapters for lamina's TOML files (pipeline, scene, gripper, hand-eye):
//! each accepts what a person writes (an integer where a number is meant) and refuses
//! the rest with a message that reads after the key — "must be 2 numbers" — which
//! `Error::toml` turns into "file: line N: `key` must be 2 numbers".
//!
//! Only deserialisation helpers live here: no file is read, no stage is known.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

/// A TOML float or integer as `f64`.
fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn numbers_of<const N: usize>(v: &toml::Value, finite: bool) -> Option<[f64; N]> {
    let toml::Value::Array(a) = v else { return None };
    if a.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(a) {
        *o = num(v).filter(|x| !x.is_nan() && (!finite || x.is_finite()))?;
    }
    Some(out)
}

/// A number (not NaN; ±∞ allowed, e.g. open passthrough limits).
pub(crate) fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = toml::Value::deserialize(d)?;
    num(&v)
        .filter(|x| !x.is_nan())
        .ok_or_else(|| D::Error::custom("must be a number"))
}

/// An optional finite number.
pub(crate) fn opt_finite<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = toml::Value::deserialize(d)?;
    match num(&v) {
        Some(x) if x.is_finite() => Ok(Some(x)),
        _ => Err(D::Error::custom(format!("must be a finite number, found {v}"))),
    }
}

/// A whole number ≥ 0.
pub(crate) fn whole<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    match toml::Value::deserialize(d)? {
        toml::Value::Integer(i) if i >= 0 => usize::try_from(i).map_err(|_| D::Error::custom("is too large")),
        _ => Err(D::Error::custom("must be a whole number ≥ 0")),
    }
}

/// Exactly N numbers (not NaN).
pub(crate) fn numbers<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = toml::Value::deserialize(d)?;
    numbers_of::<N>(&v, false).ok_or_else(|| D::Error::custom(format!("must be {N} numbers")))
}

/// Optionally, exactly N finite numbers.
pub(crate) fn opt_finite_numbers<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    let v = toml::Value::deserialize(d)?;
    numbers_of::<N>(&v, true)
        .map(Some)
        .ok_or_else(|| D::Error::custom(format!("must be {N} numbers")))
}

/// One number for all three axes, or three.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum OneOrThree {
    One(f64),
    Three([f64; 3]),
}

impl OneOrThree {
    pub fn xyz(self) -> [f64; 3] {
        match self {
            OneOrThree::One(x) => [x; 3],
            OneOrThree::Three(v) => v,
        }
    }
}

impl<'de> Deserialize<'de> for OneOrThree {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        if let Some(x) = num(&v).filter(|x| !x.is_nan()) {
            return Ok(OneOrThree::One(x));
        }
        numbers_of::<3>(&v, false)
            .map(OneOrThree::Three)
            .ok_or_else(|| D::Error::custom("must be a number or 3 numbers"))
    }
}
