//! What the `.fll` and `.fis` readers and writers share: lines without BOM and CR, tokens with
//! their columns, numbers, identifiers, the rule-expression parser, and shortest round-trip
//! number text.
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::{Conclusion, FuzzyEngine, Hedge, Hedges, Ident, Node, Operand, MAX_RULE_NODES};
use crate::Error;

/// Deepest nesting of parentheses accepted in a rule.
pub(crate) const MAX_DEPTH: usize = 32;

/// The lines of `text` with a leading BOM and each line's `\r` removed: `(line number, text)`.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (u32, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.split('\n').enumerate().map(|(i, l)| ((i + 1) as u32, l.strip_suffix('\r').unwrap_or(l)))
}

/// 1-based column (in characters) of byte offset `at` in `line`.
pub(crate) fn column(line: &str, at: usize) -> u32 {
    (line[..at.min(line.len())].chars().count() + 1) as u32
}

/// A token: its text and its byte offset in the line.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tok<'a> {
    pub text: &'a str,
    pub at: usize,
}

/// Splits on whitespace; with `parens`, `(` and `)` are tokens of their own.
pub(crate) fn tokens(line: &str, from: usize, parens: bool) -> Vec<Tok<'_>> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for (i, c) in line[from..].char_indices() {
        let i = i + from;
        let sep = c.is_whitespace();
        let paren = parens && (c == '(' || c == ')');
        if sep || paren {
            if let Some(s) = start.take() {
                out.push(Tok { text: &line[s..i], at: s });
            }
            if paren {
                out.push(Tok { text: &line[i..i + 1], at: i });
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        out.push(Tok { text: &line[s..], at: s });
    }
    out
}

/// A number as fuzzylite writes them (`nan`, `inf`, `-inf` included).
pub(crate) fn number(s: &str) -> Option<f64> {
    match s {
        "nan" | "NaN" | "NAN" => Some(f64::NAN),
        "inf" | "+inf" | "Inf" | "+Inf" => Some(f64::INFINITY),
        "-inf" | "-Inf" => Some(f64::NEG_INFINITY),
        _ => {
            let ok = !s.is_empty()
                && s.chars().all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E'));
            if ok {
                s.parse().ok()
            } else {
                None
            }
        }
    }
}

/// Shortest text that reads back to the same `f64` (`nan`, `inf`, `-inf` spelled as fuzzylite does).
pub(crate) fn fmt_number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An identifier: letters, digits, `_`, `.`, `-`? No: letters, digits and `_` (fuzzylite's
/// `Op::as_identifier` keeps `[A-Za-z0-9_.]`), at most 32 bytes.
pub(crate) fn ident(s: &str, line: u32, col: u32, what: &str) -> Result<Ident, Error> {
    if s.is_empty() || !s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.') {
        return Err(Error::syntax(
            line,
            col,
            &format!("expected {what} (letters, digits, `_`, `.`), found \"{}\"", clip(s)),
        ));
    }
    let mut id = Ident::new();
    id.push_str(s)
        .map_err(|_| Error::syntax(line, col, &format!("{what} \"{}\" is longer than 32 bytes", clip(s))))?;
    Ok(id)
}

/// The words of the rule language, which cannot name a variable or a term.
pub(crate) const KEYWORDS: [&str; 12] =
    ["if", "is", "then", "and", "or", "with", "not", "very", "somewhat", "extremely", "seldom", "any"];

/// A variable or term name: an [`ident`] that is not a rule keyword.
pub(crate) fn name(s: &str, line: u32, col: u32, what: &str) -> Result<Ident, Error> {
    if KEYWORDS.contains(&s) {
        return Err(Error::syntax(
            line,
            col,
            &format!("`{s}` is a word of the rule language and cannot be {what}"),
        ));
    }
    ident(s, line, col, what)
}

/// At most 40 characters of `s`, for messages.
pub(crate) fn clip(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    out
}

