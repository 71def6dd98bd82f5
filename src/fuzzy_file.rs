//! Fuzzy systems as files: `.fll` (fuzzylite) and `.fis` (MATLAB) read and written by extension,
//! with errors that name the file, line and column, and a cached evaluator for many points.
//!
//! ```
//! use rafsmc::fuzzy_file::{self, Format};
//! use rafsmc::core::fuzzy::general::Profile;
//! let fis = "[System]\nName='t'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\n\
//! AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\n\
//! [Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'trimf',[0 0.5 1]\n\n\
//! [Output1]\nName='y'\nRange=[0 1]\nNumMFs=1\nMF1='b':'trimf',[0 0.5 1]\n\n[Rules]\n1, 1 (1) : 1\n";
//! let sys = fuzzy_file::read_text(fis, Format::Fis, "t.fis", Profile::Matlab, None)?.system;
//! let mut ev = fuzzy_file::Evaluator::new(sys);
//! let y = ev.evaluate_many(&[0.5], 1)?; // symmetric triangle clipped at 1: centroid 0.5
//! assert!((y[0] - 0.5).abs() < 1e-12);
//! # Ok::<(), rafsmc::Error>(())
//! ```
use std::path::Path;

use rafsmc_core::fuzzy::general::{fis, fll, FuzzyEngine, Memory, Profile};

use crate::Error;

/// A fuzzy-system file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The FuzzyLite Language, `.fll`.
    Fll,
    /// MATLAB's Fuzzy Logic Toolbox, `.fis`.
    Fis,
}

impl Format {
    /// The format of a path, by its extension (`.fll`, `.fis`, case-insensitive).
    pub fn of(path: &Path) -> Result<Format, Error> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("fll") => Ok(Format::Fll),
            Some("fis") => Ok(Format::Fis),
            _ => Err(Error::Fuzzy {
                path: path.display().to_string(),
                line: 0,
                column: 0,
                message: "unknown fuzzy-system format: the extension must be .fll or .fis".into(),
            }),
        }
    }

    /// The format of that name (`"fll"`, `"fis"`).
    pub fn from_name(name: &str) -> Option<Format> {
        match name {
            "fll" => Some(Format::Fll),
            "fis" => Some(Format::Fis),
            _ => None,
        }
    }
}

/// A system read from a file, with the reader's warnings (`line N: …`).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated system.
    pub system: Box<FuzzyEngine>,
    /// Warnings, e.g. a `.fis` parameter list cut to its function's arity.
    pub warnings: Vec<String>,
}

fn located(path: &str, e: rafsmc_core::Error) -> Error {
    match e {
        rafsmc_core::Error::Syntax { line, column, message } => {
            Error::Fuzzy { path: path.into(), line, column, message }
        }
        other => Error::Fuzzy { path: path.into(), line: 0, column: 0, message: other.to_string() },
    }
}

/// Reads `text` in `format`; `name` is the file named in errors. `resolution` replaces every
/// integral defuzzifier's.
pub fn read_text(
    text: &str,
    format: Format,
    name: &str,
    profile: Profile,
    resolution: Option<u32>,
) -> Result<Loaded, Error> {
    let r = match format {
        Format::Fll => fll::read_with(text, profile, resolution).map(|s| (s, Vec::new())),
        Format::Fis => fis::read_with(text, profile, resolution).map(|r| (r.system, r.warnings)),
    };
    let (system, warnings) = r.map_err(|e| located(name, e))?;
    Ok(Loaded { system: Box::new(system), warnings })
}

/// Reads raw bytes (UTF-8 required: the error names the line and column of the first bad byte).
pub fn read_bytes(
    bytes: &[u8],
    format: Format,
    name: &str,
    profile: Profile,
    resolution: Option<u32>,
) -> Result<Loaded, Error> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let good = &bytes[..e.valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
        let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let column = std::str::from_utf8(&good[start..]).map_or(1, |s| s.chars().count() as u32 + 1);
        Error::Fuzzy { path: name.into(), line, column, message: "the file is not UTF-8 text".into() }
    })?;
    read_text(text, format, name, profile, resolution)
}

