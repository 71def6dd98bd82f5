//! The FuzzyLite Language (`.fll`): [`read()`] and [`write()`].
//!
//! A file is a list of `key: value` lines in sections `Engine:`, `InputVariable:`,
//! `OutputVariable:` and `RuleBlock:`; `#` starts a comment. CRLF line ends, a BOM and a missing
//! final newline are accepted. Every error is an [`Error::Syntax`] with the line and column.
//!
//! Defaults, as fuzzylite's: `enabled: true`, `lock-range: false`, `lock-previous: false`,
//! `default: nan`, resolution [`FUZZYLITE_RESOLUTION`] when a defuzzifier gives none, and
//! `activation: General` (the only activation supported). A term's parameter after its
//! arity is its height. [`write()`] spells every field, the resolution included, with the
//! shortest numbers that read back to the same bits.
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::text::{self, clip, column, fmt_number, ident, number, tokens};
use super::{
    Defuzzifier, FuzzyEngine, Ident, InputVariable, OutputVariable, Profile, RuleBlock, SNorm, Shape, TNorm,
    Term, Text, FUZZYLITE_RESOLUTION, MAX_INPUTS, MAX_TERMS,
};
use crate::Error;

#[derive(PartialEq, Clone, Copy)]
enum Section {
    None,
    Engine,
    Input,
    Output,
    Block,
}

/// Reads a `.fll` text into a validated system with the `fuzzylite` profile.
pub fn read(text: &str) -> Result<FuzzyEngine, Error> {
    read_with(text, Profile::Fuzzylite, None)
}

