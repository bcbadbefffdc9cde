//! Parsing scenario TOML, `--set` overlays, and loading a scenario by path, built-in name
//! or thesis experiment.

use super::{Scenario, BUILTIN_SCENARIOS};
use crate::LoadError;

/// Parses scenario TOML (errors carry line and column), then applies `--set key.path=value`
/// overrides.
pub fn parse_scenario(text: &str, origin: &str, sets: &[String]) -> Result<Scenario, LoadError> {
    let terr = |message: String| LoadError::Toml {
        path: origin.into(),
        message,
    };
    let direct: Scenario = from_toml(text).map_err(terr)?;
    if sets.is_empty() {
        return Ok(direct);
    }
    let mut value: toml::Table = toml::from_str(text).map_err(|e| terr(e.to_string()))?;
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
        let mut table = &mut value;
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
    let text2 = toml::to_string(&value).map_err(|e| terr(e.to_string()))?;
    from_toml(&text2).map_err(|e| terr(format!("after --set: {e}")))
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
