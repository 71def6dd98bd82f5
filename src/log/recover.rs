//! `rafsmc recover IN OUT`: a valid, finished MCAP file from a truncated or damaged one.
//!
//! Everything up to the last whole chunk is copied as it was (schema and channel ids, message
//! headers, metadata), then a summary and footer are written; a `rafsmc.recovered` metadata record
//! says where it came from and what was lost. A complete input is copied the same way.
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::scan::scan;
use super::writer::write_options;
use super::{topics, EPOCH_NS};
use crate::Error;

/// What [`recover`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoverReport {
    /// Messages copied.
    pub messages: usize,
    /// `/arm/state` samples among them.
    pub samples: usize,
    /// Simulated time of the last copied message `[s]` (0 when there is none).
    pub t_last: f64,
    /// Why the input stopped early (`None`: it was complete).
    pub problem: Option<String>,
}

/// Reads `input` as far as it is whole and writes it to `output` as a finished MCAP file.
pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, Error> {
    let in_name = input.display().to_string();
    let out_name = output.display().to_string();
    let bytes = crate::files::read_bounded(input, None)?;
    let found = scan(&bytes).map_err(|message| Error::Log { path: in_name.clone(), message })?;
    let err = |e: mcap::McapError| Error::Log { path: out_name.clone(), message: e.to_string() };
    let file = File::create(output).map_err(|source| Error::Io { path: out_name.clone(), source })?;
    let mut w = write_options().create(BufWriter::new(file)).map_err(err)?;
    for (&id, s) in &found.schemas {
        w.add_schema_with_id(id, &s.name, &s.encoding, &s.data).map_err(err)?;
    }
    for (&id, c) in &found.channels {
        w.add_channel_with_id(id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata).map_err(err)?;
    }
    for m in &found.metadata {
        w.write_metadata(m).map_err(err)?;
    }
    let mut report = RecoverReport { messages: 0, samples: 0, t_last: 0.0, problem: found.problem.clone() };
    for (header, data) in &found.messages {
        if !found.channels.contains_key(&header.channel_id) {
            continue;
        }
        w.write_to_known_channel(header, data).map_err(err)?;
        report.messages += 1;
        if found.topic(header.channel_id) == Some(topics::STATE) {
            report.samples += 1;
        }
        report.t_last = header.log_time.saturating_sub(EPOCH_NS) as f64 * 1e-9;
    }
    let note = BTreeMap::from([
        ("source".to_string(), in_name.clone()),
        ("complete".to_string(), found.complete.to_string()),
        ("problem".to_string(), found.problem.clone().unwrap_or_default()),
        ("t_last".to_string(), report.t_last.to_string()),
        ("messages".to_string(), report.messages.to_string()),
    ]);
    w.write_metadata(&mcap::records::Metadata { name: "rafsmc.recovered".into(), metadata: note })
        .map_err(err)?;
    w.finish().map_err(err)?;
    w.into_inner().flush().map_err(|source| Error::Io { path: out_name, source })?;
    Ok(report)
}