/// Reads a `.fll` text; `resolution` (when given) replaces every integral defuzzifier's.
pub fn read_with(text: &str, profile: Profile, resolution: Option<u32>) -> Result<FuzzyEngine, Error> {
    let mut fis = FuzzyEngine::new(Ident::new(), profile);
    let mut section = Section::None;
    let mut last_line = 0;
    // A rule may name a variable declared later in the file: rules are read once all variables are.
    let mut rules: Vec<(u32, &str, usize, usize)> = Vec::new();
    let mut block_starts: Vec<u32> = Vec::new();
    let mut headers: (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    let mut linear_terms: Vec<(u32, u32, usize, usize)> = Vec::new();
    for (n, raw) in text::lines(text) {
        last_line = n;
        let line = match raw.find('#') {
            Some(i) => &raw[..i],
            None => raw,
        };
        if line.trim().is_empty() {
            continue;
        }
        let lead = line.len() - line.trim_start().len();
        let Some(colon) = line.find(':') else {
            return Err(Error::syntax(
                n,
                column(line, lead),
                &format!("expected `key: value`, found \"{}\"", clip(line.trim())),
            ));
        };
        let key = line[..colon].trim();
        let vstart = colon + 1 + (line[colon + 1..].len() - line[colon + 1..].trim_start().len());
        let value = line[colon + 1..].trim();
        let kcol = column(line, lead);
        let vcol = column(line, vstart);
        let err = |msg: &str| Error::syntax(n, vcol, msg);
        match key {
            "Engine" => {
                if section != Section::None {
                    return Err(Error::syntax(n, kcol, "`Engine:` must come first, once"));
                }
                section = Section::Engine;
                fis.name =
                    if value.is_empty() { Ident::new() } else { ident(value, n, vcol, "an engine name")? };
                continue;
            }
            "InputVariable" | "OutputVariable" => {
                let name = text::name(value, n, vcol, "a variable name")?;
                if fis.inputs().iter().any(|v| v.name == name) || fis.outputs().iter().any(|v| v.name == name)
                {
                    return Err(err(&format!("variable `{name}` is defined twice")));
                }
                if key == "InputVariable" {
                    headers.0.push(n);
                    section = Section::Input;
                    fis.add_input(InputVariable {
                        name,
                        description: Text::new(),
                        enabled: true,
                        min: f64::NAN,
                        max: f64::NAN,
                        lock_range: false,
                        terms: heapless::Vec::new(),
                    })
                    .map_err(|_| {
                        Error::syntax(n, kcol, &format!("more than {MAX_INPUTS} input variables"))
                    })?;
                } else {
                    headers.1.push(n);
                    section = Section::Output;
                    fis.add_output(OutputVariable {
                        name,
                        description: Text::new(),
                        enabled: true,
                        min: f64::NAN,
                        max: f64::NAN,
                        lock_range: false,
                        aggregation: None,
                        defuzzifier: None,
                        default: f64::NAN,
                        lock_previous: false,
                        terms: heapless::Vec::new(),
                    })
                    .map_err(|_| {
                        Error::syntax(n, kcol, &format!("more than {} output variables", super::MAX_OUTPUTS))
                    })?;
                }
                continue;
            }
            "RuleBlock" => {
                section = Section::Block;
                let name =
                    if value.is_empty() { Ident::new() } else { ident(value, n, vcol, "a rule block name")? };
                fis.add_block(RuleBlock::new(name, None, None, None)).map_err(|_| {
                    Error::syntax(n, kcol, &format!("more than {} rule blocks", super::MAX_BLOCKS))
                })?;
                block_starts.push(n);
                continue;
            }
            _ => {}
        }
        let bad_key = |what: &str| Error::syntax(n, kcol, &format!("`{}` is not a key of {what}", clip(key)));
        match section {
            Section::None => {
                return Err(Error::syntax(
                    n,
                    kcol,
                    "expected `Engine:`, `InputVariable:`, `OutputVariable:` or `RuleBlock:`",
                ))
            }
            Section::Engine => match key {
                "description" => fis.description = description(value, n, vcol)?,
                _ => return Err(bad_key("Engine (description)")),
            },
            Section::Input => {
                let i = fis.n_inputs() - 1;
                let mut v = fis.inputs()[i].clone();
                match key {
                    "description" => v.description = description(value, n, vcol)?,
                    "enabled" => v.enabled = boolean(value, n, vcol)?,
                    "range" => (v.min, v.max) = range(line, vstart, n)?,
                    "lock-range" => v.lock_range = boolean(value, n, vcol)?,
                    "term" => {
                        let t = term(&mut fis, line, vstart, n)?;
                        if t.shape.is_takagi_sugeno() {
                            return Err(err(&format!(
                                "a {} term belongs to an output variable",
                                t.shape.name()
                            )));
                        }
                        push_term(&mut v.terms, t, n, vcol)?;
                    }
                    _ => {
                        return Err(bad_key("InputVariable (description, enabled, range, lock-range, term)"))
                    }
                }
                fis.replace_input(i, v);
            }
            Section::Output => {
                let o = fis.n_outputs() - 1;
                let mut v = fis.outputs()[o].clone();
                match key {
                    "description" => v.description = description(value, n, vcol)?,
                    "enabled" => v.enabled = boolean(value, n, vcol)?,
                    "range" => (v.min, v.max) = range(line, vstart, n)?,
                    "lock-range" => v.lock_range = boolean(value, n, vcol)?,
                    "aggregation" => v.aggregation = snorm(value, n, vcol)?,
                    "defuzzifier" => v.defuzzifier = defuzzifier(line, vstart, n)?,
                    "default" => {
                        v.default = number(value).ok_or_else(|| err(&format!("expected a number or nan, found \"{}\"", clip(value))))?;
                        if v.default.is_infinite() {
                            return Err(err("default must be finite or nan"));
                        }
                    }
                    "lock-previous" => v.lock_previous = boolean(value, n, vcol)?,
                    "term" => {
                        let t = term(&mut fis, line, vstart, n)?;
                        if let Shape::Linear { .. } = t.shape {
                            linear_terms.push((n, vcol, o, v.terms.len()));
                        }
                        push_term(&mut v.terms, t, n, vcol)?;
                    }
                    _ => {
                        return Err(bad_key(
                            "OutputVariable (description, enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous, term)",
                        ))
                    }
                }
                fis.replace_output(o, v);
            }
            Section::Block => {
                let b = fis.blocks().len() - 1;
                let mut blk = fis.blocks()[b].clone();
                match key {
                    "description" => blk.description = description(value, n, vcol)?,
                    "enabled" => blk.enabled = boolean(value, n, vcol)?,
                    "conjunction" => blk.conjunction = tnorm(value, n, vcol)?,
                    "disjunction" => blk.disjunction = snorm(value, n, vcol)?,
                    "implication" => blk.implication = tnorm(value, n, vcol)?,
                    "activation" => {
                        if value != "General" && value != "none" && !value.is_empty() {
                            return Err(err(&format!("activation \"{}\" is not supported: only General", clip(value))));
                        }
                    }
                    "rule" => rules.push((n, raw, vstart, b)),
                    _ => return Err(bad_key("RuleBlock (description, enabled, conjunction, disjunction, implication, activation, rule)")),
                }
                fis.replace_block(b, blk);
            }
        }
    }
    if section == Section::None {
        return Err(Error::syntax(
            last_line.max(1),
            1,
            "expected `Engine:` and at least one variable: the text is empty",
        ));
    }
    for (i, v) in fis.inputs().iter().enumerate() {
        if v.min.is_nan() {
            return Err(Error::syntax(
                headers.0[i],
                1,
                &format!("input variable `{}` has no `range:`", v.name),
            ));
        }
    }
    for (i, v) in fis.outputs().iter().enumerate() {
        if v.min.is_nan() {
            return Err(Error::syntax(
                headers.1[i],
                1,
                &format!("output variable `{}` has no `range:`", v.name),
            ));
        }
        if v.defuzzifier.is_none() {
            return Err(Error::syntax(
                headers.1[i],
                1,
                &format!("output variable `{}` has no `defuzzifier:`", v.name),
            ));
        }
        if let Some(
            Defuzzifier::WeightedAverage { explicit: false } | Defuzzifier::WeightedSum { explicit: false },
        ) = v.defuzzifier
        {
            if !v.terms.iter().all(|t| t.shape.is_takagi_sugeno()) {
                return Err(Error::syntax(
                    headers.1[i],
                    1,
                    &format!("output variable `{}`: Tsukamoto defuzzification (a weighted defuzzifier over terms that are not Constant/Linear) is not supported", v.name),
                ));
            }
        }
    }
    if let Some(r) = resolution {
        for o in 0..fis.n_outputs() {
            let mut v = fis.outputs()[o].clone();
            v.defuzzifier = v.defuzzifier.map(|d| d.with_resolution(r));
            fis.replace_output(o, v);
        }
    }
    // Rules, block by block, in file order (blocks were created in order; rules of block b are
    // appended while b is the last block, so re-create the block list's ranges in order).
    let blocks: Vec<RuleBlock> = fis.blocks().to_vec();
    fis.clear_blocks();
    for (b, blk) in blocks.into_iter().enumerate() {
        fis.add_block(blk).map_err(|e| Error::syntax(block_starts[b], 1, &format!("{e}")))?;
        for &(n, raw, vstart, _) in rules.iter().filter(|r| r.3 == b) {
            let line = match raw.find('#') {
                Some(i) => &raw[..i],
                None => raw,
            };
            let (nodes, concl, w) = text::rule(&fis, n, line, vstart)?;
            let here = |msg: &str| Error::syntax(n, column(line, vstart), msg);
            let blk = &fis.blocks()[b];
            if nodes.contains(&super::Node::And) && blk.conjunction.is_none() {
                return Err(here("the rule uses `and` but its block has no `conjunction:`"));
            }
            if nodes.contains(&super::Node::Or) && blk.disjunction.is_none() {
                return Err(here("the rule uses `or` but its block has no `disjunction:`"));
            }
            for c in &concl {
                let o = &fis.outputs()[c.output as usize];
                if o.defuzzifier.and_then(|d| d.resolution()).is_some() && blk.implication.is_none() {
                    return Err(here(&format!(
                        "the rule concludes `{}` (integral defuzzifier) but its block has no `implication:`",
                        o.name
                    )));
                }
            }
            fis.add_rule(&nodes, &concl, w)
                .map_err(|e| Error::syntax(n, column(line, vstart), &format!("{e}")))?;
        }
    }
    for &(n, col, o, ti) in &linear_terms {
        let t = &fis.outputs()[o].terms[ti];
        if let Shape::Linear { len, .. } = t.shape {
            let k = fis.n_inputs();
            if len as usize != k && len as usize != k + 1 {
                return Err(Error::syntax(
                    n,
                    col,
                    &format!("Linear term `{}` has {len} coefficients: expected {k} (one per input) or {} (and a constant)", t.name, k + 1),
                ));
            }
        }
    }
    fis.canonicalize();
    fis.validate().map_err(locate)?;
    Ok(fis)
}

/// A validation error of a read system, placed on the line of the variable or block it is about
/// when that can be told, else on line 0.
fn locate(e: Error) -> Error {
    Error::syntax(1, 1, &format!("invalid system: {e}"))
}

// Two terms of one variable may share a name, as in fuzzylite: rules then mean the last.
fn push_term(terms: &mut heapless::Vec<Term, MAX_TERMS>, t: Term, n: u32, col: u32) -> Result<(), Error> {
    terms.push(t).map_err(|_| Error::syntax(n, col, &format!("more than {MAX_TERMS} terms in one variable")))
}

fn description(v: &str, n: u32, col: u32) -> Result<Text, Error> {
    let mut t = Text::new();
    t.push_str(v).map_err(|_| Error::syntax(n, col, "description longer than 128 bytes"))?;
    Ok(t)
}

fn boolean(v: &str, n: u32, col: u32) -> Result<bool, Error> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(Error::syntax(n, col, &format!("expected `true` or `false`, found \"{}\"", clip(v)))),
    }
}

