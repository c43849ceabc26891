//! Key paths into a scenario's TOML tree, `plant.mismatch.mass-scale[2]`: dot-separated keys,
//! each optionally followed by 1-based `[n]` indices into arrays; reading, writing (creating
//! missing tables) and the `set` / `scale` / `add` application of a value.

use serde::Deserialize;
use toml::Value;

/// One path segment: a key and the (0-based) array indices after it.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Segment {
    key: String,
    indices: Vec<usize>,
}

/// A parsed key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyPath {
    text: String,
    segments: Vec<Segment>,
}

impl std::fmt::Display for KeyPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl KeyPath {
    /// Parses `text`. Keys are letters, digits, `-` and `_`; indices are 1-based integers.
    ///
    /// # Errors
    /// A reason naming the offending part.
    pub fn parse(text: &str) -> Result<KeyPath, String> {
        if text.is_empty() {
            return Err("the path is empty".into());
        }
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if key.is_empty()
                || !key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                return Err(format!(
                    "`{part}` is not a key (letters, digits, `-`, `_`, then optional [n])"
                ));
            }
            let mut indices = Vec::new();
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .filter(|_| rest.starts_with('['))
                    .ok_or_else(|| format!("`{part}`: expected `[n]` after the key"))?;
                let n: usize = rest[1..close]
                    .parse()
                    .ok()
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| format!("`{part}`: index {:?} is not ≥ 1", &rest[1..close]))?;
                indices.push(n - 1);
                rest = &rest[close + 1..];
            }
            segments.push(Segment {
                key: key.to_string(),
                indices,
            });
        }
        Ok(KeyPath {
            text: text.to_string(),
            segments,
        })
    }

    /// The first key (`plant`, `controller`, …).
    pub fn root(&self) -> &str {
        &self.segments[0].key
    }

    /// The path without its first key (for `controller.k1` → `k1`); `None` if it has one key.
    pub fn tail(&self) -> Option<KeyPath> {
        if self.segments.len() < 2 {
            return None;
        }
        let text = self.text.split_once('.').map_or("", |(_, t)| t).to_string();
        Some(KeyPath {
            text,
            segments: self.segments[1..].to_vec(),
        })
    }

    /// The value at this path, if present.
    pub fn get<'a>(&self, table: &'a toml::Table) -> Option<&'a Value> {
        let mut here: Option<&Value> = None;
        let mut current = table;
        for (k, seg) in self.segments.iter().enumerate() {
            let mut v = current.get(&seg.key)?;
            for &i in &seg.indices {
                v = v.as_array()?.get(i)?;
            }
            if k + 1 < self.segments.len() {
                current = v.as_table()?;
            } else {
                here = Some(v);
            }
        }
        here
    }

    /// Writes `value` at this path, creating missing tables (not missing array elements).
    ///
    /// # Errors
    /// A reason when a key on the way holds something that is not a table or an index is out
    /// of range.
    pub fn set(&self, table: &mut toml::Table, value: Value) -> Result<(), String> {
        let mut current = table;
        let last = self.segments.len() - 1;
        for (k, seg) in self.segments.iter().enumerate() {
            if seg.indices.is_empty() && k == last {
                current.insert(seg.key.clone(), value);
                return Ok(());
            }
            if !current.contains_key(&seg.key) {
                if !seg.indices.is_empty() {
                    return Err(format!(
                        "`{}` is not in the scenario, so it has no element [{}]; set the whole \
                         array first (in [set])",
                        seg.key,
                        seg.indices[0] + 1
                    ));
                }
                current.insert(seg.key.clone(), Value::Table(toml::Table::new()));
            }
            let mut v = current.get_mut(&seg.key).ok_or("unreachable")?;
            for &i in &seg.indices {
                let arr = v
                    .as_array_mut()
                    .ok_or_else(|| format!("`{}` is not an array", seg.key))?;
                let len = arr.len();
                v = arr.get_mut(i).ok_or_else(|| {
                    format!("index [{}] is outside `{}` (length {len})", i + 1, seg.key)
                })?;
            }
            if k == last {
                *v = value;
                return Ok(());
            }
            current = v
                .as_table_mut()
                .ok_or_else(|| format!("`{}` is not a table", seg.key))?;
        }
        Ok(())
    }
}

/// How an axis value combines with the value already at its path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApplyMode {
    /// Replace it; a number written onto an array of numbers fills every element.
    #[default]
    Set,
    /// Multiply every number in it.
    Scale,
    /// Add to every number in it.
    Add,
}

impl ApplyMode {
    /// `set`, `scale` or `add`.
    pub fn name(self) -> &'static str {
        match self {
            ApplyMode::Set => "set",
            ApplyMode::Scale => "scale",
            ApplyMode::Add => "add",
        }
    }
}

