//! Between the two-input systems ([`FuzzySystem`], the paper's [`TableSystem`]) and the general
//! [`FuzzyEngine`].
//!
//! * [`FuzzyEngine::from_two_input`] writes any two-input system as a general one: shoulders
//!   become `Ramp`s (the same formulas), center-average becomes `WeightedAverage` over `Constant`
//!   terms at the output centres, the table becomes 49 `and` rules in its row order. With the
//!   `matlab` profile (exact comparisons) it evaluates to the same bits as the fast path; with
//!   `fuzzylite` it differs only within fuzzylite's `ε = 1e-6` of a vertex.
//! * [`FuzzyEngine::table_system`] recognises a general system of the paper's shape (two inputs
//!   of 7-term uniform partitions as `Ramp`/`Triangle`/`Ramp`, `Constant` outputs, a full `and`
//!   table, weighted average) and gives the [`TableSystem`] the laws run on.
use super::{
    Conclusion, Defuzzifier, FuzzyEngine, Hedges, Ident, InputVariable, Node, Operand, OutputVariable,
    Profile, RuleBlock, SNorm, Shape, TNorm as GTNorm, Term, Text,
};
use crate::fuzzy::engine::{Defuzzifier as PDefuzzifier, FuzzySystem, TNorm};
use crate::fuzzy::membership::Membership;
use crate::fuzzy::rules::{RuleBase, RuleTable};
use crate::fuzzy::table::TableSystem;
use crate::fuzzy::variable::Variable;
use crate::Error;

/// The paper's term names for 7 terms (NB … PB); other sizes get `t0`, `t1`, ….
fn term_name(i: usize, n: usize) -> Ident {
    const SEVEN: [&str; 7] = ["NB", "NM", "NS", "ZE", "PS", "PM", "PB"];
    let mut s = Ident::new();
    if n == 7 {
        let _ = s.push_str(SEVEN[i]);
    } else {
        let _ = s.push('t');
        let mut buf = [0u8; 3];
        let mut k = i;
        let mut len = 0;
        loop {
            buf[len] = b'0' + (k % 10) as u8;
            len += 1;
            k /= 10;
            if k == 0 {
                break;
            }
        }
        for d in buf[..len].iter().rev() {
            let _ = s.push(*d as char);
        }
    }
    s
}

fn ident(s: &str) -> Ident {
    let mut i = Ident::new();
    let _ = i.push_str(s);
    i
}

fn shape(m: &Membership) -> Shape {
    match *m {
        Membership::Triangle { a, b, c } => Shape::Triangle { a, b, c },
        Membership::Trapezoid { a, b, c, d } => Shape::Trapezoid { a, b, c, d },
        Membership::LeftShoulder { c, d } => Shape::Ramp { start: d, end: c },
        Membership::RightShoulder { a, b } => Shape::Ramp { start: a, end: b },
        Membership::Gaussian { mean, sigma } => Shape::Gaussian { mean, sd: sigma },
    }
}

fn input<const N: usize>(name: &str, v: &Variable<N>) -> InputVariable {
    InputVariable {
        name: ident(name),
        description: Text::new(),
        enabled: true,
        min: v.min(),
        max: v.max(),
        lock_range: false,
        terms: v
            .terms()
            .iter()
            .enumerate()
            .map(|(i, m)| Term { name: term_name(i, N), shape: shape(m), height: 1.0 })
            .collect(),
    }
}