fn range(line: &str, from: usize, n: u32) -> Result<(f64, f64), Error> {
    let t = tokens(line, from, false);
    if t.len() != 2 {
        return Err(Error::syntax(
            n,
            column(line, from),
            &format!("expected a range `min max` (two numbers), found {} values", t.len()),
        ));
    }
    let a = num_tok(line, &t[0], n)?;
    let b = num_tok(line, &t[1], n)?;
    if !a.is_finite() {
        return Err(Error::syntax(n, column(line, t[0].at), "range minimum must be finite"));
    }
    if !b.is_finite() {
        return Err(Error::syntax(n, column(line, t[1].at), "range maximum must be finite"));
    }
    if b < a {
        return Err(Error::syntax(
            n,
            column(line, t[1].at),
            &format!("range is inverted: maximum {} must be >= minimum {}", fmt_number(b), fmt_number(a)),
        ));
    }
    Ok((a, b))
}

fn num_tok(line: &str, t: &text::Tok<'_>, n: u32) -> Result<f64, Error> {
    number(t.text).ok_or_else(|| {
        Error::syntax(n, column(line, t.at), &format!("expected a number, found \"{}\"", clip(t.text)))
    })
}

fn tnorm(v: &str, n: u32, col: u32) -> Result<Option<TNorm>, Error> {
    if v.is_empty() || v == "none" {
        return Ok(None);
    }
    TNorm::from_name(v).map(Some).ok_or_else(|| {
        Error::syntax(
            n,
            col,
            &format!("unknown t-norm \"{}\": expected none or one of {}", clip(v), super::norm::TNORM_NAMES),
        )
    })
}

