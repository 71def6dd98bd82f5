//! The nesting bound on Python objects the binding reads (scenarios, fuzzy dicts, arm parameters,
//! the Gymnasium `options`).
//!
//! pythonize, the general reader, recurses once per level of nesting on the C stack: a scenario
//! whose `sim.duration` was a list nested 20 000 deep killed the process with SIGSEGV. The plain
//! reader ([`crate::plain`]) stops at its own 32 levels, so only what falls through to pythonize
//! is walked here first, without recursion, and anything nested deeper than [`MAX_NESTING`]
//! levels is a `ValueError` naming the field. 128 is serde_json's limit for the CLI's JSON files; a
//! scenario needs 6.
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyDict, PyFloat, PyFrozenSet, PyInt, PyList, PyMapping};
use pyo3::types::{PySequence, PySet, PyString, PyTuple};

/// Deepest nesting of containers (dicts, lists, tuples, sets, mappings, sequences, dataclasses)
/// read from a Python object; the object itself is level 0.
pub const MAX_NESTING: usize = 128;

/// How a container was reached from its parent, for naming it.
enum Step<'py> {
    Root,
    Index(usize),
    Key(Bound<'py, PyAny>),
}

struct Node<'py> {
    obj: Bound<'py, PyAny>,
    depth: usize,
    parent: usize,
    step: Step<'py>,
}

/// True for what pythonize reads without descending (None, bool, int, float, str, bytes).
fn is_leaf(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_none()
        || obj.is_instance_of::<PyBool>()
        || obj.is_instance_of::<PyInt>()
        || obj.is_instance_of::<PyFloat>()
        || obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
        || obj.is_instance_of::<PyByteArray>()
}

/// The children of a container, each with how it is reached, in the order pythonize would read
/// them (keys of a mapping are read too: they may be containers themselves).
fn children<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Vec<(Step<'py>, Bound<'py, PyAny>)>> {
    let mut out = Vec::new();
    if let Ok(list) = obj.cast::<PyList>() {
        out.extend(list.iter().enumerate().map(|(i, v)| (Step::Index(i), v)));
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        out.extend(t.iter().enumerate().map(|(i, v)| (Step::Index(i), v)));
    } else if let Ok(d) = obj.cast::<PyDict>() {
        for (k, v) in d.iter() {
            out.push((Step::Key(k.clone()), k.clone()));
            out.push((Step::Key(k), v));
        }
    } else if obj.is_instance_of::<PySet>() || obj.is_instance_of::<PyFrozenSet>() {
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push((Step::Index(i), v?));
        }
    } else if let Ok(seq) = obj.cast::<PySequence>() {
        for i in 0..seq.len()? {
            out.push((Step::Index(i), seq.get_item(i)?));
        }
    } else if let Ok(m) = obj.cast::<PyMapping>() {
        for item in m.items()?.iter() {
            let (k, v): (Bound<'py, PyAny>, Bound<'py, PyAny>) = item.extract()?;
            out.push((Step::Key(k.clone()), k.clone()));
            out.push((Step::Key(k), v));
        }
    } else if let Ok(fields) = obj.getattr("__dataclass_fields__") {
        if let Ok(fields) = fields.cast::<PyDict>() {
            for k in fields.keys() {
                let v = obj.getattr(k.cast::<PyString>()?)?;
                out.push((Step::Key(k), v));
            }
        }
    }
    Ok(out)
}

/// The field path of node `i`: `what.sim.duration[0][0]…`, at most a dozen steps shown.
fn path(nodes: &[Node<'_>], mut i: usize, what: &str) -> String {
    let mut steps = Vec::new();
    while !matches!(nodes[i].step, Step::Root) {
        steps.push(match &nodes[i].step {
            Step::Index(k) => format!("[{k}]"),
            Step::Key(k) => match k.cast::<PyString>() {
                Ok(s) => format!(".{}", s.to_cow().map(|c| c.into_owned()).unwrap_or_else(|_| "?".into())),
                Err(_) => "[<key>]".into(),
            },
            Step::Root => String::new(),
        });
        i = nodes[i].parent;
    }
    steps.reverse();
    let shown: String = steps.iter().take(12).map(String::as_str).collect();
    let more = if steps.len() > 12 { "…" } else { "" };
    format!("{what}{shown}{more}")
}

/// `ValueError` when `obj` holds containers nested deeper than [`MAX_NESTING`] levels (a
/// self-containing list included), naming the path of the first such field from `what`.
/// Iterative: its own stack is on the heap.
pub fn check(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    if is_leaf(obj) {
        return Ok(());
    }
    let mut nodes = vec![Node { obj: obj.clone(), depth: 0, parent: 0, step: Step::Root }];
    let mut todo = vec![0usize];
    while let Some(i) = todo.pop() {
        let depth = nodes[i].depth;
        let kids = children(&nodes[i].obj)?;
        for (step, child) in kids.into_iter().rev() {
            if is_leaf(&child) {
                continue;
            }
            nodes.push(Node { obj: child, depth: depth + 1, parent: i, step });
            let j = nodes.len() - 1;
            if depth + 1 > MAX_NESTING {
                return Err(PyValueError::new_err(format!(
                    "invalid {}: nested deeper than {MAX_NESTING} levels",
                    path(&nodes, nodes[j].parent, what)
                )));
            }
            todo.push(j);
        }
    }
    Ok(())
}

/// `_check_nesting(obj, what)`: [`check`] for the Python side (the Gymnasium `options`, read in
/// Python before they reach a scenario).
#[pyfunction]
#[pyo3(name = "_check_nesting")]
pub fn check_nesting(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    check(obj, what)
}