impl FuzzyEngine {
    /// The general form of a two-input system, named `name`, with inputs `x1`, `x2` and output `y`.
    pub fn from_two_input<const N1: usize, const N2: usize, const NO: usize>(
        name: &str,
        f: &FuzzySystem<N1, N2, NO>,
        profile: Profile,
    ) -> Result<FuzzyEngine, Error> {
        let mut g = FuzzyEngine::new(ident(name), profile);
        g.add_input(input("x1", f.input1()))?;
        g.add_input(input("x2", f.input2()))?;
        let out = f.output();
        let (terms, defuzzifier, aggregation) = match f.defuzzifier() {
            PDefuzzifier::CenterAverage => (
                out.centres()
                    .iter()
                    .enumerate()
                    .map(|(i, &c)| Term {
                        name: term_name(i, NO),
                        shape: Shape::Constant { value: c },
                        height: 1.0,
                    })
                    .collect(),
                Defuzzifier::WeightedAverage { explicit: true },
                None,
            ),
            PDefuzzifier::Centroid { resolution } => (
                out.terms()
                    .iter()
                    .enumerate()
                    .map(|(i, m)| Term { name: term_name(i, NO), shape: shape(m), height: 1.0 })
                    .collect(),
                Defuzzifier::Centroid { resolution },
                Some(SNorm::Maximum),
            ),
        };
        g.add_output(OutputVariable {
            name: ident("y"),
            description: Text::new(),
            enabled: true,
            min: out.min(),
            max: out.max(),
            lock_range: false,
            aggregation,
            defuzzifier: Some(defuzzifier),
            default: f.default_value(),
            lock_previous: false,
            terms,
        })?;
        let t = match f.tnorm() {
            TNorm::Min => GTNorm::Minimum,
            TNorm::Product => GTNorm::AlgebraicProduct,
        };
        g.add_block(RuleBlock::new(Ident::new(), Some(t), None, Some(t)))?;
        let is = |v: u8, term: u8| Node::Is { variable: Operand::Input(v), term, hedges: Hedges::NONE };
        let then = |o: u8| [Conclusion { output: 0, term: o, hedges: Hedges::NONE }];
        match f.rules() {
            RuleBase::Table(tab) => {
                for (j, row) in tab.rows.iter().enumerate() {
                    for (i, &o) in row.iter().enumerate() {
                        g.add_rule(&[is(0, i as u8), is(1, j as u8), Node::And], &then(o), 1.0)?;
                    }
                }
            }
            RuleBase::List(list) => {
                for r in list {
                    let any = Node::Is {
                        variable: Operand::Input(0),
                        term: 0,
                        hedges: {
                            let mut h = Hedges::NONE;
                            let _ = h.push(super::Hedge::Any);
                            h
                        },
                    };
                    let nodes: heapless::Vec<Node, 3> = match (r.if1, r.if2) {
                        (Some(a), Some(b)) => [is(0, a), is(1, b), Node::And].into_iter().collect(),
                        (Some(a), None) => [is(0, a)].into_iter().collect(),
                        (None, Some(b)) => [is(1, b)].into_iter().collect(),
                        (None, None) => [any].into_iter().collect(),
                    };
                    g.add_rule(&nodes, &then(r.then), r.weight)?;
                }
            }
        }
        g.validate()?;
        Ok(g)
    }

    /// This system as the paper's fast [`TableSystem`], when it has that shape: two inputs whose
    /// terms are the 7-term uniform partition of their range (`Ramp`, `Triangle`s, `Ramp`, as
    /// [`Variable::uniform`] builds them, bit for bit), one output of 7 `Constant` terms with
    /// `WeightedAverage`, and one enabled block of the 49 rules `x1 is Tᵢ and x2 is Tⱼ` (any
    /// order, weight 1, no hedges) with `Minimum` or `AlgebraicProduct`. `None` otherwise.
    pub fn table_system(&self) -> Option<TableSystem<7, 7>> {
        if self.inputs.len() != 2
            || self.outputs.len() != 1
            || self.blocks.len() != 1
            || !self.blocks[0].enabled
        {
            return None;
        }
        let var = |v: &InputVariable| -> Option<Variable<7>> {
            let u = Variable::<7>::uniform(v.min, v.max).ok()?;
            let same = v.enabled
                && !v.lock_range
                && v.terms.len() == 7
                && v.terms.iter().zip(u.terms()).all(|(t, m)| t.height == 1.0 && t.shape == shape(m));
            same.then_some(u)
        };
        let (in1, in2) = (var(&self.inputs[0])?, var(&self.inputs[1])?);
        let o = &self.outputs[0];
        if !o.enabled
            || o.lock_range
            || o.lock_previous
            || !matches!(o.defuzzifier, Some(Defuzzifier::WeightedAverage { .. }))
        {
            return None;
        }
        let mut centres = [0.0; 7];
        if o.terms.len() != 7 {
            return None;
        }
        for (c, t) in centres.iter_mut().zip(&o.terms) {
            match t.shape {
                Shape::Constant { value } => *c = value,
                _ => return None,
            }
        }
        let b = &self.blocks[0];
        let tnorm = match b.conjunction? {
            GTNorm::Minimum => TNorm::Min,
            GTNorm::AlgebraicProduct => TNorm::Product,
            _ => return None,
        };
        let mut table = [[u8::MAX; 7]; 7];
        let rules = self.rules_of(0);
        if rules.len() != 49 {
            return None;
        }
        for r in rules {
            let c = self.consequent(r);
            match (self.antecedent(r), c) {
                (
                    [Node::Is { variable: Operand::Input(0), term: i, hedges: h1 }, Node::Is { variable: Operand::Input(1), term: j, hedges: h2 }, Node::And],
                    [Conclusion { output: 0, term: k, hedges: h3 }],
                ) if r.weight == 1.0 && h1.is_empty() && h2.is_empty() && h3.is_empty() => {
                    if table[*j as usize][*i as usize] != u8::MAX {
                        return None;
                    }
                    table[*j as usize][*i as usize] = *k;
                }
                _ => return None,
            }
        }
        let default = if o.default.is_nan() { 0.0 } else { o.default };
        TableSystem::new(in1, in2, &centres, &RuleTable { rows: table }, tnorm, default).ok()
    }
}
