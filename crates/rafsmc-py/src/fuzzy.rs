//! `rafsmc_rs.FuzzySystem`: the paper's three fuzzy systems, or any system read from a `.fll` /
//! `.fis` file or text (the general engine).
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods, ToPyArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafsmc::fuzzy_file::{self, Format, Loaded};
use rafsmc_core::fuzzy::general::{FuzzyEngine, Memory, Profile};
use rafsmc_core::fuzzy::{PaperSystem, SlopeRule};

use crate::convert::to_py;
use crate::error::BindingError;

enum Inner {
    /// The two-input 7×7 center-average form (the paper's constructors, `from_dict`).
    Paper(PaperSystem),
    /// A general system and its output-term samples.
    General { system: Box<FuzzyEngine>, samples: Vec<f64> },
}

/// A fuzzy system: the paper's (7×7, center average) or any Mamdani / Takagi–Sugeno system read
/// from a `.fll` or `.fis` file.
#[pyclass(name = "FuzzySystem", module = "rafsmc_rs", frozen)]
pub struct PyFuzzySystem {
    inner: Inner,
    /// The copy of the inputs and the outputs of the last `evaluate_many`, kept for the next
    /// one. A batch of 20 000 rows is 0.5 MB of fresh memory each call otherwise, which the C
    /// allocator maps anew (more than its thresholds), so every page was a page fault as the
    /// rows were written, in both threads: measured ~10 % of a one-thread call and half of a
    /// two-thread one. (`try_lock`: a call while another holds them uses fresh buffers; buffers
    /// of more than 2^20 values, 8 MiB, are not kept.)
    buffers: std::sync::Mutex<(Vec<f64>, Vec<f64>)>,
}

fn profile_of(name: &str) -> PyResult<Profile> {
    Profile::from_name(name).map_err(|e| BindingError::from(e).into())
}

fn general(py: Python<'_>, loaded: Loaded) -> PyResult<PyFuzzySystem> {
    if !loaded.warnings.is_empty() {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        for w in &loaded.warnings {
            PyErr::warn(py, &category, &std::ffi::CString::new(w.as_str()).unwrap_or_default(), 1)?;
        }
    }
    Ok(PyFuzzySystem::from_engine(loaded.system))
}

fn resolution_of(r: Option<i64>) -> PyResult<Option<u32>> {
    match r {
        None => Ok(None),
        Some(r) if (1..=1_000_000).contains(&r) => Ok(Some(r as u32)),
        Some(r) => Err(PyValueError::new_err(format!("resolution = {r}: must be in 1..=1000000"))),
    }
}

impl PyFuzzySystem {
    fn of(inner: Inner) -> Self {
        PyFuzzySystem { inner, buffers: Default::default() }
    }

    fn from_engine(system: Box<FuzzyEngine>) -> Self {
        let mut samples = vec![0.0; system.samples_len()];
        let _ = system.fill_samples(&mut samples);
        PyFuzzySystem::of(Inner::General { system, samples })
    }

    /// `f` of the general form (the paper's systems converted first).
    fn with_engine<R>(&self, f: impl FnOnce(&FuzzyEngine) -> R) -> PyResult<R> {
        match &self.inner {
            Inner::General { system, .. } => Ok(f(system)),
            Inner::Paper(p) => {
                let g = Box::new(
                    FuzzyEngine::from_two_input("rafsmc", p, Profile::Fuzzylite)
                        .map_err(BindingError::from)?,
                );
                Ok(f(&g))
            }
        }
    }

    fn shape(&self) -> (usize, usize) {
        match &self.inner {
            Inner::Paper(_) => (2, 1),
            Inner::General { system, .. } => (system.n_inputs(), system.n_outputs()),
        }
    }

    /// The outputs of rows of `x` (`ni` per row), on `pool` when given (a general system without
    /// `lock-previous` splits its rows over it; the bits do not depend on the split).
    fn rows(&self, x: &[f64], ni: usize, pool: Option<&rayon::ThreadPool>) -> Result<Vec<f64>, BindingError> {
        let mut y = Vec::new();
        self.rows_into(x, ni, pool, &mut y)?;
        Ok(y)
    }