/// Reads `if <antecedent> then <consequent> [with <weight>]` against `fis`'s variables, giving the
/// antecedent in postfix order, the conclusions and the weight. `line`/`offset` locate the rule
/// text for errors.
pub(crate) fn rule(
    fis: &FuzzyEngine,
    line_no: u32,
    line: &str,
    offset: usize,
) -> Result<(Vec<Node>, Vec<Conclusion>, f64), Error> {
    let toks = tokens(line, offset, true);
    let err = |t: Option<&Tok<'_>>, msg: &str| -> Error {
        let col = t.map_or(column(line, line.len()), |t| column(line, t.at));
        Error::syntax(line_no, col, msg)
    };
    if toks.first().map(|t| t.text) != Some("if") {
        return Err(err(toks.first(), "expected a rule `if <antecedent> then <consequent> [with <weight>]`"));
    }
    let then =
        toks.iter().position(|t| t.text == "then").ok_or_else(|| err(None, "expected `then` in the rule"))?;
    let with = toks.iter().position(|t| t.text == "with");
    let (cons_end, weight) = match with {
        Some(w) if w > then => {
            let wt = toks.get(w + 1).ok_or_else(|| err(None, "expected a weight after `with`"))?;
            if toks.len() > w + 2 {
                return Err(err(toks.get(w + 2), "expected the end of the rule after the weight"));
            }
            let v = number(wt.text).ok_or_else(|| {
                err(Some(wt), &format!("expected a number for the weight, found \"{}\"", clip(wt.text)))
            })?;
            if !(0.0..=1.0).contains(&v) {
                return Err(err(Some(wt), &format!("weight {} must be in [0, 1]", clip(wt.text))));
            }
            (w, v)
        }
        Some(w) => return Err(err(toks.get(w), "`with` must come after `then`")),
        None => (toks.len(), 1.0),
    };
    let ante = &toks[1..then];
    if ante.is_empty() {
        return Err(err(toks.get(then), "expected an antecedent between `if` and `then`"));
    }
    let mut p = Parser { fis, toks: ante, pos: 0, out: Vec::new(), line, line_no, depth: 0 };
    p.expr()?;
    if p.pos < ante.len() {
        let t = &ante[p.pos];
        return Err(err(Some(t), &format!("expected `and`, `or` or `then`, found \"{}\"", clip(t.text))));
    }
    if p.out.len() > MAX_RULE_NODES {
        return Err(err(
            ante.first(),
            &format!("the antecedent has {} nodes; at most {MAX_RULE_NODES} are supported", p.out.len()),
        ));
    }
    let cons = &toks[then + 1..cons_end];
    if cons.is_empty() {
        return Err(err(toks.get(then), "expected a consequent after `then`"));
    }
    let mut conclusions = Vec::new();
    let mut i = 0;
    loop {
        let (c, next) = conclusion(fis, cons, i, line, line_no)?;
        conclusions.push(c);
        i = next;
        if i == cons.len() {
            break;
        }
        if cons[i].text != "and" {
            return Err(err(
                Some(&cons[i]),
                &format!("expected `and`, `with` or the end of the rule, found \"{}\"", clip(cons[i].text)),
            ));
        }
        i += 1;
        if i == cons.len() {
            return Err(err(None, "expected a proposition after `and`"));
        }
    }
    Ok((p.out, conclusions, weight))
}

fn conclusion(
    fis: &FuzzyEngine,
    t: &[Tok<'_>],
    i: usize,
    line: &str,
    line_no: u32,
) -> Result<(Conclusion, usize), Error> {
    let err = |k: usize, msg: &str| {
        Error::syntax(line_no, t.get(k).map_or(column(line, line.len()), |x| column(line, x.at)), msg)
    };
    let name = t[i].text;
    let o = fis
        .outputs()
        .iter()
        .position(|v| v.name == name)
        .ok_or_else(|| err(i, &format!("expected an output variable, found \"{}\"", clip(name))))?;
    if t.get(i + 1).map(|x| x.text) != Some("is") {
        return Err(err(i + 1, "expected `is`"));
    }
    let mut k = i + 2;
    let mut hedges = Hedges::NONE;
    while let Some(h) = t.get(k).and_then(|x| Hedge::from_name(x.text)) {
        if h == Hedge::Any {
            return Err(err(k, "`any` cannot conclude a rule"));
        }
        hedges.push(h).map_err(|_| err(k, "more than 4 hedges"))?;
        k += 1;
    }
    let tn = t.get(k).ok_or_else(|| err(k, "expected a term"))?;
    let term = fis.outputs()[o].terms.iter().rposition(|x| x.name == tn.text).ok_or_else(|| {
        err(k, &format!("expected a term of `{}`, found \"{}\"", fis.outputs()[o].name, clip(tn.text)))
    })?;
    Ok((Conclusion { output: o as u8, term: term as u8, hedges }, k + 1))
}

struct Parser<'a, 'b> {
    fis: &'a FuzzyEngine,
    toks: &'b [Tok<'b>],
    pos: usize,
    out: Vec<Node>,
    line: &'b str,
    line_no: u32,
    depth: usize,
}

