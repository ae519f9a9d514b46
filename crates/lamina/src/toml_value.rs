//! Small helpers for reading TOML values (configuration files of every stage).

/// A TOML float or integer as `f64`.
pub(crate) fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `key` of a TOML table as N finite numbers; `Ok(None)` when absent, `Err` with a
/// message naming the key otherwise.
pub(crate) fn array<const N: usize>(t: &toml::Table, key: &str) -> Result<Option<[f64; N]>, String> {
    let bad = || format!("`{key}` must be {N} numbers");
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Array(a)) if a.len() == N => {
            let mut out = [0.0; N];
            for (o, v) in out.iter_mut().zip(a) {
                *o = num(v).filter(|x| x.is_finite()).ok_or_else(bad)?;
            }
            Ok(Some(out))
        }
        Some(_) => Err(bad()),
    }
}