    /// [`rows`](Self::rows) into `y` (resized to fit; its memory reused).
    fn rows_into(
        &self,
        x: &[f64],
        ni: usize,
        pool: Option<&rayon::ThreadPool>,
        y: &mut Vec<f64>,
    ) -> Result<(), BindingError> {
        y.clear();
        match &self.inner {
            Inner::Paper(p) => y.extend(x.chunks_exact(2).map(|r| p.evaluate(r[0], r[1]))),
            Inner::General { system, samples } => {
                let no = system.n_outputs();
                y.resize(x.len() / ni.max(1) * no, 0.0);
                let mut mem = Memory::default();
                // Use the pool only when the rows will be split (the calling thread works too).
                let rows = x.len() / ni.max(1);
                match pool {
                    Some(p) if fuzzy_file::pieces(system, rows, p.current_num_threads()) > 1 => {
                        fuzzy_file::evaluate_rows_in(p, system, samples, &mut mem, x, y)?;
                        linger(p);
                    }
                    _ => fuzzy_file::evaluate_rows(system, samples, &mut mem, x, y, Some(1))?,
                }
            }
        }
        Ok(())
    }

    /// `f(x, y)` with the kept buffers ([`buffers`](Self::buffers)) when they are free, else
    /// fresh ones (`f` clears or resizes them; their memory stays for the next call).
    fn with_buffers<R>(&self, f: impl FnOnce(&mut Vec<f64>, &mut Vec<f64>) -> R) -> R {
        // (A buffer larger than this is let go after the call rather than held by the system.)
        const KEEP: usize = 1 << 20;
        match self.buffers.try_lock() {
            Ok(mut b) => {
                let (x, y) = &mut *b;
                let r = f(x, y);
                for v in [x, y] {
                    if v.capacity() > KEEP {
                        *v = Vec::new();
                    }
                }
                r
            }
            Err(_) => f(&mut Vec::new(), &mut Vec::new()),
        }
    }
}

/// How long one worker of `pool` stays awake after a split evaluation, taking any work the pool
/// is given meanwhile (as OpenMP's workers spin for a while before they sleep): a worker that
/// went to sleep was seen to take up to a millisecond to wake on this 2-vCPU machine, so calls
/// that come one after another ran on one thread as often as on two (measured: 2-thread calls of
/// 20 000 tipper rows at 54–118 ns per row, bimodal, against 52–74 with it). It costs at most
/// this much of one core's time per call, never the caller's time.
const LINGER: std::time::Duration = std::time::Duration::from_millis(2);

/// Keeps one worker of `pool` awake for [`LINGER`] (one at a time: a call while one lingers
/// starts no other).
fn linger(pool: &rayon::ThreadPool) {
    use std::sync::atomic::{AtomicU32, Ordering};
    // The pid of the process whose worker lingers, 0 for none: a child made by `fork` while its
    // parent's worker lingered sees another pid, and lingers its own.
    static LINGERING: AtomicU32 = AtomicU32::new(0);
    let pid = std::process::id();
    let now = LINGERING.load(Ordering::Acquire);
    if now == pid || LINGERING.compare_exchange(now, pid, Ordering::AcqRel, Ordering::Relaxed).is_err() {
        return;
    }
    pool.spawn(|| {
        let start = std::time::Instant::now();
        while start.elapsed() < LINGER {
            if rayon::yield_now() != Some(rayon::Yield::Executed) {
                std::hint::spin_loop();
            }
        }
        LINGERING.store(0, Ordering::Release);
    });
}

/// A read-only borrow of `a` (an error, not a panic, if it is borrowed mutably elsewhere).
fn borrowed<'py>(
    a: &Bound<'py, PyArrayDyn<f64>>,
    name: &str,
) -> PyResult<numpy::PyReadonlyArrayDyn<'py, f64>> {
    a.try_readonly().map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

fn as_f64_array<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = py.import("numpy")?;
    np.call_method1("ascontiguousarray", (x, "float64"))
        .map_err(|_| PyTypeError::new_err(format!("{name} must be an array of floats")))?
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be an array of floats")))
}

#[pymethods]
impl PyFuzzySystem {
    /// The FSMC of Table 1 on normalised inputs s/Ns, ṡ/Nṡ ∈ [−1, 1]; output in [−1, 1].
    #[staticmethod]
    fn fsmc() -> Self {
        PyFuzzySystem::of(Inner::Paper(PaperSystem::fsmc()))
    }

    /// The gain supervisor: inputs e [rad], ė [rad/s] on ±0.05, output K ∈ [kmin, kmax].
    #[staticmethod]
    fn gain_tuner(kmin: f64, kmax: f64) -> PyResult<Self> {
        Ok(PyFuzzySystem::of(Inner::Paper(PaperSystem::gain_tuner(kmin, kmax).map_err(BindingError::from)?)))
    }