impl<'b> Parser<'_, 'b> {
    fn err(&self, msg: &str) -> Error {
        let col =
            self.toks.get(self.pos).map_or(column(self.line, self.line.len()), |t| column(self.line, t.at));
        Error::syntax(self.line_no, col, msg)
    }

    fn peek(&self) -> Option<&'b str> {
        self.toks.get(self.pos).map(|t| t.text)
    }

    // or-expression: and-expressions joined by `or` (lower precedence, left to right).
    fn expr(&mut self) -> Result<(), Error> {
        self.and_expr()?;
        while self.peek() == Some("or") {
            self.pos += 1;
            self.and_expr()?;
            self.out.push(Node::Or);
        }
        Ok(())
    }

    fn and_expr(&mut self) -> Result<(), Error> {
        self.atom()?;
        while self.peek() == Some("and") {
            self.pos += 1;
            self.atom()?;
            self.out.push(Node::And);
        }
        Ok(())
    }

    fn atom(&mut self) -> Result<(), Error> {
        if self.out.len() > 4 * MAX_RULE_NODES {
            return Err(self.err("the antecedent is too long"));
        }
        match self.peek() {
            Some("(") => {
                self.depth += 1;
                if self.depth > MAX_DEPTH {
                    return Err(self.err(&format!("parentheses nest deeper than {MAX_DEPTH}")));
                }
                self.pos += 1;
                self.expr()?;
                if self.peek() != Some(")") {
                    return Err(self.err("expected `)`"));
                }
                self.pos += 1;
                self.depth -= 1;
                Ok(())
            }
            Some(name) => {
                let variable = if let Some(i) = self.fis.inputs().iter().position(|v| v.name == name) {
                    Operand::Input(i as u8)
                } else if let Some(o) = self.fis.outputs().iter().position(|v| v.name == name) {
                    Operand::Output(o as u8)
                } else {
                    return Err(self.err(&format!("expected a variable or `(`, found \"{}\"", clip(name))));
                };
                self.pos += 1;
                if self.peek() != Some("is") {
                    return Err(self.err("expected `is`"));
                }
                self.pos += 1;
                let mut hedges = Hedges::NONE;
                while let Some(h) = self.peek().and_then(Hedge::from_name) {
                    hedges.push(h).map_err(|_| self.err("more than 4 hedges"))?;
                    self.pos += 1;
                    if h == Hedge::Any {
                        self.out.push(Node::Is { variable, term: 0, hedges });
                        return Ok(());
                    }
                }
                let terms = match variable {
                    Operand::Input(i) => &self.fis.inputs()[i as usize].terms,
                    Operand::Output(o) => &self.fis.outputs()[o as usize].terms,
                };
                let tn = self.peek().ok_or_else(|| self.err("expected a hedge or a term"))?;
                let term = terms.iter().rposition(|t| t.name == tn).ok_or_else(|| {
                    self.err(&format!("expected a hedge or a term of `{name}`, found \"{}\"", clip(tn)))
                })?;
                self.pos += 1;
                self.out.push(Node::Is { variable, term: term as u8, hedges });
                Ok(())
            }
            None => Err(self.err("expected a proposition")),
        }
    }
}

/// The antecedent of rule `nodes` (postfix) as text, parenthesised where the precedence needs it.
pub(crate) fn antecedent_text(fis: &FuzzyEngine, nodes: &[Node]) -> String {
    // (text, precedence: 2 proposition, 1 and, 0 or)
    let mut stack: Vec<(String, u8)> = Vec::new();
    for n in nodes {
        match *n {
            Node::Is { variable, term, hedges } => {
                let (vn, terms) = match variable {
                    Operand::Input(i) => (&fis.inputs()[i as usize].name, &fis.inputs()[i as usize].terms),
                    Operand::Output(o) => (&fis.outputs()[o as usize].name, &fis.outputs()[o as usize].terms),
                };
                let mut s = format!("{vn} is");
                for h in hedges.iter() {
                    s.push(' ');
                    s.push_str(h.name());
                }
                if !hedges.ends_with_any() {
                    s.push(' ');
                    s.push_str(&terms[term as usize].name);
                }
                stack.push((s, 2));
            }
            Node::And | Node::Or => {
                let (r, rp) = stack.pop().unwrap_or_default();
                let (l, lp) = stack.pop().unwrap_or_default();
                let (op, p) = if *n == Node::And { ("and", 1) } else { ("or", 0) };
                // Left-associative: the left operand needs parentheses only below p, the right at or below.
                let l = if lp < p { format!("({l})") } else { l };
                let r = if rp <= p && rp != 2 { format!("({r})") } else { r };
                stack.push((format!("{l} {op} {r}"), p));
            }
        }
    }
    stack.pop().map(|s| s.0).unwrap_or_default()
}

/// The consequent as text.
pub(crate) fn consequent_text(fis: &FuzzyEngine, c: &[Conclusion]) -> String {
    let mut parts = Vec::new();
    for x in c {
        let o = &fis.outputs()[x.output as usize];
        let mut s = format!("{} is", o.name);
        for h in x.hedges.iter() {
            s.push(' ');
            s.push_str(h.name());
        }
        s.push(' ');
        s.push_str(&o.terms[x.term as usize].name);
        parts.push(s);
    }
    parts.join(" and ")
}
