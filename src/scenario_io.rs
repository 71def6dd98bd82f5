//! Reading and writing [`Scenario`]s as TOML and JSON. Unknown fields are errors; every scenario
//! read is validated.
use std::path::Path;

use rafsmc_core::Scenario;

use crate::Error;

/// Parses a TOML scenario and validates it.
pub fn from_toml(text: &str) -> Result<Scenario, Error> {
    let s: Scenario =
        toml::from_str(text).map_err(|e| Error::Parse { format: "toml", message: e.to_string() })?;
    s.validate()?;
    Ok(s)
}

/// Parses a JSON scenario and validates it.
pub fn from_json(text: &str) -> Result<Scenario, Error> {
    let s: Scenario =
        serde_json::from_str(text).map_err(|e| Error::Parse { format: "json", message: e.to_string() })?;
    s.validate()?;
    Ok(s)
}

/// Reads a scenario file; `.json` is JSON, anything else TOML.
pub fn read(path: &Path) -> Result<Scenario, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| Error::Io { path: path.display().to_string(), source })?;
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        from_json(&text)
    } else {
        from_toml(&text)
    }
}

/// The scenario as pretty TOML.
pub fn to_toml(s: &Scenario) -> String {
    toml::to_string_pretty(s).expect("a Scenario always serialises to TOML")
}

/// The scenario as JSON.
pub fn to_json(s: &Scenario) -> serde_json::Value {
    serde_json::to_value(s).expect("a Scenario always serialises to JSON")
}