    /// The slope supervisor: output Λ ∈ [lmin, lmax]; rule "shrink" (default) or "grow".
    #[staticmethod]
    #[pyo3(signature = (lmin, lmax, rule = "shrink"))]
    fn slope_tuner(lmin: f64, lmax: f64, rule: &str) -> PyResult<Self> {
        let rule = SlopeRule::from_name(rule).map_err(BindingError::from)?;
        Ok(PyFuzzySystem::of(Inner::Paper(
            PaperSystem::slope_tuner(lmin, lmax, rule).map_err(BindingError::from)?,
        )))
    }

    /// A system read from a `.fll` or `.fis` file (format by extension). `profile` is
    /// "fuzzylite" (default) or "matlab"; `resolution` replaces every integral defuzzifier's.
    /// A `.fis` parameter list longer than its function's arity is cut with a `UserWarning`.
    #[staticmethod]
    #[pyo3(signature = (path, *, profile = "fuzzylite", resolution = None))]
    fn from_file(
        py: Python<'_>,
        path: std::path::PathBuf,
        profile: &str,
        resolution: Option<i64>,
    ) -> PyResult<Self> {
        let (p, r) = (profile_of(profile)?, resolution_of(resolution)?);
        let loaded = py.detach(|| fuzzy_file::read_file(&path, p, r)).map_err(BindingError::from)?;
        general(py, loaded)
    }

    /// A system from `.fis` text.
    #[staticmethod]
    #[pyo3(signature = (text, *, profile = "fuzzylite", resolution = None))]
    fn from_fis(py: Python<'_>, text: &str, profile: &str, resolution: Option<i64>) -> PyResult<Self> {
        let (p, r) = (profile_of(profile)?, resolution_of(resolution)?);
        let loaded = fuzzy_file::read_text(text, Format::Fis, "<fis>", p, r).map_err(BindingError::from)?;
        general(py, loaded)
    }

    /// A system from `.fll` text.
    #[staticmethod]
    #[pyo3(signature = (text, *, profile = "fuzzylite", resolution = None))]
    fn from_fll(py: Python<'_>, text: &str, profile: &str, resolution: Option<i64>) -> PyResult<Self> {
        let (p, r) = (profile_of(profile)?, resolution_of(resolution)?);
        let loaded = fuzzy_file::read_text(text, Format::Fll, "<fll>", p, r).map_err(BindingError::from)?;
        general(py, loaded)
    }

    /// The system as `.fll` text (the paper's systems too).
    fn to_fll(&self) -> PyResult<String> {
        Ok(self.with_engine(|g| fuzzy_file::to_text(g, Format::Fll))?.map_err(BindingError::from)?)
    }

    /// The system as `.fis` text; ValueError names what `.fis` cannot express.
    fn to_fis(&self) -> PyResult<String> {
        Ok(self.with_engine(|g| fuzzy_file::to_text(g, Format::Fis))?.map_err(BindingError::from)?)
    }

