//! One pass over an MCAP file, record by record, that keeps everything up to the first damaged or
//! missing record: the reading side of crash-safe logs, shared by `read_log` and `recover`.
//!
//! Every length, count and size in the file is untrusted. The mcap crate's readers are not used
//! for the framing: its chunk reader has no length limit (a chunk record whose declared length
//! reads `0xFFFF_FFFF` reserved 27 GiB and aborted the process), and its string fields reserve
//! their declared `u32` length before reading. So this scan walks the framing itself (opcode,
//! `u64` length, body), checks every length inside a record against the bytes really there
//! ([`check_lengths`]), and only then hands the record to [`mcap::read::parse_record`], which can
//! then never reserve more than the record holds. A chunk is decompressed by a bounded stream
//! ([`decode_chunk`]): it may not declare more than [`MAX_CHUNK_BYTES`], nor more in all than
//! [`MAX_EXPANSION`] times the file's size plus one chunk, and it never gets more memory than it
//! really decompresses to. Damage anywhere ends the scan at the record that holds it, reported with
//! its byte offset; every whole chunk before it is kept.
use std::collections::BTreeMap;
use std::io::Read;

use mcap::records::{self, op, Record};

/// The most a chunk may declare as its uncompressed size `[bytes]`: 64 MiB, four times the
/// writer's chunk bound (16 MiB, [`super::writer::write_options`]), so any log this library
/// writes is read, and a damaged size is refused before anything is allocated for it.
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// The most the chunks of a file may decompress to, in all, per byte of the file (plus one
/// chunk of [`MAX_CHUNK_BYTES`]). The logs' JSON compresses 4–6× at zstd level 1 (measured in
/// `tests/log_damage.rs`); 64 leaves room for logs of constant values and bounds what a damaged
/// or hostile file can make a reader hold: 64 × its size plus one chunk.
pub const MAX_EXPANSION: u64 = 64;

/// Largest zstd window accepted, as a power of two (16 MiB). The writer's level-1 frames use
/// ≤ 2^19; zstd's own default limit (2^27) would let one damaged frame header claim 128 MiB.
const ZSTD_WINDOW_LOG_MAX: u32 = 24;

/// Opcode byte and `u64` length in front of every record.
const RECORD_HEAD: usize = 9;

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
    /// The byte offset of each of `metadata`'s records, for errors about their content.
    pub metadata_at: Vec<usize>,
    /// Messages in file order, each with its header.
    pub messages: Vec<(records::MessageHeader, Vec<u8>)>,
    /// The byte offset of the record that holds each of `messages` (its chunk, or itself).
    pub message_at: Vec<usize>,
    /// The byte offset of each whole chunk read.
    pub chunk_at: Vec<usize>,
    /// The file ends with its footer and magic, and nothing was damaged.
    pub complete: bool,
    /// Why the scan stopped early (`None` for a complete file), with the byte offset of the
    /// damaged or missing record.
    pub problem: Option<String>,
}

impl Scan {
    /// The topic of channel `id`.
    pub fn topic(&self, id: u16) -> Option<&str> {
        self.channels.get(&id).map(|c| c.topic.as_str())
    }
}

/// One record's framing: its opcode and body, or why it cannot be read (`at` is the record's
/// offset in `bytes`, for the message).
fn next_record(bytes: &[u8], at: usize) -> Result<(u8, &[u8]), String> {
    let rest = &bytes[at..];
    if rest.len() < RECORD_HEAD {
        return Err(format!("cut inside a record's header at byte {at} ({} of 9 bytes)", rest.len()));
    }
    let opcode = rest[0];
    let len = u64::from_le_bytes(rest[1..RECORD_HEAD].try_into().expect("8 bytes"));
    let available = rest.len() - RECORD_HEAD;
    if len > available as u64 {
        return Err(if opcode == op::CHUNK && len == u64::MAX {
            format!("an unfinished chunk at byte {at} (its writer stopped before closing it)")
        } else {
            format!(
                "the record at byte {at} (opcode 0x{opcode:02x}) declares {len} bytes, but only \
                 {available} follow"
            )
        });
    }
    Ok((opcode, &rest[RECORD_HEAD..RECORD_HEAD + len as usize]))
}

