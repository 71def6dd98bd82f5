//! Reading and writing [`Scenario`]s as TOML and JSON. Unknown fields are errors; every scenario
//! read is validated; every error names the field path (`controller.gain_range: …`).
use std::path::Path;

use rafsmc_core::{ControllerConfig, InitialState, ReferenceConfig, Scenario};
use serde::de::DeserializeOwned;

use crate::Error;

/// The sections stored as internally tagged enums (`kind = "…"`). serde buffers such a section
/// before it knows its variant, so an error inside it carries no field path; [`culprit`] finds it.
const TAGGED: [&str; 3] = ["controller", "reference", "initial"];

/// A parsed document (TOML or JSON value) that can be taken apart and deserialised again.
trait Doc: Clone + Sized + serde::de::IntoDeserializer<'static, Self::Error> {
    type Error: serde::de::Error + std::fmt::Display;
    fn entries(&self, key: &str) -> Option<Vec<(String, Self)>>;
    fn table(entries: Vec<(String, Self)>) -> Self;
}

impl Doc for serde_json::Value {
    type Error = serde_json::Error;
    fn entries(&self, key: &str) -> Option<Vec<(String, Self)>> {
        self.get(key)?.as_object().map(|m| m.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
    }
    fn table(entries: Vec<(String, Self)>) -> Self {
        serde_json::Value::Object(entries.into_iter().collect())
    }
}

impl Doc for toml::Value {
    type Error = toml::de::Error;
    fn entries(&self, key: &str) -> Option<Vec<(String, Self)>> {
        self.get(key)?.as_table().map(|m| m.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
    }
    fn table(entries: Vec<(String, Self)>) -> Self {
        toml::Value::Table(entries.into_iter().collect())
    }
}

fn check_section<T: DeserializeOwned, D: Doc>(v: D) -> Result<(), String> {
    T::deserialize(v.into_deserializer()).map(|_| ()).map_err(|e| e.to_string())
}

/// Re-reads each key of a tagged section alone (with its `kind`) to name the key that fails.
/// Every variant field has a default or is reported missing, so a lone key fails only for itself.
fn culprit<D: Doc>(doc: &D, section: &str) -> Option<String> {
    let entries = doc.entries(section)?;
    let tag: Vec<(String, D)> = entries.iter().filter(|(k, _)| k == "kind").cloned().collect();
    for (key, value) in entries.iter().filter(|(k, _)| k != "kind") {
        let mut one = tag.clone();
        one.push((key.clone(), value.clone()));
        let t = D::table(one);
        let r = match section {
            "controller" => check_section::<ControllerConfig, D>(t),
            "reference" => check_section::<ReferenceConfig, D>(t),
            _ => check_section::<InitialState, D>(t),
        };
        if let Err(msg) = r {
            if !msg.starts_with("missing field") {
                return Some(format!("{section}.{key}: {msg}"));
            }
        }
    }
    None
}

fn from_doc<D: Doc>(doc: D, format: &'static str) -> Result<Scenario, Error> {
    from_doc_in(doc, format, Path::new("."))
}

/// Replaces every `file` of the controller's fuzzy systems (`controller.fuzzy`,
/// `controller.gain_tuner`, `controller.slope_tuner`) by the file's text (`fll` or `fis`, by
/// extension), read relative to `base`: a scenario then holds the full definition, and a log of it
/// replays without the file.
pub fn read_fuzzy_files(s: &mut Scenario, base: &Path) -> Result<(), Error> {
    for src in s.controller.fuzzy_sources_mut() {
        if let Some(file) = src.file.take() {
            let path = base.join(&file);
            let format = crate::fuzzy_file::Format::of(&path)?;
            let bytes = crate::files::read_bounded(&path, Some(crate::files::MAX_TEXT_FILE_BYTES))?;
            let text = String::from_utf8(bytes).map_err(|e| Error::Fuzzy {
                path: path.display().to_string(),
                line: 0,
                column: 0,
                message: format!("the file is not UTF-8 text: {e}"),
            })?;
            // Check it here, so an error names the file.
            crate::fuzzy_file::read_text(
                &text,
                format,
                &path.display().to_string(),
                src.profile,
                src.resolution,
            )?;
            match format {
                crate::fuzzy_file::Format::Fll => src.fll = Some(text),
                crate::fuzzy_file::Format::Fis => src.fis = Some(text),
            }
        }
    }
    Ok(())
}

fn from_doc_in<D: Doc>(doc: D, format: &'static str, base: &Path) -> Result<Scenario, Error> {
    let mut s: Scenario = serde_path_to_error::deserialize(doc.clone().into_deserializer()).map_err(|e| {
        let path = e.path().to_string();
        let message =
            TAGGED.iter().find(|s| path == **s).and_then(|s| culprit(&doc, s)).unwrap_or_else(|| {
                if path == "." {
                    e.inner().to_string()
                } else {
                    format!("{path}: {}", e.inner())
                }
            });
        Error::Parse { format, message }
    })?;
    read_fuzzy_files(&mut s, base)?;
    s.validate()?;
    Ok(s)
}

/// Parses a TOML scenario and validates it (fuzzy-system files relative to the working directory).
pub fn from_toml(text: &str) -> Result<Scenario, Error> {
    let table: toml::Table =
        text.parse().map_err(|e: toml::de::Error| Error::Parse { format: "toml", message: e.to_string() })?;
    from_doc(toml::Value::Table(table), "toml")
}

/// Parses a JSON scenario and validates it.
pub fn from_json(text: &str) -> Result<Scenario, Error> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| Error::Parse { format: "json", message: e.to_string() })?;
    from_doc(v, "json")
}

/// Deserialises a scenario from any JSON value (used by the Python binding for error paths).
pub fn from_json_value(v: serde_json::Value) -> Result<Scenario, Error> {
    from_doc(v, "json")
}

/// Reads a scenario file; `.json` is JSON, anything else TOML. Fuzzy-system files it names are
/// read relative to its directory.
pub fn read(path: &Path) -> Result<Scenario, Error> {
    let text = crate::files::read_text(path, Some(crate::files::MAX_TEXT_FILE_BYTES))?;
    read_text(&text, path).map_err(|e| match e {
        // Errors that name their own file (this one, or a fuzzy file it names) stay as they are.
        Error::Io { .. } | Error::Fuzzy { .. } => e,
        other => Error::InFile { path: path.display().to_string(), source: Box::new(other) },
    })
}

fn read_text(text: &str, path: &Path) -> Result<Scenario, Error> {
    let base = path.parent().unwrap_or(Path::new("."));
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        let v: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| Error::Parse { format: "json", message: e.to_string() })?;
        from_doc_in(v, "json", base)
    } else {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| Error::Parse { format: "toml", message: e.to_string() })?;
        from_doc_in(toml::Value::Table(table), "toml", base)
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