    /// "fuzzylite" or "matlab" (the paper's systems: "paper", the fast path).
    #[getter]
    fn profile(&self) -> &'static str {
        match &self.inner {
            Inner::Paper(_) => "paper",
            Inner::General { system, .. } => system.profile().name(),
        }
    }

    /// The input variables' names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        match &self.inner {
            Inner::Paper(_) => vec!["x1".into(), "x2".into()],
            Inner::General { system, .. } => system.inputs().iter().map(|v| v.name.to_string()).collect(),
        }
    }

    /// The output variables' names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        match &self.inner {
            Inner::Paper(_) => vec!["y".into()],
            Inner::General { system, .. } => system.outputs().iter().map(|v| v.name.to_string()).collect(),
        }
    }

    /// A system from its dict form (see `to_dict()`): the paper's table form, or
    /// `{"fll": text}` / `{"fis": text}` with an optional `"profile"`.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(dict) = d.cast::<PyDict>() {
            for (key, format) in [("fll", Format::Fll), ("fis", Format::Fis)] {
                if let Some(text) = dict.get_item(key)? {
                    let text: String = text.extract()?;
                    let profile: String = match dict.get_item("profile")? {
                        Some(p) => p.extract()?,
                        None => "fuzzylite".into(),
                    };
                    let loaded = fuzzy_file::read_text(
                        &text,
                        format,
                        &format!("<{key}>"),
                        profile_of(&profile)?,
                        None,
                    )
                    .map_err(BindingError::from)?;
                    return general(py, loaded);
                }
            }
        }
        let fis: PaperSystem = crate::convert::depythonize_at(d, "fuzzy")?;
        Ok(PyFuzzySystem::of(Inner::Paper(fis)))
    }

    /// The definition as a dict: the paper's form (variables, table, t-norm, defuzzifier,
    /// default), or `{"fll": text, "profile": name}` for a general system.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.inner {
            Inner::Paper(p) => to_py(py, p),
            Inner::General { system, .. } => {
                let d = PyDict::new(py);
                d.set_item("fll", fuzzy_file::to_text(system, Format::Fll).map_err(BindingError::from)?)?;
                d.set_item("profile", system.profile().name())?;
                Ok(d.into_any())
            }
        }
    }

    /// The crisp output at the inputs `(x1, x2, …)`: a float for one output, a tuple for several.
    /// NaN inputs raise ValueError.
    #[pyo3(signature = (*x))]
    fn evaluate<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        let (ni, no) = self.shape();
        if x.len() != ni {
            return Err(PyValueError::new_err(format!(
                "evaluate takes {ni} inputs ({:?}), got {}",
                self.inputs(),
                x.len()
            )));
        }
        for (i, v) in x.iter().enumerate() {
            if v.is_nan() {
                return Err(PyValueError::new_err(format!(
                    "input {} ({}) = nan: fuzzy input must not be NaN",
                    i,
                    self.inputs()[i]
                )));
            }
        }
        let y = self.rows(&x, ni, None)?;
        if no == 1 {
            Ok(y[0].into_pyobject(py)?.into_any())
        } else {
            Ok(pyo3::types::PyTuple::new(py, y)?.into_any())
        }
    }

    /// Many evaluations, the GIL released. `evaluate_many(x)`: `x` of shape `(N, n_inputs)` gives
    /// `(N, n_outputs)`, rows in order (so `lock-previous` sees the row before). The two-array form
    /// `evaluate_many(x1, x2)` (two-input, one-output systems) returns an array of their common shape.
    /// NaN inputs give the output's empty value (its default). A general system without
    /// `lock-previous` splits the rows over `threads` threads (0: one per CPU) once there are
    /// 1024 or more, in pieces of at least 512 rows that the threads share out as they finish;
    /// the results do not depend on `threads`. After such a split one worker stays awake for
    /// 2 ms (taking any work given meanwhile), so that the next call finds it awake. A common
    /// system (see the README) goes through its rows eight at a time, with the same bits.
    #[pyo3(signature = (x1, x2 = None, *, threads = 0))]
    fn evaluate_many<'py>(
        &self,
        py: Python<'py>,
        x1: &Bound<'py, PyAny>,
        x2: Option<&Bound<'py, PyAny>>,
        threads: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (ni, no) = self.shape();
        let pool =
            crate::simulation::thread_pool(threads).map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
        match x2 {
            Some(x2) => {
                if (ni, no) != (2, 1) {
                    return Err(PyValueError::new_err(format!(
                        "the two-array form needs a two-input, one-output system; this one has {ni} inputs and {no} outputs: pass one (N, {ni}) array"
                    )));
                }
                let a = as_f64_array(py, x1, "x1")?;
                let b = as_f64_array(py, x2, "x2")?;
                if a.shape() != b.shape() {
                    return Err(PyValueError::new_err(format!(
                        "x1 and x2 must have the same shape, got {:?} and {:?}",
                        a.shape(),
                        b.shape()
                    )));
                }
                let shape = a.shape().to_vec();
                let (va, vb) = (borrowed(&a, "x1")?, borrowed(&b, "x2")?);
                let (va, vb) = (va.as_slice()?, vb.as_slice()?);
                self.with_buffers(|x, y| {
                    // The rows, copied (interleaved) under the GIL.
                    x.clear();
                    x.extend(va.iter().zip(vb).flat_map(|(&p, &q)| [p, q]));
                    py.detach(|| self.rows_into(x, 2, Some(&pool), y))?;
                    y.to_pyarray(py).reshape(shape)
                })
            }
            None => {
                let a = as_f64_array(py, x1, "x")?;
                let shape = a.shape().to_vec();
                let rows = match shape.as_slice() {
                    [n, k] if *k == ni => *n,
                    [n] if ni == 1 => *n,
                    _ => {
                        return Err(PyValueError::new_err(format!(
                            "x must have shape (N, {ni}) for inputs {:?}, got {shape:?}",
                            self.inputs()
                        )))
                    }
                };
                let a = borrowed(&a, "x")?;
                let a = a.as_slice()?;
                self.with_buffers(|x, y| {
                    // The rows, copied under the GIL.
                    x.clear();
                    x.extend_from_slice(a);
                    py.detach(|| self.rows_into(x, ni, Some(&pool), y))?;
                    y.to_pyarray(py).reshape(vec![rows, no])
                })
            }
        }
    }

    /// The control surface over two inputs on an `n1 × n2` grid spanning their ranges:
    /// `(x1, x2, y)` with `y[j, i] = f(x1[i], x2[j])`, shape `(n2, n1)`. `inputs` picks the two
    /// inputs (indices or names, default the first two), `output` the output; the other inputs
    /// are held at `fixed` (a dict name → value; default the middle of their range).
    #[pyo3(signature = (n1 = 41, n2 = 41, *, inputs = None, output = None, fixed = None))]
    #[allow(clippy::type_complexity)]
    fn surface<'py>(
        &self,
        py: Python<'py>,
        n1: usize,
        n2: usize,
        inputs: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
        output: Option<Bound<'py, PyAny>>,
        fixed: Option<Bound<'py, PyDict>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
        if let Inner::Paper(p) = &self.inner {
            if inputs.is_none() && output.is_none() && fixed.is_none() {
                let (a, b, y) = p.surface(n1, n2).map_err(BindingError::from)?;
                let y = y.to_pyarray(py).reshape([n2, n1])?;
                return Ok((a.to_pyarray(py), b.to_pyarray(py), y));
            }
        }
        if n1 < 2 || n2 < 2 {
            return Err(PyValueError::new_err(format!("surface needs n1, n2 >= 2, got {n1}, {n2}")));
        }
        let names_in = self.inputs();
        let names_out = self.outputs();
        let pick = |obj: Option<&Bound<'py, PyAny>>,
                    names: &[String],
                    default: usize,
                    what: &str|
         -> PyResult<usize> {
            match obj {
                None => Ok(default),
                Some(o) => {
                    if let Ok(i) = o.extract::<usize>() {
                        if i < names.len() {
                            return Ok(i);
                        }
                        return Err(PyValueError::new_err(format!(
                            "{what} index {i} out of range: the system has {:?}",
                            names
                        )));
                    }
                    let s: String = o
                        .extract()
                        .map_err(|_| PyTypeError::new_err(format!("{what} must be an index or a name")))?;
                    names.iter().position(|n| *n == s).ok_or_else(|| {
                        PyValueError::new_err(format!("unknown {what} {s:?}: expected one of {names:?}"))
                    })
                }
            }
        };
        let (i1, i2) = match &inputs {
            None => (0, 1),
            Some((a, b)) => (pick(Some(a), &names_in, 0, "input")?, pick(Some(b), &names_in, 1, "input")?),
        };
        if names_in.len() < 2 || i1 == i2 {
            return Err(PyValueError::new_err("surface needs two different inputs"));
        }
        let o = pick(output.as_ref(), &names_out, 0, "output")?;
        let ranges: Vec<(f64, f64)> = self.ranges();
        let mut base: Vec<f64> = ranges[..names_in.len()].iter().map(|r| 0.5 * (r.0 + r.1)).collect();
        if let Some(f) = &fixed {
            for (k, v) in f.iter() {
                let i = pick(Some(&k), &names_in, 0, "input")?;
                base[i] = v.extract()?;
            }
        }
        let grid = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
            (0..n).map(|k| if k + 1 == n { hi } else { lo + (hi - lo) * k as f64 / (n - 1) as f64 }).collect()
        };
        let (v1, v2) = (ranges[i1], ranges[i2]);
        let (a, b) = (grid(v1.0, v1.1, n1), grid(v2.0, v2.1, n2));
        let mut x = Vec::with_capacity(n1 * n2 * base.len());
        for &q in &b {
            for &p in &a {
                let mut row = base.clone();
                row[i1] = p;
                row[i2] = q;
                x.extend(row);
            }
        }
        let ni = base.len();
        let no = names_out.len();
        let pool = crate::simulation::thread_pool(0).map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
        let y = py.detach(|| self.rows(&x, ni, Some(&pool)))?;
        let y: Vec<f64> = y.chunks_exact(no).map(|r| r[o]).collect();
        Ok((a.to_pyarray(py), b.to_pyarray(py), y.to_pyarray(py).reshape([n2, n1])?))
    }

    /// `(min, max)` of every input, then every output.
    fn ranges(&self) -> Vec<(f64, f64)> {
        match &self.inner {
            Inner::Paper(p) => vec![
                (p.input1().min(), p.input1().max()),
                (p.input2().min(), p.input2().max()),
                (p.output().min(), p.output().max()),
            ],
            Inner::General { system, .. } => system
                .inputs()
                .iter()
                .map(|v| (v.min, v.max))
                .chain(system.outputs().iter().map(|v| (v.min, v.max)))
                .collect(),
        }
    }

    fn __repr__(&self) -> String {
        let (ni, no) = self.shape();
        format!(
            "FuzzySystem(profile={:?}, inputs={:?}, outputs={:?}, {ni}→{no})",
            self.profile(),
            self.inputs(),
            self.outputs()
        )
    }
}