/// Reads a `.fll` or `.fis` file (format by extension).
pub fn read_file(path: &Path, profile: Profile, resolution: Option<u32>) -> Result<Loaded, Error> {
    let format = Format::of(path)?;
    let bytes = crate::files::read_bounded(path, Some(crate::files::MAX_TEXT_FILE_BYTES))?;
    read_bytes(&bytes, format, &path.display().to_string(), profile, resolution)
}

/// The system as text in `format`, or an error naming what the format cannot express.
pub fn to_text(system: &FuzzyEngine, format: Format) -> Result<String, Error> {
    let name = match format {
        Format::Fll => "<fll>",
        Format::Fis => "<fis>",
    };
    match format {
        Format::Fll => fll::write(system),
        Format::Fis => fis::write(system),
    }
    .map_err(|e| located(name, e))
}

/// Writes the system to `path` (format by extension).
pub fn write_file(system: &FuzzyEngine, path: &Path) -> Result<(), Error> {
    let text = to_text(system, Format::of(path)?).map_err(|e| match e {
        Error::Fuzzy { message, .. } => {
            Error::Fuzzy { path: path.display().to_string(), line: 0, column: 0, message }
        }
        e => e,
    })?;
    std::fs::write(path, text).map_err(|source| Error::Io { path: path.display().to_string(), source })
}

/// A system with its output-term samples computed once, evaluating rows of inputs as if in
/// order (`lock-previous` sees the previous row, as fuzzylite's `process()` would; a system
/// without it has its rows split over threads, see [`evaluate_rows`]).
#[derive(Debug, Clone)]
pub struct Evaluator {
    system: Box<FuzzyEngine>,
    samples: Vec<f64>,
    memory: Memory,
}

impl Evaluator {
    /// The evaluator of `system` (which must be validated).
    pub fn new(system: Box<FuzzyEngine>) -> Self {
        let mut samples = vec![0.0; system.samples_len()];
        // Cannot fail: the length is the one asked for.
        let _ = system.fill_samples(&mut samples);
        Evaluator { system, samples, memory: Memory::default() }
    }

    /// The system.
    pub fn system(&self) -> &FuzzyEngine {
        &self.system
    }

    /// Forgets the previous outputs (`lock-previous`).
    pub fn reset(&mut self) {
        self.memory.reset();
    }

    /// One evaluation: `outputs` receives one value per output variable.
    pub fn evaluate(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), Error> {
        Ok(self.system.evaluate_with(&mut self.memory, Some(&self.samples), inputs, outputs)?)
    }

    /// Evaluates `x`, row-major with `n_inputs` columns (`n_inputs` must be the system's), and
    /// returns the outputs row-major ([`evaluate_rows`] on rayon's global pool).
    pub fn evaluate_many(&mut self, x: &[f64], n_inputs: usize) -> Result<Vec<f64>, Error> {
        let (ni, no) = (self.system.n_inputs(), self.system.n_outputs());
        if n_inputs != ni || !x.len().is_multiple_of(ni.max(1)) {
            return Err(rafsmc_core::Error::SizeMismatch {
                field: "fuzzy.inputs",
                expected: ni,
                found: n_inputs,
            }
            .into());
        }
        let mut y = vec![0.0; x.len() / ni * no];
        evaluate_rows(&self.system, &self.samples, &mut self.memory, x, &mut y, None)?;
        Ok(y)
    }
}

/// Fewest rows per parallel task of [`evaluate_rows`] (tens of µs of work, against about a µs to
/// hand out a task): a batch of fewer than twice this runs on the calling thread.
const ROWS_PER_TASK: usize = 512;

/// Tasks per thread: pieces smaller than a thread's share, so that a core that runs faster (on a
/// shared machine one core is often slowed by a neighbour) takes more of them instead of waiting
/// for the slower one at the end (measured: with two equal halves, 2 threads ran slower than 1
/// while the second core was busy).
const TASKS_PER_THREAD: usize = 8;

/// Into how many parallel pieces [`evaluate_rows`] splits `rows` rows of `system` on `threads`
/// threads: 1 (the calling thread) for a stateful system, one thread, or fewer than 1024 rows;
/// otherwise up to 8 per thread, of at least 512 rows each.
pub fn pieces(system: &FuzzyEngine, rows: usize, threads: usize) -> usize {
    if system.is_stateful() || threads <= 1 {
        1
    } else {
        (threads * TASKS_PER_THREAD).min(rows / ROWS_PER_TASK).max(1)
    }
}

