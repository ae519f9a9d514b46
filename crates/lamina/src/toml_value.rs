//! Small helpers for reading TOML values (configuration files of every stage).

/// A TOML float or integer as `f64`.
pub(crate) fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}
