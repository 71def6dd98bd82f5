//! MATLAB's Fuzzy Logic Toolbox format (`.fis`): [`read()`] and [`write()`].
//!
//! Sections `[System]`, `[Input1]`…, `[Output1]`…, `[Rules]`; `key=value` lines with quoted
//! names and bracketed parameter lists; `%` starts a comment. A rule line is
//! `i₁ … iₙ, o₁ … oₘ (weight) : connection`: term indices from 1, 0 for "not in the rule", a
//! negative index for `not`, and fuzzylite's fractional hedge codes (`.05` somewhat, `.2` very,
//! `.3` extremely, `.4` very very, `.01` seldom, `.99` any); connection 1 is `and`, 2 is `or`.
//!
//! MATLAB's membership functions map to fuzzylite's terms with their parameters reordered
//! (`gaussmf [σ c]` → `Gaussian c σ`, `gbellmf [a b c]` → `Bell c a b`, `sigmf [a c]` →
//! `Sigmoid c a`, `gauss2mf`, `dsigmf`, `psigmf` likewise); fuzzylite's own terms are spelled as
//! its `FisExporter` does (`rectmf`, `rampmf`, `cosinemf`, `spikemf`, `concavemf`, `binarymf`,
//! `discretemf`). A parameter list longer than the function's arity (old MATLAB files pad with
//! zeros) is cut, with a warning. [`write()`] refuses what `.fis` cannot say (several rule blocks,
//! heights, locks, defaults other than NaN, disabled parts, descriptions, nested or mixed
//! `and`/`or`, an input used twice in a rule, output variables in antecedents).
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::text::{self, clip, fmt_number};
use super::{
    Conclusion, Defuzzifier, FuzzyEngine, Hedge, Hedges, Ident, InputVariable, Node, Operand, OutputVariable,
    Profile, RuleBlock, SNorm, Shape, TNorm, Term, Text, FUZZYLITE_RESOLUTION, MATLAB_RESOLUTION, MAX_INPUTS,
    MAX_OUTPUTS, MAX_TERMS,
};
use crate::Error;

/// A system read from `.fis` and the warnings it gave (e.g. cut parameter lists).
#[derive(Debug, Clone)]
pub struct FisRead {
    /// The validated system.
    pub system: FuzzyEngine,
    /// One line per warning: `line N: …`.
    pub warnings: Vec<String>,
}

/// Reads a `.fis` text with the `fuzzylite` profile (warnings dropped; see [`read_with`]).
pub fn read(text: &str) -> Result<FuzzyEngine, Error> {
    read_with(text, Profile::Fuzzylite, None).map(|r| r.system)
}

struct Var {
    line: u32,
    name: Option<(u32, u32, Ident)>,
    range: Option<(f64, f64)>,
    num_mfs: Option<(u32, u32, usize)>,
    mfs: Vec<(u32, u32, Term, Vec<(f64, f64)>)>,
}

fn unquote(v: &str, n: u32, col: u32) -> Result<&str, Error> {
    let v = v.trim();
    if v.len() >= 2 && v.starts_with('\'') && v.ends_with('\'') {
        Ok(&v[1..v.len() - 1])
    } else {
        Err(Error::syntax(n, col, &format!("expected a quoted name 'like this', found \"{}\"", clip(v))))
    }
}

fn numbers(v: &str, n: u32, col: u32, line: &str) -> Result<Vec<f64>, Error> {
    let v = v.trim();
    if !(v.len() >= 2 && v.starts_with('[') && v.ends_with(']')) {
        return Err(Error::syntax(
            n,
            col,
            &format!("expected a bracketed list [a b …], found \"{}\"", clip(v)),
        ));
    }
    // `v` is a piece of `line`: its offset there gives the numbers' columns.
    let base = (v.as_ptr() as usize).wrapping_sub(line.as_ptr() as usize);
    let base = if base <= line.len() { base + 1 } else { 0 };
    let inner = &v[1..v.len() - 1];
    let mut out = Vec::new();
    for t in text::tokens(&inner.replace(',', " "), 0, false) {
        let x = text::number(t.text).ok_or_else(|| {
            let c = if base > 0 { text::column(line, base + t.at) } else { col };
            Error::syntax(n, c, &format!("expected a number, found \"{}\"", clip(t.text)))
        })?;
        out.push(x);
    }
    Ok(out)
}

/// The `.fis` spelling of every t-norm (MATLAB's `min`/`prod`, fuzzylite `FisExporter`'s others).
const FIS_TNORMS: [(TNorm, &str); 7] = [
    (TNorm::Minimum, "min"),
    (TNorm::AlgebraicProduct, "prod"),
    (TNorm::BoundedDifference, "bounded_difference"),
    (TNorm::DrasticProduct, "drastic_product"),
    (TNorm::EinsteinProduct, "einstein_product"),
    (TNorm::HamacherProduct, "hamacher_product"),
    (TNorm::NilpotentMinimum, "nilpotent_minimum"),
];

