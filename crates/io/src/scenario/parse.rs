//! Parsing scenario TOML, `--set` overlays, and loading a scenario by path, built-in name
//! or thesis experiment.

use super::{Scenario, BUILTIN_SCENARIOS};
use crate::LoadError;

/// Parses scenario TOML (errors carry line and column), then applies the overlay of its
/// arm and the `--set key.path=value` overrides.
///
/// A table `[arm."NAME"]` holds values that apply only when `model.name` is `NAME` (after
/// the overrides): the built-in switching cycle keeps the thesis arm's Figure 3.2 setup there,
/// and any other arm runs on the defaults derived for it. Order: the file, the overlay of its
/// arm (merged table by table; a value or an array replaces), then the overrides.
pub fn parse_scenario(text: &str, origin: &str, sets: &[String]) -> Result<Scenario, LoadError> {
    let terr = |message: String| LoadError::Toml {
        path: origin.into(),
        message,
    };
    let mut base: toml::Table = toml::from_str(text).map_err(|e| terr(e.to_string()))?;
    let arms = base.remove("arm");
    if sets.is_empty() && arms.is_none() {
        return from_toml(text).map_err(terr);
    }
    let mut value = base.clone();
    apply_sets(&mut value, sets)?;
    if let Some(arms) = arms {
        let arms = arms.as_table().cloned().ok_or_else(|| LoadError::Field {
            field: "arm".into(),
            value: arms.to_string(),
            expected: "a table of arm overlays, [arm.\"MODEL NAME\"]".into(),
        })?;
        let name = value
            .get("model")
            .and_then(|m| m.get("name"))
            .and_then(|n| n.as_str())
            .unwrap_or_default()
            .to_string();
        if let Some(overlay) = arms.get(&name) {
            let overlay = overlay.as_table().ok_or_else(|| LoadError::Field {
                field: format!("arm.\"{name}\""),
                value: overlay.to_string(),
                expected: "a table of scenario values".into(),
            })?;
            value = base;
            merge(&mut value, overlay);
            apply_sets(&mut value, sets)?;
        }
    }
    let text2 = toml::to_string(&value).map_err(|e| terr(e.to_string()))?;
    let after = if sets.is_empty() { "" } else { "after --set: " };
    from_toml(&text2).map_err(|e| terr(format!("{after}{e}")))
}

/// `overlay` into `base`: tables merge key by key, anything else replaces.
fn merge(base: &mut toml::Table, overlay: &toml::Table) {
    for (k, v) in overlay {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Applies `--set key.path=value` overrides to `value`.
fn apply_sets(value: &mut toml::Table, sets: &[String]) -> Result<(), LoadError> {
    for s in sets {
        let (path, raw) = s.split_once('=').ok_or_else(|| LoadError::Field {
            field: "--set".into(),
            value: s.clone(),
            expected: "key.path=value, e.g. controller.lambda=[12, 12, 12]".into(),
        })?;
        let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v").expect("key v"),
            Err(_) => toml::Value::String(raw.to_string()),
        };
        let keys: Vec<&str> = path.trim().split('.').collect();
        let mut table = &mut *value;
        for (k, key) in keys.iter().enumerate() {
            if k + 1 == keys.len() {
                table.insert(key.to_string(), parsed.clone());
            } else {
                let entry = table
                    .entry(key.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table = entry.as_table_mut().ok_or_else(|| LoadError::Field {
                    field: format!("--set {path}"),
                    value: key.to_string(),
                    expected: "a path through tables (this key holds a value)".into(),
                })?;
            }
        }
    }
    Ok(())
}

/// A scenario from TOML, an error naming the key path where the file's value was refused
/// (`sensors.kind: ... unknown variant`), besides TOML's line and column.
fn from_toml(text: &str) -> Result<Scenario, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| e.to_string())?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.inner().to_string();
        // The controller's table names its own key paths (`controller.adaptive.law`).
        if path == "." || inner.contains(&path) {
            inner
        } else {
            format!("{path}: {inner}")
        }
    })
}

/// Loads a scenario from a `.toml` path or a built-in name.
pub fn load_scenario(spec: &str, sets: &[String]) -> Result<Scenario, LoadError> {
    if spec.to_ascii_lowercase().ends_with(".toml") {
        let text = std::fs::read_to_string(spec).map_err(|e| LoadError::Io {
            path: spec.into(),
            source: e,
        })?;
        return parse_scenario(&text, spec, sets);
    }
    if let Some((e, variant)) = crate::thesis_experiments::find(spec) {
        // A thesis experiment: its built-in with the experiment's and the variant's settings
        // (then the caller's), named after the experiment.
        let mut all = e.sets(variant, &[]);
        all.push(format!("name=\"{}-{}\"", e.id, variant.name()));
        all.extend(sets.iter().cloned());
        return load_scenario(e.scenario, &all);
    }
    match BUILTIN_SCENARIOS.iter().find(|b| b.0 == spec) {
        Some(b) => parse_scenario(b.2, &format!("built-in scenario '{}'", b.0), sets),
        None => Err(LoadError::Field {
            field: "scenario".into(),
            value: format!("'{spec}'"),
            expected: format!(
                "a .toml file, a built-in ({}) or a thesis experiment ({}, each also as ID/faithful)",
                BUILTIN_SCENARIOS
                    .iter()
                    .map(|b| b.0)
                    .collect::<Vec<_>>()
                    .join(", "),
                crate::thesis_experiments::THESIS_EXPERIMENTS
                    .iter()
                    .map(|e| e.id)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}