/// A cursor over one record's body that checks every length against what is left of it.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn skip(&mut self, n: u64, what: &str) -> Result<(), String> {
        let left = (self.body.len() - self.at) as u64;
        if n > left {
            return Err(format!(
                "{what} of {n} bytes at byte {} of the record, which has {left} left",
                self.at
            ));
        }
        self.at += n as usize;
        Ok(())
    }

    fn bytes<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let start = self.at;
        self.skip(N as u64, what)?;
        Ok(self.body[start..start + N].try_into().expect("N bytes"))
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.bytes(what).map(u32::from_le_bytes)
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(what)?;
        self.skip(u64::from(n), what)
    }

    /// A `u32` byte length, then (key, value) strings filling exactly that many bytes.
    fn string_map(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(what)?;
        let start = self.at;
        self.skip(u64::from(n), what)?;
        let end = self.at;
        self.at = start;
        while self.at < end {
            self.string(what)?;
            self.string(what)?;
        }
        if self.at != end {
            return Err(format!("{what}: its entries run past its length of {n} bytes"));
        }
        Ok(())
    }
}

/// Checks that every string and map length inside a record of the kinds this scan parses fits
/// in the record, so that [`mcap::read::parse_record`] cannot reserve more than the body holds.
fn check_lengths(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut f = Fields { body, at: 0 };
    match opcode {
        op::HEADER => {
            f.string("the profile")?;
            f.string("the library name")
        }
        op::SCHEMA => {
            f.skip(2, "the schema id")?;
            f.string("the schema name")?;
            f.string("the schema encoding")?;
            let n = f.u32("the schema data")?;
            f.skip(u64::from(n), "the schema data")
        }
        op::CHANNEL => {
            f.skip(4, "the channel and schema ids")?;
            f.string("the topic")?;
            f.string("the message encoding")?;
            f.string_map("the channel metadata")
        }
        op::MESSAGE => f.skip(22, "the message header"),
        op::METADATA => {
            f.string("the metadata name")?;
            f.string_map("the metadata map")
        }
        op::CHUNK => {
            f.skip(28, "the chunk header")?;
            f.string("the compression name")?;
            let n = f.bytes("the compressed size").map(u64::from_le_bytes)?;
            f.skip(n, "the compressed data")
        }
        op::FOOTER => f.skip(20, "the footer"),
        op::DATA_END => f.skip(4, "the data-end CRC"),
        _ => Ok(()),
    }
}

/// Parses a record whose lengths [`check_lengths`] has checked.
fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    check_lengths(opcode, body)?;
    mcap::read::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// The records of one chunk, decompressed within `budget` bytes (what the file may still
/// decompress to); `Err` says what is wrong with it.
fn decode_chunk(
    header: &records::ChunkHeader,
    data: &[u8],
    budget: u64,
) -> Result<Vec<Record<'static>>, String> {
    let declared = header.uncompressed_size;
    if declared > MAX_CHUNK_BYTES {
        return Err(format!(
            "it declares {declared} uncompressed bytes, over the limit of {MAX_CHUNK_BYTES} \
             (the writer closes chunks at 16 MiB)"
        ));
    }
    if declared > budget {
        return Err(format!(
            "it declares {declared} uncompressed bytes, more than a file of this size can hold \
             ({MAX_EXPANSION} × its size plus one chunk in all)"
        ));
    }
    let owned;
    let plain: &[u8] = match header.compression.as_str() {
        "" => data,
        "zstd" => {
            let mut d = zstd::stream::read::Decoder::with_buffer(data).map_err(|e| format!("zstd: {e}"))?;
            d.window_log_max(ZSTD_WINDOW_LOG_MAX).map_err(|e| format!("zstd: {e}"))?;
            // Never more than it declares (plus one byte, to see that it would be more).
            let mut out = Vec::with_capacity(declared.min(data.len() as u64 * 8 + 4096) as usize);
            d.take(declared + 1).read_to_end(&mut out).map_err(|e| format!("zstd: {e}"))?;
            owned = out;
            &owned
        }
        other => return Err(format!("unsupported compression {other:?}")),
    };
    if plain.len() as u64 != declared {
        let holds = if plain.len() as u64 > declared {
            format!("more than {declared}")
        } else {
            plain.len().to_string()
        };
        return Err(format!("it decompresses to {holds} bytes, but its header declares {declared}"));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(plain);
        if crc != header.uncompressed_crc {
            return Err(format!("CRC mismatch (stored {:08x}, computed {crc:08x})", header.uncompressed_crc));
        }
    }
    let mut out = Vec::new();
    let mut at = 0;
    while at < plain.len() {
        let (opcode, body) = next_record(plain, at).map_err(|e| format!("{e} of its records"))?;
        match opcode {
            op::SCHEMA | op::CHANNEL | op::MESSAGE => out.push(
                parse(opcode, body)
                    .map_err(|e| format!("the record at byte {at} of its records: {e}"))?
                    .into_owned(),
            ),
            op::CHUNK | op::FOOTER | op::HEADER => {
                return Err(format!(
                    "a record of opcode 0x{opcode:02x} inside it, at byte {at} of its records"
                ))
            }
            _ => {}
        }
        at += RECORD_HEAD + body.len();
    }
    Ok(out)
}

