//! `--set KEY=VALUE`: overrides of a parsed scene by dotted path, before it is checked.

use crate::error::{Error, Result};

/// Parses a `--set` value as a TOML value (number, boolean, array, inline table, quoted
/// string), or as a bare string.
fn parse_override_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Applies `KEY=VALUE` overrides to a parsed scene (a TOML table).
pub fn apply_overrides(root: &mut toml::Value, sets: &[String]) -> Result<()> {
    for set in sets {
        let (key, value) = set.split_once('=').ok_or_else(|| Error::Override {
            key: set.clone(),
            msg: "expected KEY=VALUE".into(),
        })?;
        let key = key.trim();
        let err = |msg: String| Error::Override {
            key: key.to_string(),
            msg,
        };
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(err("empty path segment".into()));
        }
        let mut node: &mut toml::Value = &mut *root;
        for (i, part) in parts.iter().enumerate() {
            let last = i + 1 == parts.len();
            node = match node {
                toml::Value::Table(t) => {
                    if last {
                        t.insert(part.to_string(), parse_override_value(value.trim()));
                        break;
                    }
                    if !t.contains_key(*part) && parts[i + 1].parse::<usize>().is_ok() {
                        let list = parts[..=i].join(".");
                        return Err(err(format!(
                            "the scene has no list `{list}` to index; set the whole list (`--set '{list}=[…]'`)"
                        )));
                    }
                    t.entry(part.to_string())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                }
                toml::Value::Array(a) => {
                    let idx: usize = part
                        .parse()
                        .map_err(|_| err(format!("`{part}` indexes a list: use a number")))?;
                    let len = a.len();
                    let slot = a.get_mut(idx).ok_or_else(|| {
                        err(format!(
                            "index {idx} is out of range (the list has {len} items)"
                        ))
                    })?;
                    if last {
                        *slot = parse_override_value(value.trim());
                        break;
                    }
                    slot
                }
                _ => return Err(err(format!("`{}` is not a table", parts[..i].join(".")))),
            };
        }
    }
    Ok(())
}