/// The `.fis` spelling of every s-norm (MATLAB's `max`/`probor`/`sum`, fuzzylite's others).
const FIS_SNORMS: [(SNorm, &str); 9] = [
    (SNorm::Maximum, "max"),
    (SNorm::AlgebraicSum, "probor"),
    (SNorm::UnboundedSum, "sum"),
    (SNorm::BoundedSum, "bounded_sum"),
    (SNorm::DrasticSum, "drastic_sum"),
    (SNorm::EinsteinSum, "einstein_sum"),
    (SNorm::HamacherSum, "hamacher_sum"),
    (SNorm::NilpotentMaximum, "nilpotent_maximum"),
    (SNorm::NormalizedSum, "normalized_sum"),
];

/// A norm by its `.fis` name or its fuzzylite class name; `''` is none.
fn norm_of<N: Copy>(
    table: &[(N, &str)],
    class: impl Fn(&str) -> Option<N>,
    v: &str,
    what: &str,
    n: u32,
    col: u32,
) -> Result<Option<N>, Error> {
    if v.is_empty() {
        return Ok(None);
    }
    table.iter().find(|e| e.1 == v).map(|e| e.0).or_else(|| class(v)).map(Some).ok_or_else(|| {
        let names: Vec<&str> = table.iter().map(|e| e.1).collect();
        Error::syntax(
            n,
            col,
            &format!("unknown {what} '{}': expected {} or a fuzzylite name", clip(v), names.join(", ")),
        )
    })
}

