//! Crash-safe logs (root `log`): a log cut anywhere reads back up to its last whole chunk, a
//! killed `rafsmc run` leaves a readable and replayable log, SIGINT/SIGTERM finish it cleanly, and
//! `rafsmc recover` turns a cut log into a valid MCAP file.
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rafsmc::core::Scenario;
use rafsmc::log::{self, topics, RecordOptions, EPOCH_NS};

const BIN: &str = env!("CARGO_BIN_EXE_rafsmc");

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rafsmc-crash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Every message of a finished file, read by the `mcap` crate's summary-checked reader.
fn assert_valid_mcap(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let n = mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::ValidateChunkCrcs.into())
        .unwrap()
        .inspect(|m| assert!(m.is_ok(), "every message reads: {m:?}"))
        .count();
    assert_eq!(n as u64, summary.stats.unwrap().message_count, "statistics count every message");
    // Every summary offset points at a group of records of its opcode.
    let footer = mcap::read::footer(&bytes).unwrap();
    assert!(footer.summary_offset_start > 0, "summary offsets written");
    let end = bytes.len() - mcap::MAGIC.len() - 29; // footer record: opcode, length, 20 bytes
    let offsets: Vec<_> =
        mcap::read::LinearReader::sans_magic(&bytes[footer.summary_offset_start as usize..end])
            .map(|r| match r.unwrap() {
                mcap::records::Record::SummaryOffset(o) => o,
                other => panic!("not a summary offset: {other:?}"),
            })
            .collect();
    assert!(offsets.len() >= 4, "{} summary groups", offsets.len());
    for o in offsets {
        let group = &bytes[o.group_start as usize..(o.group_start + o.group_length) as usize];
        assert_eq!(group[0], o.group_opcode);
        assert!(mcap::read::LinearReader::sans_magic(group)
            .all(|r| r.is_ok_and(|r| r.opcode() == o.group_opcode)));
    }
    n
}

/// Simulated time covered by the whole chunks of a cut file, from the chunk records themselves
/// (independently of our reader): the largest `message_end_time` of a chunk that reads whole.
fn whole_chunks_end(bytes: &[u8]) -> f64 {
    let mut end = 0u64;
    for r in
        mcap::read::LinearReader::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into()).unwrap()
    {
        match r {
            Ok(mcap::records::Record::Chunk { header, .. }) => end = end.max(header.message_end_time),
            Ok(_) => {}
            Err(_) => break,
        }
    }
    end.saturating_sub(EPOCH_NS) as f64 * 1e-9
}

#[test]
fn a_log_cut_anywhere_reads_back_a_prefix_of_whole_chunks() {
    let mut sc = Scenario::paper("tracking", "rafsmc-k").unwrap();
    sc.sim.duration = 1.2;
    let path = tmp("cut-source.mcap");
    let opts = RecordOptions { log: Some(path.clone()), chunk_seconds: 0.25, ..Default::default() };
    let full = log::run_recorded(&sc, &opts).unwrap().result.trajectory;
    assert_eq!(full.len(), 1201);
    let bytes = std::fs::read(&path).unwrap();
    let mut last = 0;
    let mut seen_partial = 0;
    for k in 1..40 {
        let cut = bytes.len() * k / 40;
        let p = tmp(&format!("cut-{k}.mcap"));
        std::fs::write(&p, &bytes[..cut]).unwrap();
        match log::read_log(&p) {
            Ok(back) => {
                let rec = back.recovery.as_ref().expect("a cut file is reported as recovered");
                let n = back.trajectory.len();
                assert_eq!(rec.samples, n);
                assert!(n >= last, "a longer cut never recovers less ({n} < {last})");
                last = n;
                // The recovered samples are exactly the first n of the run, bit for bit.
                assert_eq!(back.trajectory.t[..], full.t[..n]);
                assert_eq!(back.trajectory.u[..], full.u[..n]);
                assert_eq!(back.transforms.len(), n);
                // At most one chunk (0.25 s = 250 samples, plus the one at the boundary) lost.
                let covered = whole_chunks_end(&bytes[..cut]);
                assert!(
                    n as f64 >= 0.9 * (covered * 1000.0).floor(),
                    "cut {k}: {n} samples, chunks to {covered} s"
                );
                if n > 0 && n < full.len() {
                    seen_partial += 1;
                    assert_eq!(rec.t_last, full.t[n - 1]);
                }
            }
            // Only a cut inside the first records (before the scenario metadata) is an error.
            Err(e) => {
                assert!(cut < 16 * 1024, "cut at {cut} B of {}: {e}", bytes.len());
                assert!(e.to_string().contains("MCAP"), "{e}");
            }
        }
    }
    assert!(seen_partial >= 20, "most cuts fall inside the run ({seen_partial})");
    // The whole file reads as complete.
    assert!(log::read_log(&path).unwrap().recovery.is_none());
}