fn snorm(v: &str, n: u32, col: u32) -> Result<Option<SNorm>, Error> {
    if v.is_empty() || v == "none" {
        return Ok(None);
    }
    SNorm::from_name(v).map(Some).ok_or_else(|| {
        Error::syntax(
            n,
            col,
            &format!("unknown s-norm \"{}\": expected none or one of {}", clip(v), super::norm::SNORM_NAMES),
        )
    })
}

fn defuzzifier(line: &str, from: usize, n: u32) -> Result<Option<Defuzzifier>, Error> {
    let t = tokens(line, from, false);
    let Some(name) = t.first() else { return Ok(None) };
    if name.text == "none" && t.len() == 1 {
        return Ok(None);
    }
    let col = column(line, name.at);
    let weighted = matches!(name.text, "WeightedAverage" | "WeightedSum");
    let (resolution, explicit) = match (t.get(1), weighted) {
        (None, _) => (FUZZYLITE_RESOLUTION, false),
        (Some(p), true) => match p.text {
            "TakagiSugeno" => (0, true),
            "Automatic" => (0, false),
            "Tsukamoto" => {
                return Err(Error::syntax(
                    n,
                    column(line, p.at),
                    "Tsukamoto defuzzification is not supported",
                ))
            }
            _ => {
                return Err(Error::syntax(
                    n,
                    column(line, p.at),
                    &format!("expected Automatic or TakagiSugeno, found \"{}\"", clip(p.text)),
                ))
            }
        },
        (Some(p), false) => {
            let r: u32 = p.text.parse().map_err(|_| {
                Error::syntax(
                    n,
                    column(line, p.at),
                    &format!("expected a resolution (an integer in 1..=1000000), found \"{}\"", clip(p.text)),
                )
            })?;
            if !(1..=super::MAX_RESOLUTION).contains(&r) {
                return Err(Error::syntax(
                    n,
                    column(line, p.at),
                    &format!("resolution {r} must be in 1..=1000000"),
                ));
            }
            (r, false)
        }
    };
    if t.len() > 2 {
        return Err(Error::syntax(
            n,
            column(line, t[2].at),
            "expected the end of the line after the defuzzifier's parameter",
        ));
    }
    Defuzzifier::from_name(name.text, resolution, explicit).map(Some).ok_or_else(|| {
        Error::syntax(
            n,
            col,
            &format!(
                "unknown defuzzifier \"{}\": expected none or one of {}",
                clip(name.text),
                super::DEFUZZIFIER_NAMES
            ),
        )
    })
}