fn norm_name<N: PartialEq>(table: &[(N, &'static str)], x: N) -> &'static str {
    table.iter().find(|e| e.0 == x).map_or("", |e| e.1)
}

/// MATLAB name → (fuzzylite name, arity, MATLAB → fuzzylite parameter order).
fn mf(name: &str) -> Option<(&'static str, usize, &'static [usize])> {
    Some(match name {
        "trimf" => ("Triangle", 3, &[0, 1, 2]),
        "trapmf" => ("Trapezoid", 4, &[0, 1, 2, 3]),
        "gaussmf" => ("Gaussian", 2, &[1, 0]),
        "gauss2mf" => ("GaussianProduct", 4, &[1, 0, 3, 2]),
        "gbellmf" => ("Bell", 3, &[2, 0, 1]),
        "sigmf" => ("Sigmoid", 2, &[1, 0]),
        "dsigmf" => ("SigmoidDifference", 4, &[1, 0, 2, 3]),
        "psigmf" => ("SigmoidProduct", 4, &[1, 0, 2, 3]),
        "pimf" => ("PiShape", 4, &[0, 1, 2, 3]),
        "smf" => ("SShape", 2, &[0, 1]),
        "zmf" => ("ZShape", 2, &[0, 1]),
        "constant" => ("Constant", 1, &[0]),
        "rectmf" => ("Rectangle", 2, &[0, 1]),
        "rampmf" => ("Ramp", 2, &[0, 1]),
        "cosinemf" => ("Cosine", 2, &[0, 1]),
        "spikemf" => ("Spike", 2, &[0, 1]),
        "concavemf" => ("Concave", 2, &[0, 1]),
        "binarymf" => ("Binary", 2, &[0, 1]),
        _ => return None,
    })
}

fn mf_of_shape(s: &Shape) -> Option<(&'static str, &'static [usize])> {
    let name = match s {
        Shape::Triangle { .. } => "trimf",
        Shape::Trapezoid { .. } => "trapmf",
        Shape::Gaussian { .. } => "gaussmf",
        Shape::GaussianProduct { .. } => "gauss2mf",
        Shape::Bell { .. } => "gbellmf",
        Shape::Sigmoid { .. } => "sigmf",
        Shape::SigmoidDifference { .. } => "dsigmf",
        Shape::SigmoidProduct { .. } => "psigmf",
        Shape::PiShape { .. } => "pimf",
        Shape::SShape { .. } => "smf",
        Shape::ZShape { .. } => "zmf",
        Shape::Constant { .. } => "constant",
        Shape::Rectangle { .. } => "rectmf",
        Shape::Ramp { .. } => "rampmf",
        Shape::Cosine { .. } => "cosinemf",
        Shape::Spike { .. } => "spikemf",
        Shape::Concave { .. } => "concavemf",
        Shape::Binary { .. } => "binarymf",
        Shape::Discrete { .. } | Shape::Linear { .. } => return None,
    };
    mf(name).map(|m| (name, m.2))
}

/// Reads a `.fis` text. `resolution` (when given) replaces the integral defuzzifiers' (default:
/// fuzzylite's 1000 for the `fuzzylite` profile, MATLAB's 101 points for `matlab`).
pub fn read_with(text: &str, profile: Profile, resolution: Option<u32>) -> Result<FisRead, Error> {
    let mut warnings: Vec<String> = Vec::new();
    let mut section: Option<(String, u32)> = None;
    let mut system: Vec<(u32, u32, String, String)> = Vec::new();
    let mut inputs: Vec<Var> = Vec::new();
    let mut outputs: Vec<Var> = Vec::new();
    let mut rules: Vec<(u32, &str)> = Vec::new();
    let mut seen_system = false;
    let mut last = 1;
    for (n, raw) in text::lines(text) {
        last = n;
        // MATLAB writes no comments; a line starting with `%` or `#` is skipped.
        let line = if raw.trim_start().starts_with(['%', '#']) { "" } else { raw };
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        let lead = line.len() - line.trim_start().len();
        let col0 = text::column(line, lead);
        if t.starts_with('[') {
            if !t.ends_with(']') {
                return Err(Error::syntax(n, col0, "expected a section header like [System]"));
            }
            let name = &t[1..t.len() - 1];
            let idx = |prefix: &str| name.strip_prefix(prefix).and_then(|d| d.parse::<usize>().ok());
            if name == "System" {
                if seen_system {
                    return Err(Error::syntax(n, col0, "[System] appears twice"));
                }
                seen_system = true;
            } else if name == "Rules" {
            } else if let Some(i) = idx("Input") {
                if i != inputs.len() + 1 {
                    return Err(Error::syntax(
                        n,
                        col0,
                        &format!("expected [Input{}], found [{}]", inputs.len() + 1, clip(name)),
                    ));
                }
                if i > MAX_INPUTS {
                    return Err(Error::syntax(n, col0, &format!("more than {MAX_INPUTS} inputs")));
                }
                inputs.push(Var { line: n, name: None, range: None, num_mfs: None, mfs: Vec::new() });
            } else if let Some(i) = idx("Output") {
                if i != outputs.len() + 1 {
                    return Err(Error::syntax(
                        n,
                        col0,
                        &format!("expected [Output{}], found [{}]", outputs.len() + 1, clip(name)),
                    ));
                }
                if i > MAX_OUTPUTS {
                    return Err(Error::syntax(n, col0, &format!("more than {MAX_OUTPUTS} outputs")));
                }
                outputs.push(Var { line: n, name: None, range: None, num_mfs: None, mfs: Vec::new() });
            } else {
                return Err(Error::syntax(
                    n,
                    col0,
                    &format!(
                        "unknown section [{}]: expected [System], [InputN], [OutputN] or [Rules]",
                        clip(name)
                    ),
                ));
            }
            section = Some((name.into(), n));
            continue;
        }
        let Some((sec, _)) = &section else {
            return Err(Error::syntax(n, col0, "expected [System] before any key"));
        };
        if sec == "Rules" {
            rules.push((n, line));
            continue;
        }
        let Some(eq) = line.find('=') else {
            return Err(Error::syntax(n, col0, &format!("expected `Key=value`, found \"{}\"", clip(t))));
        };
        let key = line[..eq].trim();
        let vfrom = eq + 1;
        let value = line[vfrom..].trim();
        let vcol = text::column(line, vfrom + (line[vfrom..].len() - line[vfrom..].trim_start().len()));
        if sec == "System" {
            system.push((n, vcol, key.into(), value.into()));
            continue;
        }
        let var = if sec.starts_with("Input") { inputs.last_mut() } else { outputs.last_mut() };
        let Some(var) = var else { return Err(Error::syntax(n, col0, "no variable section")) };
        match key {
            "Name" => {
                var.name = Some((n, vcol, text::name(unquote(value, n, vcol)?, n, vcol, "a variable name")?))
            }
            "Range" => {
                let r = numbers(value, n, vcol, line)?;
                if r.len() != 2 {
                    return Err(Error::syntax(
                        n,
                        vcol,
                        &format!("expected Range=[min max], found {} numbers", r.len()),
                    ));
                }
                if !(r[0].is_finite() && r[1].is_finite()) {
                    return Err(Error::syntax(n, vcol, "range ends must be finite"));
                }
                if r[1] < r[0] {
                    return Err(Error::syntax(
                        n,
                        vcol,
                        &format!(
                            "range is inverted: maximum {} must be >= minimum {}",
                            fmt_number(r[1]),
                            fmt_number(r[0])
                        ),
                    ));
                }
                var.range = Some((r[0], r[1]));
            }
            "NumMFs" => {
                let k: usize = value.parse().map_err(|_| {
                    Error::syntax(n, vcol, &format!("expected an integer, found \"{}\"", clip(value)))
                })?;
                if k > MAX_TERMS {
                    return Err(Error::syntax(
                        n,
                        vcol,
                        &format!("{k} membership functions: at most {MAX_TERMS} are supported"),
                    ));
                }
                var.num_mfs = Some((n, vcol, k));
            }
            k if k.starts_with("MF") => {
                let idx: usize = k[2..]
                    .parse()
                    .map_err(|_| Error::syntax(n, col0, &format!("expected MFn=…, found \"{}\"", clip(k))))?;
                if idx != var.mfs.len() + 1 {
                    return Err(Error::syntax(
                        n,
                        col0,
                        &format!("expected MF{}, found {}", var.mfs.len() + 1, clip(k)),
                    ));
                }
                if var.mfs.len() == MAX_TERMS {
                    return Err(Error::syntax(
                        n,
                        col0,
                        &format!("more than {MAX_TERMS} membership functions"),
                    ));
                }
                // 'name':'type',[params]
                let parts: Vec<&str> = value.splitn(3, [':', ',']).collect();
                if parts.len() != 3 {
                    return Err(Error::syntax(n, vcol, "expected MFn='name':'type',[parameters]"));
                }
                let name = text::name(unquote(parts[0], n, vcol)?, n, vcol, "a term name")?;
                let kind = unquote(parts[1], n, vcol)?;
                let p = numbers(parts[2], n, vcol, line)?;
                for &x in &p {
                    if x.is_nan() {
                        return Err(Error::syntax(n, vcol, "parameters must not be NaN"));
                    }
                }
                let shape = match kind {
                    "linear" => {
                        if p.is_empty() || p.len() > MAX_INPUTS + 1 {
                            return Err(Error::syntax(
                                n,
                                vcol,
                                &format!(
                                    "linear takes 1 to {} coefficients, found {}",
                                    MAX_INPUTS + 1,
                                    p.len()
                                ),
                            ));
                        }
                        var.mfs.push((
                            n,
                            vcol,
                            Term { name, shape: Shape::Linear { start: 0, len: 0 }, height: 1.0 },
                            p.chunks(1).map(|c| (c[0], 0.0)).collect(),
                        ));
                        continue;
                    }
                    "discretemf" => {
                        if p.is_empty() || p.len() % 2 == 1 {
                            return Err(Error::syntax(n, vcol, "discretemf takes pairs [x1 y1 x2 y2 …]"));
                        }
                        // The points go to the system's pool once it exists.
                        let pts: Vec<(f64, f64)> = p.chunks(2).map(|c| (c[0], c[1])).collect();
                        var.mfs.push((
                            n,
                            vcol,
                            Term { name, shape: Shape::Discrete { start: 0, len: 0 }, height: 1.0 },
                            pts,
                        ));
                        continue;
                    }
                    _ => {
                        let (fl, arity, order) = mf(kind).ok_or_else(|| {
                            Error::syntax(n, vcol, &format!("unknown membership function '{}'", clip(kind)))
                        })?;
                        let mut p = p;
                        if p.len() > arity {
                            warnings.push(format!("line {n}: {kind} takes {arity} parameters, found {}; the extra ones are ignored", p.len()));
                            p.truncate(arity);
                        }
                        if p.len() < arity {
                            return Err(Error::syntax(
                                n,
                                vcol,
                                &format!("{kind} takes {arity} parameters, found {}", p.len()),
                            ));
                        }
                        let q: Vec<f64> = order.iter().map(|&i| p[i]).collect();
                        Shape::from_params(fl, &q).ok_or_else(|| Error::syntax(n, vcol, "bad parameters"))?
                    }
                };
                var.mfs.push((n, vcol, Term { name, shape, height: 1.0 }, Vec::new()));
            }
            _ => {
                return Err(Error::syntax(
                    n,
                    col0,
                    &format!("unknown key \"{}\": expected Name, Range, NumMFs or MFn", clip(key)),
                ))
            }
        }
    }
    if !seen_system {
        return Err(Error::syntax(last, 1, "expected a [System] section"));
    }
    let mut get = |k: &str| system.iter().position(|s| s.2 == k).map(|i| system.remove(i));
    let kind = get("Type");
    let (name, and, or, imp, agg, defz) = (
        get("Name"),
        get("AndMethod"),
        get("OrMethod"),
        get("ImpMethod"),
        get("AggMethod"),
        get("DefuzzMethod"),
    );
    let (ni, no, nr) = (get("NumInputs"), get("NumOutputs"), get("NumRules"));
    let _ = get("Version");
    let _ = get("NumSamplePoints");
    if let Some((n, c, k, _)) = system.first() {
        return Err(Error::syntax(*n, *c, &format!("unknown [System] key \"{}\"", clip(k))));
    }
    let sugeno = match &kind {
        None => false,
        Some((n, c, _, v)) => match unquote(v, *n, *c)? {
            "mamdani" => false,
            "sugeno" => true,
            other => {
                return Err(Error::syntax(
                    *n,
                    *c,
                    &format!("unknown Type '{}': expected 'mamdani' or 'sugeno'", clip(other)),
                ))
            }
        },
    };
    let count = |x: &Option<(u32, u32, String, String)>, actual: usize, what: &str| -> Result<(), Error> {
        if let Some((n, c, _, v)) = x {
            let k: usize = v
                .parse()
                .map_err(|_| Error::syntax(*n, *c, &format!("expected an integer, found \"{}\"", clip(v))))?;
            if k != actual {
                return Err(Error::syntax(*n, *c, &format!("{what} says {k} but the file has {actual}")));
            }
        }
        Ok(())
    };
    count(&ni, inputs.len(), "NumInputs")?;
    count(&no, outputs.len(), "NumOutputs")?;
    let rule_lines: Vec<(u32, &str)> = rules.iter().copied().filter(|r| !r.1.trim().is_empty()).collect();
    count(&nr, rule_lines.len(), "NumRules")?;
    let q = |x: &Option<(u32, u32, String, String)>| -> Result<Option<(u32, u32, String)>, Error> {
        match x {
            None => Ok(None),
            Some((n, c, _, v)) => Ok(Some((*n, *c, unquote(v, *n, *c)?.into()))),
        }
    };
    let mut fis = FuzzyEngine::new(
        match q(&name)? {
            Some((n, c, v)) if !v.is_empty() => text::ident(&v, n, c, "a system name")?,
            _ => Ident::new(),
        },
        profile,
    );
    let default_res = resolution.unwrap_or(match profile {
        Profile::Fuzzylite => FUZZYLITE_RESOLUTION,
        Profile::Matlab => MATLAB_RESOLUTION,
    });
    let defuzzifier = match q(&defz)? {
        None => return Err(Error::syntax(last, 1, "[System] has no DefuzzMethod")),
        Some((n, c, v)) => match v.as_str() {
            "centroid" => Defuzzifier::Centroid { resolution: default_res },
            "bisector" => Defuzzifier::Bisector { resolution: default_res },
            "mom" => Defuzzifier::MeanOfMaximum { resolution: default_res },
            "som" => Defuzzifier::SmallestOfMaximum { resolution: default_res },
            "lom" => Defuzzifier::LargestOfMaximum { resolution: default_res },
            "wtaver" => Defuzzifier::WeightedAverage { explicit: true },
            "wtsum" => Defuzzifier::WeightedSum { explicit: true },
            other => {
                return Err(Error::syntax(
                    n,
                    c,
                    &format!(
                    "unknown DefuzzMethod '{}': expected centroid, bisector, mom, som, lom, wtaver or wtsum",
                    clip(other)
                ),
                ))
            }
        },
    };
    if sugeno != defuzzifier.resolution().is_none() {
        let (n, c) = defz.as_ref().map_or((last, 1), |d| (d.0, d.1));
        return Err(Error::syntax(
            n,
            c,
            if sugeno {
                "a sugeno system needs DefuzzMethod 'wtaver' or 'wtsum'"
            } else {
                "a mamdani system needs an integral DefuzzMethod (centroid, bisector, mom, som, lom)"
            },
        ));
    }
    let norm =
        |x: &Option<(u32, u32, String, String)>, t: bool| -> Result<(Option<TNorm>, Option<SNorm>), Error> {
            match q(x)? {
                None => Ok((None, None)),
                Some((n, c, v)) => {
                    if t {
                        Ok((norm_of(&FIS_TNORMS, TNorm::from_name, &v, "t-norm", n, c)?, None))
                    } else {
                        Ok((None, norm_of(&FIS_SNORMS, SNorm::from_name, &v, "s-norm", n, c)?))
                    }
                }
            }
        };
    let conjunction = norm(&and, true)?.0;
    let disjunction = norm(&or, false)?.1;
    let implication = norm(&imp, true)?.0;
    let aggregation = norm(&agg, false)?.1;
    for (k, v) in inputs.iter().chain(outputs.iter()).enumerate() {
        let is_out = k >= inputs.len();
        let (_, _, name) =
            v.name.clone().ok_or_else(|| Error::syntax(v.line, 1, "the variable has no Name"))?;
        let (min, max) =
            v.range.ok_or_else(|| Error::syntax(v.line, 1, &format!("variable `{name}` has no Range")))?;
        if let Some((n, c, m)) = v.num_mfs {
            if m != v.mfs.len() {
                return Err(Error::syntax(
                    n,
                    c,
                    &format!("NumMFs says {m} but the variable has {}", v.mfs.len()),
                ));
            }
        }
        let mut terms = heapless::Vec::new();
        for (n, c, t, pts) in &v.mfs {
            let mut t = t.clone();
            if let Shape::Discrete { .. } = t.shape {
                for (i, q) in pts.iter().enumerate() {
                    if !(q.0.is_finite() && q.1.is_finite()) || (i > 0 && q.0 < pts[i - 1].0) {
                        return Err(Error::syntax(
                            *n,
                            *c,
                            "discretemf points must be finite and sorted by x",
                        ));
                    }
                }
                t.shape = fis.add_points(pts).map_err(|e| Error::syntax(*n, *c, &format!("{e}")))?;
            }
            if let Shape::Linear { .. } = t.shape {
                let coefficients: Vec<f64> = pts.iter().map(|p| p.0).collect();
                t.shape =
                    fis.add_linear(&coefficients).map_err(|e| Error::syntax(*n, *c, &format!("{e}")))?;
            }
            if t.shape.is_takagi_sugeno() && (!is_out || !sugeno) {
                return Err(Error::syntax(
                    *n,
                    *c,
                    "constant/linear membership functions belong to the outputs of a sugeno system",
                ));
            }
            if is_out && sugeno && !t.shape.is_takagi_sugeno() {
                return Err(Error::syntax(
                    *n,
                    *c,
                    "a sugeno system's outputs take constant or linear functions",
                ));
            }
            if let Shape::Linear { len, .. } = t.shape {
                let k = inputs.len();
                if len as usize != k && len as usize != k + 1 {
                    return Err(Error::syntax(
                        *n,
                        *c,
                        &format!(
                            "linear takes {} coefficients (one per input, then a constant), found {len}",
                            k + 1
                        ),
                    ));
                }
            }
            fis.check_term(&t, true)
                .map_err(|e| Error::syntax(*n, *c, &format!("term `{}`: {e}", t.name)))?;
            let _ = terms.push(t);
        }
        if fis.inputs().iter().any(|x| x.name == name) || fis.outputs().iter().any(|x| x.name == name) {
            return Err(Error::syntax(v.line, 1, &format!("variable `{name}` is defined twice")));
        }
        if is_out {
            fis.add_output(OutputVariable {
                name,
                description: Text::new(),
                enabled: true,
                min,
                max,
                lock_range: false,
                aggregation,
                defuzzifier: Some(defuzzifier),
                default: f64::NAN,
                lock_previous: false,
                terms,
            })?;
        } else {
            fis.add_input(InputVariable {
                name,
                description: Text::new(),
                enabled: true,
                min,
                max,
                lock_range: false,
                terms,
            })?;
        }
    }
    fis.add_block(RuleBlock::new(Ident::new(), conjunction, disjunction, implication))?;
    for (n, line) in rule_lines {
        let (nodes, concl, w) = rule_line(&fis, n, line)?;
        let here = |m: &str| Error::syntax(n, 1, m);
        if nodes.contains(&Node::And) && conjunction.is_none() {
            return Err(here("the rule uses `and` (connection 1) but AndMethod is empty"));
        }
        if nodes.contains(&Node::Or) && disjunction.is_none() {
            return Err(here("the rule uses `or` (connection 2) but OrMethod is empty"));
        }
        if !sugeno && implication.is_none() {
            return Err(here("a mamdani rule needs ImpMethod"));
        }
        fis.add_rule(&nodes, &concl, w).map_err(|e| here(&format!("{e}")))?;
    }
    if !sugeno && aggregation.is_none() {
        return Err(Error::syntax(agg.as_ref().map_or(last, |a| a.0), 1, "a mamdani system needs AggMethod"));
    }
    fis.canonicalize();
    fis.validate().map_err(|e| Error::syntax(1, 1, &format!("invalid system: {e}")))?;
    Ok(FisRead { system: fis, warnings })
}

fn code_hedges(code: f64, n: u32, col: u32) -> Result<(usize, Hedges, bool), Error> {
    let a = code.abs();
    let int = num_traits::Float::floor(a);
    let frac = a - int;
    let close = |x: f64| (frac - x).abs() < 1e-6;
    let mut h = Hedges::NONE;
    if code < 0.0 {
        let _ = h.push(Hedge::Not);
    }
    let mut any = false;
    if close(0.0) || close(1.0) {
    } else if close(0.01) {
        let _ = h.push(Hedge::Seldom);
    } else if close(0.05) {
        let _ = h.push(Hedge::Somewhat);
    } else if close(0.2) {
        let _ = h.push(Hedge::Very);
    } else if close(0.3) {
        let _ = h.push(Hedge::Extremely);
    } else if close(0.4) {
        let _ = h.push(Hedge::Very);
        let _ = h.push(Hedge::Very);
    } else if close(0.99) {
        let _ = h.push(Hedge::Any);
        any = true;
    } else {
        return Err(Error::syntax(n, col, &format!("no hedge has the code {}", fmt_number(frac))));
    }
    let idx = if close(1.0) { int as usize + 1 } else { int as usize };
    Ok((idx, h, any))
}

fn rule_line(fis: &FuzzyEngine, n: u32, line: &str) -> Result<(Vec<Node>, Vec<Conclusion>, f64), Error> {
    let err = |at: usize, m: &str| Error::syntax(n, text::column(line, at), m);
    let comma =
        line.find(',').ok_or_else(|| err(0, "expected a rule `inputs, outputs (weight) : connection`"))?;
    let open = line.find('(').ok_or_else(|| err(line.len(), "expected `(weight)`"))?;
    let close = line.find(')').ok_or_else(|| err(line.len(), "expected `)` after the weight"))?;
    let colon = line.find(':').ok_or_else(|| err(line.len(), "expected `: connection`"))?;
    if !(comma < open && open < close && close < colon) {
        return Err(err(comma, "expected `inputs, outputs (weight) : connection` in that order"));
    }
    let nums = |from: usize, to: usize| -> Result<Vec<(f64, usize)>, Error> {
        let mut v = Vec::new();
        for t in text::tokens(&line[..to], from, false) {
            let x = text::number(t.text)
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(t.at, &format!("expected a number, found \"{}\"", clip(t.text))))?;
            v.push((x, t.at));
        }
        Ok(v)
    };
    let ins = nums(0, comma)?;
    let outs = nums(comma + 1, open)?;
    let w = nums(open + 1, close)?;
    let conn = nums(colon + 1, line.len())?;
    if ins.len() != fis.n_inputs() {
        return Err(err(0, &format!("expected {} input codes, found {}", fis.n_inputs(), ins.len())));
    }
    if outs.len() != fis.n_outputs() {
        return Err(err(
            comma + 1,
            &format!("expected {} output codes, found {}", fis.n_outputs(), outs.len()),
        ));
    }
    if w.len() != 1 || !(0.0..=1.0).contains(&w[0].0) {
        return Err(err(open + 1, "expected one weight in [0, 1]"));
    }
    let op = match conn.as_slice() {
        [(c, _)] if *c == 1.0 => Node::And,
        [(c, _)] if *c == 2.0 => Node::Or,
        _ => return Err(err(colon + 1, "expected connection 1 (and) or 2 (or)")),
    };
    let mut nodes = Vec::new();
    for (i, &(code, at)) in ins.iter().enumerate() {
        if code == 0.0 {
            continue;
        }
        let (idx, hedges, any) = code_hedges(code, n, text::column(line, at))?;
        let terms = fis.inputs()[i].terms.len();
        if !any && (idx == 0 || idx > terms) {
            return Err(err(
                at,
                &format!("input {} has {terms} terms; code {} names none", i + 1, fmt_number(code)),
            ));
        }
        nodes.push(Node::Is { variable: Operand::Input(i as u8), term: idx.saturating_sub(1) as u8, hedges });
        if nodes.len() > 1 {
            nodes.push(op);
        }
    }
    if nodes.is_empty() {
        return Err(err(0, "the rule has no antecedent (every input code is 0)"));
    }
    let mut concl = Vec::new();
    for (o, &(code, at)) in outs.iter().enumerate() {
        if code == 0.0 {
            continue;
        }
        let (idx, hedges, any) = code_hedges(code, n, text::column(line, at))?;
        let terms = fis.outputs()[o].terms.len();
        if any || idx == 0 || idx > terms {
            return Err(err(
                at,
                &format!("output {} has {terms} terms; code {} names none", o + 1, fmt_number(code)),
            ));
        }
        concl.push(Conclusion { output: o as u8, term: (idx - 1) as u8, hedges });
    }
    if concl.is_empty() {
        return Err(err(comma + 1, "the rule concludes nothing (every output code is 0)"));
    }
    Ok((nodes, concl, w[0].0))
}

fn code_of(term: u8, hedges: &Hedges) -> Option<f64> {
    let list: Vec<Hedge> = hedges.iter().collect();
    let (neg, rest) = match list.first() {
        Some(Hedge::Not) => (true, &list[1..]),
        _ => (false, &list[..]),
    };
    let frac = match rest {
        [] => 0.0,
        [Hedge::Seldom] => 0.01,
        [Hedge::Somewhat] => 0.05,
        [Hedge::Very] => 0.2,
        [Hedge::Extremely] => 0.3,
        [Hedge::Very, Hedge::Very] => 0.4,
        [Hedge::Any] => return Some(if neg { -0.99 } else { 0.99 }),
        _ => return None,
    };
    let c = (term as f64 + 1.0) + frac;
    Some(if neg { -c } else { c })
}

/// The system as `.fis` text, or an error naming the feature `.fis` cannot express.
pub fn write(fis: &FuzzyEngine) -> Result<String, Error> {
    let no = |what: &'static str| Error::Unsupported { format: ".fis", what };
    if fis.blocks().len() != 1 {
        return Err(Error::Unsupported {
            format: ".fis",
            what: "several rule blocks (fis.rule_blocks: one block)",
        });
    }
    let blk = &fis.blocks()[0];
    if !blk.enabled || !blk.description.is_empty() || !fis.description.is_empty() {
        return Err(no("a disabled rule block or descriptions"));
    }
    if !blk.name.is_empty() {
        return Err(no("a rule block's name"));
    }
    let outs = fis.outputs();
    let sugeno = outs[0].defuzzifier.is_some_and(|d| d.resolution().is_none());
    if sugeno && outs.iter().any(|o| o.terms.iter().any(|t| !t.shape.is_takagi_sugeno())) {
        return Err(no("a Takagi-Sugeno output whose terms are not constant or linear"));
    }
    let d0 = outs[0].defuzzifier;
    for o in outs {
        if o.defuzzifier != d0 || o.aggregation != outs[0].aggregation {
            return Err(no(
                "different defuzzifiers or aggregations per output (one DefuzzMethod and AggMethod for all)",
            ));
        }
        if o.lock_range || o.lock_previous || !o.default.is_nan() || !o.enabled || !o.description.is_empty() {
            return Err(no(
                "lock-range, lock-previous, a default other than nan, disabled outputs or descriptions",
            ));
        }
    }
    for v in fis.inputs() {
        if v.lock_range || !v.enabled || !v.description.is_empty() {
            return Err(no("lock-range, disabled inputs or descriptions"));
        }
    }
    let defz = match d0 {
        Some(Defuzzifier::Centroid { .. }) => "centroid",
        Some(Defuzzifier::Bisector { .. }) => "bisector",
        Some(Defuzzifier::MeanOfMaximum { .. }) => "mom",
        Some(Defuzzifier::SmallestOfMaximum { .. }) => "som",
        Some(Defuzzifier::LargestOfMaximum { .. }) => "lom",
        Some(Defuzzifier::WeightedAverage { explicit: true }) => "wtaver",
        Some(Defuzzifier::WeightedSum { explicit: true }) => "wtsum",
        _ => return Err(no(
            "a .fis file spells Takagi-Sugeno defuzzifiers explicitly: use `WeightedAverage TakagiSugeno`",
        )),
    };
    let expected_res = match fis.profile() {
        Profile::Fuzzylite => FUZZYLITE_RESOLUTION,
        Profile::Matlab => MATLAB_RESOLUTION,
    };
    if let Some(r) = d0.and_then(|d| d.resolution()) {
        if r != expected_res {
            return Err(Error::Unsupported {
                format: ".fis",
                what: "a resolution other than the profile's default (fuzzylite 1000, matlab 101)",
            });
        }
    }
    let mut s = String::new();
    let q = |x: &str| format!("'{x}'");
    s.push_str("[System]\n");
    s.push_str(&format!("Name={}\n", q(&fis.name)));
    s.push_str(&format!("Type={}\n", q(if sugeno { "sugeno" } else { "mamdani" })));
    s.push_str("Version=2.0\n");
    s.push_str(&format!(
        "NumInputs={}\nNumOutputs={}\nNumRules={}\n",
        fis.n_inputs(),
        fis.n_outputs(),
        fis.n_rules()
    ));
    s.push_str(&format!("AndMethod={}\n", q(blk.conjunction.map_or("", |t| norm_name(&FIS_TNORMS, t)))));
    s.push_str(&format!("OrMethod={}\n", q(blk.disjunction.map_or("", |x| norm_name(&FIS_SNORMS, x)))));
    s.push_str(&format!("ImpMethod={}\n", q(blk.implication.map_or("", |t| norm_name(&FIS_TNORMS, t)))));
    s.push_str(&format!("AggMethod={}\n", q(outs[0].aggregation.map_or("", |x| norm_name(&FIS_SNORMS, x)))));
    s.push_str(&format!("DefuzzMethod={}\n", q(defz)));
    let var = |s: &mut String,
               head: String,
               name: &Ident,
               min: f64,
               max: f64,
               terms: &[Term]|
     -> Result<(), Error> {
        s.push_str(&format!(
            "\n[{head}]\nName={}\nRange=[{} {}]\nNumMFs={}\n",
            q(name),
            fmt_number(min),
            fmt_number(max),
            terms.len()
        ));
        for (k, t) in terms.iter().enumerate() {
            if t.height != 1.0 && !t.shape.is_takagi_sugeno() {
                return Err(no("a term height"));
            }
            let (kind, params): (&str, Vec<f64>) = match t.shape {
                Shape::Discrete { .. } => {
                    ("discretemf", fis.discrete_points(&t.shape).iter().flat_map(|p| [p.0, p.1]).collect())
                }
                Shape::Linear { .. } => ("linear", fis.linear_coefficients(&t.shape).to_vec()),
                _ => {
                    let (name, order) = mf_of_shape(&t.shape).ok_or_else(|| no("unknown shape"))?;
                    let mut p = [0.0; 4];
                    let n = t.shape.params(&mut p);
                    // fuzzylite parameter k is MATLAB parameter order[k].
                    let mut m = alloc::vec![0.0; n];
                    for k in 0..n {
                        m[order[k]] = p[k];
                    }
                    (name, m)
                }
            };
            let ps: Vec<String> = params.iter().map(|&x| fmt_number(x)).collect();
            s.push_str(&format!("MF{}={}:{},[{}]\n", k + 1, q(&t.name), q(kind), ps.join(" ")));
        }
        Ok(())
    };
    for (i, v) in fis.inputs().iter().enumerate() {
        var(&mut s, format!("Input{}", i + 1), &v.name, v.min, v.max, &v.terms)?;
    }
    for (i, v) in outs.iter().enumerate() {
        var(&mut s, format!("Output{}", i + 1), &v.name, v.min, v.max, &v.terms)?;
    }
    s.push_str("\n[Rules]\n");
    for r in fis.rules_of(0) {
        let nodes = fis.antecedent(r);
        let mut codes = alloc::vec![0.0; fis.n_inputs()];
        let mut op: Option<Node> = None;
        // A .fis rule is one proposition per input joined by a single connective: postfix
        // `p1 p2 op p3 op …`.
        for (k, nd) in nodes.iter().enumerate() {
            match *nd {
                Node::Is { variable: Operand::Input(i), term, hedges } => {
                    if k > 1 && !matches!(nodes[k - 1], Node::And | Node::Or) {
                        return Err(no("parentheses in a rule (its propositions join left to right)"));
                    }
                    if codes[i as usize] != 0.0 {
                        return Err(no("a rule that names an input twice"));
                    }
                    codes[i as usize] =
                        code_of(term, &hedges).ok_or_else(|| no("this combination of hedges"))?;
                }
                Node::Is { variable: Operand::Output(_), .. } => {
                    return Err(no("a rule that reads an output variable"))
                }
                Node::And | Node::Or => {
                    if op.is_some_and(|o| o != *nd) {
                        return Err(no("a rule that mixes `and` and `or`"));
                    }
                    op = Some(*nd);
                }
            }
        }
        let mut oc = alloc::vec![0.0; fis.n_outputs()];
        for c in fis.consequent(r) {
            if oc[c.output as usize] != 0.0 {
                return Err(no("a rule that concludes an output twice"));
            }
            oc[c.output as usize] =
                code_of(c.term, &c.hedges).ok_or_else(|| no("this combination of hedges"))?;
        }
        let ins: Vec<String> = codes.iter().map(|&c| fmt_number(c)).collect();
        let outs: Vec<String> = oc.iter().map(|&c| fmt_number(c)).collect();
        s.push_str(&format!(
            "{}, {} ({}) : {}\n",
            ins.join(" "),
            outs.join(" "),
            fmt_number(r.weight),
            if op == Some(Node::Or) { 2 } else { 1 }
        ));
    }
    Ok(s)
}