#[test]
fn chunks_are_bounded_by_simulated_time() {
    let mut sc = Scenario::paper("pick-and-place", "fsmc").unwrap();
    sc.sim.duration = 2.0;
    let path = tmp("chunks.mcap");
    let opts = RecordOptions { log: Some(path.clone()), chunk_seconds: 0.5, ..Default::default() };
    log::run_recorded(&sc, &opts).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for c in &summary.chunk_indexes {
        let span = (c.message_end_time - c.message_start_time) as f64 * 1e-9;
        assert!(span <= 0.5 + 1e-9, "a chunk spans {span} s");
    }
    // Setup (schemas, geometry) + 4 half-seconds + the final state and the end records.
    assert!(summary.chunk_indexes.len() >= 5, "{} chunks", summary.chunk_indexes.len());
    let bad = RecordOptions { log: Some(tmp("never.mcap")), chunk_seconds: 0.0, ..Default::default() };
    let e = log::run_recorded(&sc, &bad).unwrap_err().to_string();
    assert!(e.contains("log.chunk_seconds") && e.contains('0'), "{e}");
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
}

/// Waits for `path` to reach `bytes` (the child is really running and writing), at most 20 s.
fn wait_for_file(path: &Path, bytes: u64) {
    let t0 = Instant::now();
    while std::fs::metadata(path).map_or(0, |m| m.len()) < bytes {
        assert!(t0.elapsed() < Duration::from_secs(20), "{} never grew", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_run_killed_with_sigkill_leaves_a_log_that_reads_and_replays() {
    let path = tmp("killed.mcap");
    let _ = std::fs::remove_file(&path);
    // 600 s of simulated time take far longer than the 2 s before the kill.
    let mut child = spawn(&["run", "--duration", "600", "--log", path.to_str().unwrap()]);
    wait_for_file(&path, 1);
    std::thread::sleep(Duration::from_secs(2));
    child.kill().unwrap(); // SIGKILL: no handler runs, the file is cut wherever the writer was
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was still going when killed");
    let bytes = std::fs::read(&path).unwrap();
    assert!(mcap::Summary::read(&bytes).map_or(true, |s| s.is_none()), "no summary: the file was cut");
    let covered = whole_chunks_end(&bytes);
    assert!(covered >= 1.0, "at least one whole 1 s chunk after 2 s of running ({covered} s)");

    let back = log::read_log(&path).unwrap();
    let rec = back.recovery.clone().expect("reported as recovered");
    let n = back.trajectory.len();
    let before = (covered * 1000.0).floor() + 1.0; // samples at 1 ms up to the last whole chunk
    assert!(n as f64 >= 0.9 * before, "recovered {n} of {before} samples");
    assert!(rec.t_last < 600.0 && rec.t_first == 0.0);
    for (i, w) in back.log_times.windows(2).enumerate() {
        assert_eq!(w[1] - w[0], 1_000_000, "a gap after sample {i}");
    }
    // The recovered prefix replays bit for bit.
    let r = log::replay(&path).unwrap();
    assert_eq!(r.mismatch, None);
    assert_eq!((r.samples, r.prefix_of), (n, Some(600_001)));
    let out = Command::new(BIN).arg("replay").arg(&path).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("truncated log"), "replay says so");

    // `rafsmc recover` writes a valid file with the same samples; it still reads as partial.
    let fixed = tmp("recovered.mcap");
    let out = Command::new(BIN).arg("recover").arg(&path).arg(&fixed).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let messages = assert_valid_mcap(&fixed);
    assert!(messages >= 2 * n);
    let again = log::read_log(&fixed).unwrap();
    assert_eq!(again.trajectory, back.trajectory);
    assert!(again.recovery.unwrap().reason.contains("rafsmc recover"));
    assert_eq!(log::replay(&fixed).unwrap().mismatch, None);
}

fn interrupted_by(signal: &str, code: i32) {
    let path = tmp(&format!("{signal}.mcap"));
    let _ = std::fs::remove_file(&path);
    // Paced at 20× real time, so the 60 s run is surely going when the signal comes.
    let child = spawn(&["run", "--duration", "60", "--rate", "20", "--log", path.to_str().unwrap()]);
    wait_for_file(&path, 1);
    std::thread::sleep(Duration::from_millis(1500));
    let sent = Command::new("kill").args(["-s", &signal[3..]]).arg(child.id().to_string()).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(code), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains(&format!("interrupted by {signal}")));
    // A complete, valid file: summary, CRCs, every message.
    assert_valid_mcap(&path);
    let back = log::read_log(&path).unwrap();
    assert!(back.recovery.is_none());
    let i = back.interrupted.clone().expect("the metrics say the run was interrupted");
    assert_eq!(i.signal, signal);
    assert!(i.t > 1.0 && i.t < 60.0, "stopped at {} s", i.t);
    assert_eq!(*back.trajectory.t.last().unwrap(), i.t);
    assert!(back.metrics.is_some());
    let bytes = std::fs::read(&path).unwrap();
    let last_event: serde_json::Value = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topics::EVENTS)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .last()
        .unwrap();
    assert!(last_event["message"].as_str().unwrap().starts_with(&format!("interrupted by {signal} at t = ")));
    let r = log::replay(&path).unwrap();
    assert_eq!(r.mismatch, None);
    assert_eq!(r.prefix_of, Some(60_001));
}