fn term(fis: &mut FuzzyEngine, line: &str, from: usize, n: u32) -> Result<Term, Error> {
    let t = tokens(line, from, false);
    if t.len() < 2 {
        return Err(Error::syntax(n, column(line, from), "expected `term: name Shape parameters…`"));
    }
    let name = text::name(t[0].text, n, column(line, t[0].at), "a term name")?;
    let kind = t[1].text;
    let kcol = column(line, t[1].at);
    let mut p = Vec::with_capacity(t.len() - 2);
    for x in &t[2..] {
        p.push(num_tok(line, x, n)?);
    }
    let pcol = t.get(2).map_or(column(line, line.len()), |x| column(line, x.at));
    let mut height = 1.0;
    let shape = match Shape::arity_of(kind) {
        None => {
            if matches!(kind, "Arc" | "SemiEllipse" | "Function" | "Activated" | "Aggregated") {
                return Err(Error::syntax(n, kcol, &format!("term type {kind} is not supported")));
            }
            return Err(Error::syntax(
                n,
                kcol,
                &format!(
                    "unknown term type \"{}\": expected one of {}",
                    clip(kind),
                    super::term::SHAPE_NAMES
                ),
            ));
        }
        Some(Some(k)) => {
            if p.len() == k + 1 && kind != "Constant" {
                height = p[k];
                p.truncate(k);
            }
            if p.len() != k {
                return Err(Error::syntax(
                    n,
                    pcol,
                    &format!("{kind} takes {k} parameters (and an optional height), found {}", p.len()),
                ));
            }
            Shape::from_params(kind, &p).ok_or_else(|| Error::syntax(n, kcol, "unknown term type"))?
        }
        Some(None) if kind == "Discrete" => {
            if p.len() % 2 == 1 {
                height = p.pop().unwrap_or(1.0);
            }
            if p.is_empty() {
                return Err(Error::syntax(n, pcol, "Discrete takes pairs `x y` (at least one)"));
            }
            let pts: Vec<(f64, f64)> = p.chunks(2).map(|c| (c[0], c[1])).collect();
            for (i, q) in pts.iter().enumerate() {
                if !(q.0.is_finite() && q.1.is_finite()) {
                    return Err(Error::syntax(
                        n,
                        column(line, t[2 + 2 * i].at),
                        "Discrete points must be finite",
                    ));
                }
                if i > 0 && q.0 < pts[i - 1].0 {
                    return Err(Error::syntax(
                        n,
                        column(line, t[2 + 2 * i].at),
                        "Discrete points must be sorted by x",
                    ));
                }
            }
            fis.add_points(&pts).map_err(|e| Error::syntax(n, pcol, &format!("{e}")))?
        }
        Some(_) => {
            // Linear: one coefficient per input, then an optional constant.
            if p.is_empty() || p.len() > MAX_INPUTS + 1 {
                return Err(Error::syntax(
                    n,
                    pcol,
                    &format!("Linear takes 1 to {} coefficients, found {}", MAX_INPUTS + 1, p.len()),
                ));
            }
            fis.add_linear(&p).map_err(|e| Error::syntax(n, pcol, &format!("{e}")))?
        }
    };
    for (i, &x) in p.iter().enumerate() {
        if x.is_nan() {
            return Err(Error::syntax(n, column(line, t[2 + i].at), "parameters must not be NaN"));
        }
    }
    if !height.is_finite() {
        return Err(Error::syntax(n, column(line, t[t.len() - 1].at), "height must be finite"));
    }
    let t = Term { name, shape, height };
    fis.check_term(&t, true).map_err(|e| Error::syntax(n, pcol, &format!("term `{}`: {e}", t.name)))?;
    Ok(t)
}

