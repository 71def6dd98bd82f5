//! One pass over an MCAP file, record by record, that keeps everything up to the first damaged or
//! missing record: the reading side of crash-safe logs, shared by `read_log` and `recover`.
use std::collections::BTreeMap;

use mcap::records::{self, Record};

/// A schema as stored: name, encoding, data.
#[derive(Debug, Clone)]
pub(crate) struct SchemaRec {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// What a scan found.
#[derive(Debug, Default)]
pub(crate) struct Scan {
    pub schemas: BTreeMap<u16, SchemaRec>,
    pub channels: BTreeMap<u16, records::Channel>,
    pub metadata: Vec<records::Metadata>,
    /// Messages in file order, each with its header.
    pub messages: Vec<(records::MessageHeader, Vec<u8>)>,
    /// Number of whole chunks read.
    pub chunks: usize,
    /// The file ends with its footer and magic, and nothing was damaged.
    pub complete: bool,
    /// Why the scan stopped early (`None` for a complete file).
    pub problem: Option<String>,
}

impl Scan {
    /// The topic of channel `id`.
    pub fn topic(&self, id: u16) -> Option<&str> {
        self.channels.get(&id).map(|c| c.topic.as_str())
    }
}

/// Scans `bytes`. Only a file that does not start as MCAP is an error; anything after a valid
/// start that is cut off or damaged ends the scan with [`Scan::problem`] set, keeping every whole
/// chunk before it. A chunk is taken whole or not at all.
pub(crate) fn scan(bytes: &[u8]) -> Result<Scan, String> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err("not an MCAP file (bad magic number at the start)".into());
    }
    let mut out = Scan::default();
    let mut footer = false;
    let reader =
        mcap::read::LinearReader::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| e.to_string())?;
    for record in reader {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                // A writer stopped mid-chunk leaves the chunk's length unset (u64::MAX) or the
                // file simply ends inside a record.
                out.problem = Some(format!(
                    "the file ends inside an unfinished record after {} whole chunks ({e})",
                    out.chunks
                ));
                break;
            }
        };
        match record {
            Record::Chunk { header, data } => {
                // Decode the whole chunk before keeping any of it.
                let mut inner = Vec::new();
                let parsed = mcap::read::ChunkReader::new(header, &data).and_then(|r| {
                    for rec in r {
                        inner.push(rec?.into_owned());
                    }
                    Ok(())
                });
                if let Err(e) = parsed {
                    out.problem = Some(format!("damaged chunk: {e}"));
                    break;
                }
                for rec in inner {
                    keep(&mut out, rec);
                }
                out.chunks += 1;
            }
            Record::Footer(_) => footer = true,
            other => keep(&mut out, other),
        }
    }
    if out.problem.is_none() && !(footer && bytes.ends_with(mcap::MAGIC)) {
        out.problem = Some("the file ends before its footer".into());
    }
    out.complete = out.problem.is_none();
    Ok(out)
}

fn keep(out: &mut Scan, record: Record<'_>) {
    match record {
        Record::Schema { header, data } => {
            out.schemas.insert(
                header.id,
                SchemaRec { name: header.name, encoding: header.encoding, data: data.into_owned() },
            );
        }
        Record::Channel(c) => {
            out.channels.insert(c.id, c);
        }
        Record::Message { header, data } => out.messages.push((header, data.into_owned())),
        Record::Metadata(m) => out.metadata.push(m),
        _ => {}
    }
}