#[test]
fn sigint_finishes_the_log_and_exits_130() {
    interrupted_by("SIGINT", 130);
}

#[test]
fn sigterm_finishes_the_log_and_exits_143() {
    interrupted_by("SIGTERM", 143);
}

#[test]
fn an_interrupted_reproduce_finishes_the_logs_in_flight() {
    let dir = tmp("reproduce-stopped");
    std::fs::create_dir_all(&dir).unwrap();
    let stop = rafsmc::Interrupt::new();
    let opts = rafsmc::reproduce::Options {
        no_study: true,
        record: true,
        log_dir: Some(dir.clone()),
        interrupt: Some(stop.clone()),
    };
    // Ctrl-C as soon as the first run is done: the run in flight stops, the rest never start.
    let r = rafsmc::reproduce::reproduce(&opts, &|k, _| {
        if k == 1 {
            stop.raise(rafsmc::interrupt::SIGINT);
        }
    });
    assert!(matches!(r, Err(rafsmc::Error::Interrupted { signal: "SIGINT" })), "{r:?}");
    let logs: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    // The finished run, and at most one in flight per worker thread.
    assert!(!logs.is_empty() && logs.len() <= rayon::current_num_threads() + 1, "{} logs", logs.len());
    let mut stopped = 0;
    for p in &logs {
        let back = log::read_log(p).unwrap();
        assert!(back.recovery.is_none(), "{} is a complete file", p.display());
        if back.interrupted.is_some() {
            stopped += 1;
            assert_eq!(log::replay(p).unwrap().mismatch, None);
        }
    }
    assert!(stopped < logs.len(), "the first run finished whole");
}

// ---- Damage: every length in a log is untrusted (issue: a damaged log killed the process) ----