/// The system as `.fll` text (every field written; numbers in shortest round-trip form). An
/// error when a rule names a term that a same-named later term of its variable would hide (a
/// `.fll` rule names terms, and a name means the last term that has it, as in fuzzylite 7 and
/// pyfuzzylite; a `.fis` rule numbers them).
pub fn write(fis: &FuzzyEngine) -> Result<String, Error> {
    for b in 0..fis.blocks().len() {
        for r in fis.rules_of(b) {
            let named = |terms: &[Term], t: u8| {
                terms.iter().rposition(|x| x.name == terms[t as usize].name) == Some(t as usize)
            };
            for n in fis.antecedent(r) {
                if let super::Node::Is { variable, term, hedges } = *n {
                    let terms = match variable {
                        super::Operand::Input(i) => &fis.inputs()[i as usize].terms,
                        super::Operand::Output(o) => &fis.outputs()[o as usize].terms,
                    };
                    if !hedges.ends_with_any() && !named(terms, term) {
                        return Err(Error::Unsupported {
                            format: ".fll",
                            what: "a rule naming a term hidden by a later term of the same name",
                        });
                    }
                }
            }
            for c in fis.consequent(r) {
                if !named(&fis.outputs()[c.output as usize].terms, c.term) {
                    return Err(Error::Unsupported {
                        format: ".fll",
                        what: "a rule naming a term hidden by a later term of the same name",
                    });
                }
            }
        }
    }
    let mut s = String::new();
    let nl = |s: &mut String, l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    nl(&mut s, format!("Engine: {}", fis.name));
    if !fis.description.is_empty() {
        nl(&mut s, format!("  description: {}", fis.description));
    }
    for v in fis.inputs() {
        nl(&mut s, format!("InputVariable: {}", v.name));
        if !v.description.is_empty() {
            nl(&mut s, format!("  description: {}", v.description));
        }
        nl(&mut s, format!("  enabled: {}", v.enabled));
        nl(&mut s, format!("  range: {} {}", fmt_number(v.min), fmt_number(v.max)));
        nl(&mut s, format!("  lock-range: {}", v.lock_range));
        for t in &v.terms {
            nl(&mut s, format!("  term: {}", term_text(fis, t)));
        }
    }
    for v in fis.outputs() {
        nl(&mut s, format!("OutputVariable: {}", v.name));
        if !v.description.is_empty() {
            nl(&mut s, format!("  description: {}", v.description));
        }
        nl(&mut s, format!("  enabled: {}", v.enabled));
        nl(&mut s, format!("  range: {} {}", fmt_number(v.min), fmt_number(v.max)));
        nl(&mut s, format!("  lock-range: {}", v.lock_range));
        nl(&mut s, format!("  aggregation: {}", v.aggregation.map_or("none", |a| a.name())));
        let d = match v.defuzzifier {
            None => "none".into(),
            Some(d) => match (d.resolution(), d) {
                (Some(r), _) => format!("{} {r}", d.name()),
                (
                    None,
                    Defuzzifier::WeightedAverage { explicit: true }
                    | Defuzzifier::WeightedSum { explicit: true },
                ) => {
                    format!("{} TakagiSugeno", d.name())
                }
                _ => d.name().into(),
            },
        };
        nl(&mut s, format!("  defuzzifier: {d}"));
        nl(&mut s, format!("  default: {}", fmt_number(v.default)));
        nl(&mut s, format!("  lock-previous: {}", v.lock_previous));
        for t in &v.terms {
            nl(&mut s, format!("  term: {}", term_text(fis, t)));
        }
    }
    for (b, blk) in fis.blocks().iter().enumerate() {
        nl(&mut s, format!("RuleBlock: {}", blk.name));
        if !blk.description.is_empty() {
            nl(&mut s, format!("  description: {}", blk.description));
        }
        nl(&mut s, format!("  enabled: {}", blk.enabled));
        nl(&mut s, format!("  conjunction: {}", blk.conjunction.map_or("none", |t| t.name())));
        nl(&mut s, format!("  disjunction: {}", blk.disjunction.map_or("none", |t| t.name())));
        nl(&mut s, format!("  implication: {}", blk.implication.map_or("none", |t| t.name())));
        nl(&mut s, "  activation: General".into());
        for r in fis.rules_of(b) {
            let mut line = format!(
                "  rule: if {} then {}",
                text::antecedent_text(fis, fis.antecedent(r)),
                text::consequent_text(fis, fis.consequent(r))
            );
            if r.weight != 1.0 {
                line.push_str(&format!(" with {}", fmt_number(r.weight)));
            }
            nl(&mut s, line);
        }
    }
    Ok(s)
}

fn term_text(fis: &FuzzyEngine, t: &Term) -> String {
    let mut s = format!("{} {}", t.name, t.shape.name());
    match t.shape {
        Shape::Discrete { .. } => {
            for &(x, y) in fis.discrete_points(&t.shape) {
                s.push_str(&format!(" {} {}", fmt_number(x), fmt_number(y)));
            }
        }
        Shape::Linear { .. } => {
            for &c in fis.linear_coefficients(&t.shape) {
                s.push_str(&format!(" {}", fmt_number(c)));
            }
        }
        _ => {
            let mut p = [0.0; 4];
            let k = t.shape.params(&mut p);
            for &x in &p[..k] {
                s.push_str(&format!(" {}", fmt_number(x)));
            }
        }
    }
    if t.height != 1.0 && !t.shape.is_takagi_sugeno() {
        s.push_str(&format!(" {}", fmt_number(t.height)));
    }
    s
}