/// The number in `v` (integer or float).
pub fn as_number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Replaces every number in `v` by `f(number)`, keeping the shape; `None` if `v` holds anything
/// but numbers and arrays of them.
pub fn map_numbers(v: &Value, f: &mut dyn FnMut(f64) -> f64) -> Option<Value> {
    match v {
        Value::Array(a) => a
            .iter()
            .map(|x| map_numbers(x, f))
            .collect::<Option<Vec<_>>>()
            .map(Value::Array),
        other => as_number(other).map(|x| Value::Float(f(x))),
    }
}

/// Number of numbers in `v` (0 if it holds anything else).
pub fn count_numbers(v: &Value) -> usize {
    let mut n = 0;
    match map_numbers(v, &mut |x| {
        n += 1;
        x
    }) {
        Some(_) => n,
        None => 0,
    }
}

/// The 1-based index suffixes (`[2][3]`) of every number in `v`, in order.
pub fn number_suffixes(v: &Value) -> Vec<String> {
    fn walk(v: &Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{prefix}[{}]", i + 1), out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

/// The value at a path after applying `x` with `mode` to `current` (the value there, if any).
///
/// # Errors
/// A reason when `scale`/`add` meet a missing or non-numeric value or `x` is not a number.
pub fn apply(current: Option<&Value>, mode: ApplyMode, x: &Value) -> Result<Value, String> {
    let numeric_current = current.filter(|c| count_numbers(c) > 0);
    match mode {
        ApplyMode::Set => match (numeric_current, as_number(x)) {
            (Some(c @ Value::Array(_)), Some(n)) => {
                Ok(map_numbers(c, &mut |_| n).unwrap_or(x.clone()))
            }
            _ => Ok(x.clone()),
        },
        ApplyMode::Scale | ApplyMode::Add => {
            let n =
                as_number(x).ok_or_else(|| format!("`{}` needs a number, not {x}", mode.name()))?;
            let c = numeric_current.ok_or_else(|| {
                format!(
                    "`{}` needs a number or array of numbers already at the path (put a base \
                     value in [set])",
                    mode.name()
                )
            })?;
            Ok(map_numbers(c, &mut |v| {
                if mode == ApplyMode::Scale {
                    v * n
                } else {
                    v + n
                }
            })
            .unwrap_or_else(|| x.clone()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn paths_parse_read_and_write() {
        let mut t = table("[plant.mismatch]\nmass-scale = [1, 1, 1]\n");
        let p = KeyPath::parse("plant.mismatch.mass-scale[2]").unwrap();
        assert_eq!(p.get(&t), Some(&Value::Integer(1)));
        p.set(&mut t, Value::Float(2.5)).unwrap();
        assert_eq!(
            KeyPath::parse("plant.mismatch.mass-scale").unwrap().get(&t),
            Some(&Value::Array(vec![1.into(), 2.5.into(), 1.into()]))
        );
        // missing tables are created
        KeyPath::parse("plant.payload.mass")
            .unwrap()
            .set(&mut t, 3.0.into())
            .unwrap();
        assert_eq!(t["plant"]["payload"]["mass"].as_float(), Some(3.0));
        // bad paths are named
        for bad in ["", "a..b", "a[0]", "a[x]", "a b", "a[1"] {
            assert!(KeyPath::parse(bad).is_err(), "{bad}");
        }
        let err = KeyPath::parse("plant.mismatch.mass-scale[9]")
            .unwrap()
            .set(&mut t, 1.0.into())
            .unwrap_err();
        assert!(err.contains("[9]") && err.contains("length 3"), "{err}");
        assert_eq!(
            KeyPath::parse("controller.k1")
                .unwrap()
                .tail()
                .unwrap()
                .to_string(),
            "k1"
        );
    }

    #[test]
    fn modes_broadcast_scale_and_add() {
        let arr: Value = Value::Array(vec![1.0.into(), 2.0.into()]);
        assert_eq!(
            apply(Some(&arr), ApplyMode::Set, &Value::Float(7.0)).unwrap(),
            Value::Array(vec![7.0.into(), 7.0.into()])
        );
        assert_eq!(
            apply(Some(&arr), ApplyMode::Scale, &Value::Float(0.5)).unwrap(),
            Value::Array(vec![0.5.into(), 1.0.into()])
        );
        assert_eq!(
            apply(Some(&arr), ApplyMode::Add, &Value::Integer(1)).unwrap(),
            Value::Array(vec![2.0.into(), 3.0.into()])
        );
        assert!(apply(None, ApplyMode::Scale, &Value::Float(2.0)).is_err());
        let nested = Value::Array(vec![Value::Array(vec![0.0.into(), 0.0.into()])]);
        assert_eq!(count_numbers(&nested), 2);
        assert_eq!(number_suffixes(&nested), ["[1][1]", "[1][2]"]);
    }
}