/// Scans `bytes`. Only a file that does not start as MCAP is an error; anything after a valid
/// start that is cut off or damaged ends the scan with [`Scan::problem`] set (naming the byte
/// offset of the record), keeping every whole chunk before it. A chunk is taken whole or not at
/// all.
pub(crate) fn scan(bytes: &[u8]) -> Result<Scan, String> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err("not an MCAP file (bad magic number at the start)".into());
    }
    let mut out = Scan::default();
    let mut footer = false;
    let budget = (bytes.len() as u64).saturating_mul(MAX_EXPANSION).saturating_add(MAX_CHUNK_BYTES);
    let mut decoded = 0u64;
    let mut at = mcap::MAGIC.len();
    while at < bytes.len() {
        let start = at;
        let (opcode, body) = match next_record(bytes, at) {
            Ok(r) => r,
            Err(e) => {
                out.problem = Some(format!("{e}, after {} whole chunks", out.chunk_at.len()));
                break;
            }
        };
        let record = match opcode {
            op::HEADER | op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA | op::CHUNK | op::FOOTER => {
                match parse(opcode, body) {
                    Ok(r) => Some(r),
                    Err(e) => {
                        out.problem =
                            Some(format!("a damaged record at byte {at} (opcode 0x{opcode:02x}): {e}"));
                        break;
                    }
                }
            }
            // Indexes, statistics, attachments, summary offsets and unknown records: not needed
            // to read a run, so never parsed.
            _ => None,
        };
        at += RECORD_HEAD + body.len();
        match record {
            Some(Record::Chunk { header, data }) => match decode_chunk(&header, &data, budget - decoded) {
                Ok(inner) => {
                    decoded += header.uncompressed_size;
                    inner.into_iter().for_each(|r| keep(&mut out, r, start));
                    out.chunk_at.push(start);
                }
                Err(e) => {
                    out.problem = Some(format!("damaged chunk at byte {start}: {e}"));
                    break;
                }
            },
            Some(Record::Footer(_)) => {
                footer = true;
                break;
            }
            Some(Record::Metadata(m)) => {
                out.metadata_at.push(start);
                out.metadata.push(m);
            }
            Some(other) => keep(&mut out, other, start),
            None => {}
        }
    }
    if out.problem.is_none() {
        if !footer {
            out.problem = Some(format!(
                "the file ends at byte {} before its footer, after {} whole chunks",
                bytes.len(),
                out.chunk_at.len()
            ));
        } else if &bytes[at..] != mcap::MAGIC {
            out.problem = Some(format!("no end magic after the footer (byte {at})"));
        }
    }
    out.complete = out.problem.is_none();
    Ok(out)
}

fn keep(out: &mut Scan, record: Record<'_>, at: usize) {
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
        Record::Message { header, data } => {
            out.messages.push((header, data.into_owned()));
            out.message_at.push(at);
        }
        _ => {}
    }
}