/// Evaluates rows of inputs (`x`: `n_inputs()` per row; `y`: `n_outputs()` per row) of a
/// validated `system` with its `samples` ([`FuzzyEngine::fill_samples`]). For a system whose
/// rows are independent ([`FuzzyEngine::is_stateful`] false) the rows go out in pieces
/// ([`pieces`] for `threads`; `None`: the current rayon pool's thread count) that the calling
/// thread and the current pool's threads (the global pool, one thread per core, unless called
/// inside `ThreadPool::install`; [`evaluate_rows_in`] names the pool) take in turn. Every row
/// gives the bits of [`FuzzyEngine::evaluate_with`] whatever the thread count or the batch. A stateful system (`lock-previous`) runs its rows in order
/// with `memory`; otherwise `memory` is not used.
pub fn evaluate_rows(
    system: &FuzzyEngine,
    samples: &[f64],
    memory: &mut Memory,
    x: &[f64],
    y: &mut [f64],
    threads: Option<usize>,
) -> Result<(), Error> {
    let rows = system.rows(x.len(), y.len())?;
    let tasks = pieces(system, rows, threads.unwrap_or_else(rayon::current_num_threads));
    share(system, samples, memory, x, y, tasks, |work| {
        rayon::in_place_scope(|s| {
            for _ in 1..rayon::current_num_threads().min(tasks) {
                s.spawn(|_| work());
            }
            work();
        })
    })
}

/// [`evaluate_rows`] on `pool` (its threads, as many pieces as [`pieces`] gives for them), the
/// calling thread working with them.
pub fn evaluate_rows_in(
    pool: &rayon::ThreadPool,
    system: &FuzzyEngine,
    samples: &[f64],
    memory: &mut Memory,
    x: &[f64],
    y: &mut [f64],
) -> Result<(), Error> {
    let rows = system.rows(x.len(), y.len())?;
    let tasks = pieces(system, rows, pool.current_num_threads());
    share(system, samples, memory, x, y, tasks, |work| {
        pool.in_place_scope(|s| {
            for _ in 1..pool.current_num_threads().min(tasks) {
                s.spawn(|_| work());
            }
            work();
        })
    })
}

/// The rows of `x` and `y` (checked against each other by the caller) in `tasks` pieces, taken
/// in turn by whoever is free: the calling thread and the helpers that `scope` starts on a
/// pool, each running `work` until no piece is left. The
/// calling thread starts at once (it is awake; a pool thread may first have to wake, which on a
/// shared machine was seen to cost a millisecond), so the split never runs slower than the
/// calling thread alone would. Every row has the bits of [`FuzzyEngine::evaluate_with`],
/// whoever evaluates it.
fn share(
    system: &FuzzyEngine,
    samples: &[f64],
    memory: &mut Memory,
    x: &[f64],
    y: &mut [f64],
    tasks: usize,
    scope: impl FnOnce(&(dyn Fn() + Sync)),
) -> Result<(), Error> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let (ni, no) = (system.n_inputs(), system.n_outputs());
    let rows = x.len() / ni.max(1);
    // Each piece runs in an AVX2 frame where the CPU has one (the same bits: no FMA contraction).
    let run = |mem: &mut Memory, x: &[f64], y: &mut [f64]| {
        crate::batch::on_best_isa(
            #[inline(always)]
            || system.evaluate_rows(mem, Some(samples), x, y),
        )
    };
    if tasks <= 1 {
        return Ok(run(memory, x, y)?);
    }
    let per = rows.div_ceil(tasks);
    let inputs: Vec<&[f64]> = x.chunks(per * ni).collect();
    let outputs: Vec<Mutex<&mut [f64]>> = y.chunks_mut(per * no).map(Mutex::new).collect();
    let (next, failed) = (AtomicUsize::new(0), Mutex::new(None));
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let (Some(x), Some(y)) = (inputs.get(i), outputs.get(i)) else { break };
        let mut y = y.lock().unwrap_or_else(|e| e.into_inner());
        if let Err(e) = run(&mut Memory::default(), x, &mut y) {
            *failed.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
        }
    };
    scope(&work);
    match failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