/// A 0.3 s log of the paper's best law in chunks of 0.05 s, and the (offset, opcode, body range)
/// of its top-level records.
fn small_log(name: &str) -> (PathBuf, Vec<u8>, Vec<(usize, u8, std::ops::Range<usize>)>) {
    let mut sc = Scenario::paper("tracking", "rafsmc-k-lambda").unwrap();
    sc.sim.duration = 0.3;
    let path = tmp(name);
    let opts = RecordOptions { log: Some(path.clone()), chunk_seconds: 0.05, ..Default::default() };
    log::run_recorded(&sc, &opts).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let records = small_records(&bytes);
    (path, bytes, records)
}

fn chunks(records: &[(usize, u8, std::ops::Range<usize>)]) -> Vec<(usize, std::ops::Range<usize>)> {
    records.iter().filter(|r| r.1 == 0x06).map(|(at, _, body)| (*at, body.clone())).collect()
}

/// `rafsmc replay FILE` under a 1 GiB address-space cap (prlimit): its exit code and stderr. An
/// allocation of a declared size would abort it (SIGABRT, no exit code).
fn replay_capped(path: &Path) -> (Option<i32>, String) {
    let out = Command::new("prlimit")
        .arg(format!("--as={}", 1u64 << 30))
        .arg("--")
        .arg(BIN)
        .arg("replay")
        .arg(path)
        .output()
        .expect("prlimit (util-linux) runs");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_chunk_that_declares_a_huge_size_is_refused_at_its_offset_and_the_chunks_before_it_read() {
    let (_, bytes, records) = small_log("declares.mcap");
    let chunks = chunks(&records);
    assert!(chunks.len() >= 6, "{} chunks", chunks.len());
    let (at, body) = chunks[3].clone();
    for size in [1u64 << 40, log::MAX_CHUNK_BYTES + 1, u64::MAX] {
        let mut b = bytes.clone();
        b[body.start + 16..body.start + 24].copy_from_slice(&size.to_le_bytes());
        let run = log::read_log_bytes(&b, "declares.mcap").unwrap();
        let rec = run.recovery.expect("read as damaged");
        assert!(rec.reason.contains(&format!("damaged chunk at byte {at}")), "{}", rec.reason);
        // Schemas, then geometry and events, then the first 0.05 s: its 51 samples.
        assert_eq!(rec.chunks, 3, "the three chunks before it are kept");
        assert_eq!(run.trajectory.len(), 51);
        let p = tmp(&format!("declares-{size}.mcap"));
        std::fs::write(&p, &b).unwrap();
        let (code, err) = replay_capped(&p);
        assert_eq!(code, Some(0), "{err}");
        assert!(err.contains("truncated log") && err.contains(&format!("byte {at}")), "{err}");
    }
    // A chunk's own record length set past the end, and to its maximum.
    for len in [(bytes.len() - at) as u64, u64::MAX, u32::MAX as u64] {
        let mut b = bytes.clone();
        b[at + 1..at + 9].copy_from_slice(&len.to_le_bytes());
        let rec = log::read_log_bytes(&b, "len.mcap").unwrap().recovery.expect("damaged");
        assert!(rec.reason.contains(&format!("byte {at}")), "{}", rec.reason);
        assert_eq!(rec.chunks, 3);
    }
}

/// `bytes` with the records of chunk `k` changed by `edit` (decompressed, edited, compressed
/// again, with the chunk's sizes and CRC made to match, so only the record parser can see the
/// damage), and that chunk's offset.
fn repack(bytes: &[u8], k: usize, edit: impl FnOnce(&mut Vec<u8>)) -> (Vec<u8>, usize) {
    let (_, body) = chunks(&small_records(bytes))[k].clone();
    let at = body.start - 9;
    let b = &bytes[body.clone()];
    let clen = u32::from_le_bytes(b[28..32].try_into().unwrap()) as usize;
    assert_eq!(&b[32..32 + clen], b"zstd");
    let data_at = 32 + clen + 8;
    let csize = u64::from_le_bytes(b[32 + clen..data_at].try_into().unwrap()) as usize;
    let mut plain = zstd::decode_all(&b[data_at..data_at + csize]).unwrap();
    edit(&mut plain);
    let packed = zstd::encode_all(&plain[..], 1).unwrap();
    let mut nb = b[..32 + clen].to_vec();
    nb[16..24].copy_from_slice(&(plain.len() as u64).to_le_bytes());
    nb[24..28].copy_from_slice(&crc32fast::hash(&plain).to_le_bytes());
    nb.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    nb.extend_from_slice(&packed);
    nb.extend_from_slice(&b[data_at + csize..]);
    let mut damaged = bytes[..at].to_vec();
    damaged.push(0x06);
    damaged.extend_from_slice(&(nb.len() as u64).to_le_bytes());
    damaged.extend_from_slice(&nb);
    damaged.extend_from_slice(&bytes[body.end..]);
    (damaged, at)
}

/// (offset, opcode, body range) of each top-level record (the end magic is too short for one).
fn small_records(bytes: &[u8]) -> Vec<(usize, u8, std::ops::Range<usize>)> {
    let mut records = Vec::new();
    let mut at = mcap::MAGIC.len();
    while at + 9 <= bytes.len() {
        let n = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        records.push((at, bytes[at], at + 9..at + 9 + n));
        at += 9 + n;
    }
    records
}

#[test]
fn a_string_length_inside_a_chunk_is_checked_before_anything_is_reserved() {
    // The first chunk holds the schemas and channels. Its first schema's name length is set to
    // 0xFFFF_FFFF: mcap's own parser reserves the declared 4 GiB for the string.
    let (_, bytes, _) = small_log("inner.mcap");
    let (damaged, at) = repack(&bytes, 0, |plain| {
        assert_eq!(plain[0], 0x03, "a schema record first");
        plain[9 + 2..9 + 6].copy_from_slice(&u32::MAX.to_le_bytes());
    });
    let err = log::read_log_bytes(&damaged, "inner.mcap").unwrap_err().to_string();
    // The scenario metadata comes after the first chunk: nothing before the damage to read.
    assert!(err.contains("inner.mcap") && err.contains(&format!("damaged chunk at byte {at}")), "{err}");
    assert!(err.contains("the schema name of 4294967295 bytes"), "{err}");
    let p = tmp("inner.mcap");
    std::fs::write(&p, &damaged).unwrap();
    let (code, stderr) = replay_capped(&p);
    assert_eq!(code, Some(2), "an error, not an abort: {stderr}");
    assert!(stderr.contains(&format!("byte {at}")), "{stderr}");
}

#[test]
fn a_message_that_does_not_read_ends_the_run_before_its_chunk() {
    // A data chunk whose first /arm/state message is not JSON, behind a matching CRC.
    let (_, bytes, _) = small_log("message.mcap");
    let (damaged, at) = repack(&bytes, 3, |plain| {
        let i = plain.windows(5).position(|w| w == b"\"q\":[").expect("a state message");
        plain[i + 4] = b'#';
    });
    let run = log::read_log_bytes(&damaged, "message.mcap").unwrap();
    let rec = run.recovery.expect("read as damaged");
    assert!(rec.reason.contains(&format!("a damaged message in the record at byte {at}")), "{}", rec.reason);
    assert_eq!((rec.chunks, run.trajectory.len(), run.log_times.len()), (3, 51, 51));
    assert_eq!(run.transforms.len(), 51, "the damaged chunk's transforms are dropped too");
    assert!(run.metrics.is_none());
    let p = tmp("message.mcap");
    std::fs::write(&p, &damaged).unwrap();
    let r = log::replay(&p).unwrap();
    assert_eq!((r.mismatch, r.samples), (None, 51), "the prefix replays bit for bit");
}

#[test]
fn a_log_decompresses_to_far_less_than_the_expansion_bound() {
    // MAX_EXPANSION bounds what a file may decompress to per byte of it; a real log must sit well
    // inside it (measured 4–6×, constant values compress more).
    let (_, bytes, records) = small_log("ratio.mcap");
    let declared: u64 = chunks(&records)
        .iter()
        .map(|(_, body)| u64::from_le_bytes(bytes[body.start + 16..body.start + 24].try_into().unwrap()))
        .sum();
    let ratio = declared as f64 / bytes.len() as f64;
    assert!(ratio > 1.5 && ratio < log::MAX_EXPANSION as f64 / 4.0, "ratio {ratio}");
}
