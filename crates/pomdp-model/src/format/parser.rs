//! The `.pomdp` grammar: preamble, start belief, then T/O/R statements,
//! applied as they are read (nothing but the current statement is held).

use std::collections::HashMap;
use std::io::BufRead;
use std::rc::Rc;

use super::lexer::{Keyword, Lexer, Tok, Token};
use super::rewards::{Pattern, RewardStatement, RewardStatements};
use super::rows::{ENTRY_BYTES, Origin, RECORD_BYTES, RowTable};
use crate::limits::{NONZERO_BYTES, OBSERVATION_NONZERO_BYTES, declared_bytes};
use crate::model::PomdpData;
use crate::{CsrMatrix, DEFAULT_TOLERANCE, ModelError, Pomdp, ReadLimits, Space};

/// Parses a whole `.pomdp` text and validates the model, refusing as soon as
/// the model read so far would need more memory than `limits` allow.
pub(crate) fn parse<R: BufRead>(
    reader: R,
    file: &str,
    limits: &ReadLimits,
) -> Result<Pomdp, ModelError> {
    let mut lex = Lexer::new(reader, file);
    let preamble = Preamble::parse(&mut lex, limits)?;
    let mut body = Body::new(&mut lex, preamble, *limits)?;
    body.statements()?;
    body.finish()
}

/// Bytes a declared name costs: the name in the space and in the index, and
/// the index's slot.
fn name_bytes(name: &str) -> u128 {
    2 * name.len() as u128 + 80
}

/// Which set an element reference belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    State,
    Action,
    Observation,
}

impl Kind {
    fn word(self) -> &'static str {
        match self {
            Kind::State => "state",
            Kind::Action => "action",
            Kind::Observation => "observation",
        }
    }
}

/// A declared set: its size, its names and their indices.
#[derive(Debug)]
struct Declared {
    space: Space,
    index: HashMap<String, usize>,
    /// Memory taken by the names ([`name_bytes`] each).
    bytes: u128,
}

/// The five declarations that open a file.
#[derive(Debug, Default)]
struct Preamble {
    discount: Option<f64>,
    cost: Option<bool>,
    states: Option<Declared>,
    actions: Option<Declared>,
    observations: Option<Declared>,
}

impl Preamble {
    fn parse<R: BufRead>(lex: &mut Lexer<R>, limits: &ReadLimits) -> Result<Self, ModelError> {
        let mut pre = Self::default();
        loop {
            let Token { tok, line, column } = lex.peek()?.clone();
            let Tok::Keyword(k) = tok else { break };
            if !matches!(
                k,
                Keyword::Discount
                    | Keyword::Values
                    | Keyword::States
                    | Keyword::Actions
                    | Keyword::Observations
            ) {
                break;
            }
            lex.next_token()?;
            expect_colon(lex, &format!("'{}'", k.as_str()))?;
            let twice =
                || lex.error_at(line, column, format!("'{}:' is declared twice", k.as_str()));
            match k {
                Keyword::Discount => {
                    if pre.discount.is_some() {
                        return Err(twice());
                    }
                    let t = lex.peek()?.clone();
                    let d = signed_number(lex, "the discount")?;
                    if !(0.0..=1.0).contains(&d) {
                        return Err(lex.error_at(
                            t.line,
                            t.column,
                            format!("the discount {d} is outside [0, 1]"),
                        ));
                    }
                    pre.discount = Some(d);
                }
                Keyword::Values => {
                    if pre.cost.is_some() {
                        return Err(twice());
                    }
                    let t = lex.next_token()?;
                    pre.cost = Some(match t.tok {
                        Tok::Keyword(Keyword::Reward) => false,
                        Tok::Keyword(Keyword::Cost) => true,
                        other => {
                            return Err(lex.error_at(
                                t.line,
                                t.column,
                                format!(
                                    "expected 'reward' or 'cost' after 'values:', found {other}"
                                ),
                            ));
                        }
                    });
                }
                _ => {
                    let (slot, kind) = match k {
                        Keyword::States => (&mut pre.states, Kind::State),
                        Keyword::Actions => (&mut pre.actions, Kind::Action),
                        _ => (&mut pre.observations, Kind::Observation),
                    };
                    if slot.is_some() {
                        return Err(twice());
                    }
                    *slot = Some(declare(lex, kind, limits)?);
                }
            }
        }
        Ok(pre)
    }
}

/// `states: N` or `states: name name …`; names are looked up in a hash map,
/// so declaring n names takes O(n) time.
fn declare<R: BufRead>(
    lex: &mut Lexer<R>,
    kind: Kind,
    limits: &ReadLimits,
) -> Result<Declared, ModelError> {
    let t = lex.next_token()?;
    match t.tok {
        Tok::Int(n, _) => match n {
            Some(n) if n > 0 && n <= u32::MAX as usize => Ok(Declared {
                space: Space::numbered(n),
                index: HashMap::new(),
                bytes: 0,
            }),
            _ => Err(lex.error_at(
                t.line,
                t.column,
                format!(
                    "the number of {}s must be between 1 and {}",
                    kind.word(),
                    u32::MAX
                ),
            )),
        },
        Tok::Name(first) => {
            let mut bytes = name_bytes(&first);
            let mut index = HashMap::from([(first.clone(), 0)]);
            let mut names = vec![first];
            while let Tok::Name(_) = &lex.peek()?.tok {
                let t = lex.next_token()?;
                let Tok::Name(n) = t.tok else {
                    unreachable!("peeked a name")
                };
                if index.contains_key(&n) {
                    return Err(lex.error_at(
                        t.line,
                        t.column,
                        format!("the {} name '{n}' is declared twice", kind.word()),
                    ));
                }
                bytes += name_bytes(&n);
                limits
                    .check(bytes, || {
                        format!("{} {} names", names.len() + 1, kind.word())
                    })
                    .map_err(|message| lex.error_at(t.line, t.column, message))?;
                index.insert(n.clone(), names.len());
                names.push(n);
            }
            Ok(Declared {
                space: Space::named(names),
                index,
                bytes,
            })
        }
        other => Err(lex.error_at(
            t.line,
            t.column,
            format!(
                "expected a count or a list of {} names, found {other}",
                kind.word()
            ),
        )),
    }
}

fn expect_colon<R: BufRead>(lex: &mut Lexer<R>, after: &str) -> Result<(), ModelError> {
    let t = lex.next_token()?;
    if t.tok == Tok::Colon {
        Ok(())
    } else {
        Err(lex.error_at(
            t.line,
            t.column,
            format!("expected ':' after {after}, found {}", t.tok),
        ))
    }
}

/// An optionally signed number (rewards, the discount).
fn signed_number<R: BufRead>(lex: &mut Lexer<R>, what: &str) -> Result<f64, ModelError> {
    let mut t = lex.next_token()?;
    let mut sign = 1.0;
    if matches!(t.tok, Tok::Minus | Tok::Plus) {
        if t.tok == Tok::Minus {
            sign = -1.0;
        }
        t = lex.next_token()?;
    }
    match t.tok {
        Tok::Int(_, v) | Tok::Float(v) => Ok(sign * v),
        other => Err(lex.error_at(
            t.line,
            t.column,
            format!("expected a number for {what}, found {other}"),
        )),
    }
}

/// An unsigned number (a probability).
fn probability<R: BufRead>(lex: &mut Lexer<R>, what: &str) -> Result<f64, ModelError> {
    let t = lex.next_token()?;
    match t.tok {
        Tok::Int(_, v) | Tok::Float(v) => Ok(v),
        Tok::Minus | Tok::Plus => Err(lex.error_at(
            t.line,
            t.column,
            format!("expected a probability for {what}, found a sign: probabilities are unsigned numbers"),
        )),
        other => Err(lex.error_at(t.line, t.column, format!("expected a probability for {what}, found {other}"))),
    }
}

/// Whether the next token starts a (possibly signed) number.
fn at_number<R: BufRead>(lex: &mut Lexer<R>) -> Result<bool, ModelError> {
    Ok(matches!(
        lex.peek()?.tok,
        Tok::Int(..) | Tok::Float(_) | Tok::Minus | Tok::Plus
    ))
}

/// Errors when a list of `n` numbers for `what` is followed by yet another number.
fn no_more_numbers<R: BufRead>(lex: &mut Lexer<R>, n: usize, what: &str) -> Result<(), ModelError> {
    if at_number(lex)? {
        let t = lex.peek()?.clone();
        return Err(lex.error_at(
            t.line,
            t.column,
            format!("too many numbers: {what} takes exactly {n}"),
        ));
    }
    Ok(())
}

/// Reads exactly `n` numbers for `what`, handing each to `f(i, value)`; an
/// `Err(message)` from `f` (a memory limit reached) is reported at that number.
fn numbers<R: BufRead>(
    lex: &mut Lexer<R>,
    n: usize,
    signed: bool,
    what: &str,
    mut f: impl FnMut(usize, f64) -> Result<(), String>,
) -> Result<(), ModelError> {
    for i in 0..n {
        let t = lex.peek()?;
        if !t.tok.is_number() && !matches!(t.tok, Tok::Minus | Tok::Plus) {
            let t = t.clone();
            return Err(lex.error_at(
                t.line,
                t.column,
                format!(
                    "expected a number but found {}: {what} takes {n} numbers, {i} given",
                    t.tok
                ),
            ));
        }
        let (line, column) = (t.line, t.column);
        let v = if signed {
            signed_number(lex, what)?
        } else {
            probability(lex, what)?
        };
        f(i, v).map_err(|message| lex.error_at(line, column, message))?;
    }
    no_more_numbers(lex, n, what)
}

/// Which probability table a T or O statement writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Table {
    Transition,
    Observation,
}

/// Everything after the preamble.
struct Body<'l, R: BufRead> {
    lex: &'l mut Lexer<R>,
    states: Declared,
    actions: Declared,
    observations: Declared,
    /// The file has no `observations:` line (an MDP): one observation, always received.
    mdp: bool,
    cost: bool,
    discount: f64,
    start: Vec<f64>,
    start_sparse: Rc<[(u32, f64)]>,
    transitions: RowTable,
    observation_table: RowTable,
    rewards: RewardStatements,
    limits: ReadLimits,
    /// Memory fixed by the declarations (sizes and names).
    fixed_bytes: u128,
    /// Values held by the `R:` statements read so far.
    reward_values: u64,
}

impl<'l, R: BufRead> Body<'l, R> {
    fn new(lex: &'l mut Lexer<R>, pre: Preamble, limits: ReadLimits) -> Result<Self, ModelError> {
        let here = lex.peek()?.clone();
        let missing = |what: &str| {
            lex.error_at(
                here.line,
                here.column,
                format!(
                    "expected a '{what}:' declaration before {}: discount, values, states and actions must all be declared first",
                    here.tok
                ),
            )
        };
        let discount = pre.discount.ok_or_else(|| missing("discount"))?;
        let cost = pre.cost.ok_or_else(|| missing("values"))?;
        let states = pre.states.ok_or_else(|| missing("states"))?;
        let actions = pre.actions.ok_or_else(|| missing("actions"))?;
        let mdp = pre.observations.is_none();
        let observations = pre.observations.unwrap_or(Declared {
            space: Space::numbered(1),
            index: HashMap::new(),
            bytes: 0,
        });
        let (ns, na, nz) = (
            states.space.len(),
            actions.space.len(),
            observations.space.len(),
        );
        let fixed_bytes = declared_bytes(ns, na, nz)
            + ns as u128 * na as u128 * 2 * u128::from(RECORD_BYTES)
            + states.bytes
            + actions.bytes
            + observations.bytes;
        limits
            .check(fixed_bytes, || {
                format!("the declared sizes ({ns} states x {na} actions x {nz} observations)")
            })
            .map_err(|message| lex.error_at(here.line, here.column, message))?;
        let too_big = || {
            lex.error_at(
                here.line,
                here.column,
                format!(
                    "not enough memory for {ns} states x {na} actions: check the declared sizes"
                ),
            )
        };
        let mut start = Vec::new();
        start.try_reserve_exact(ns).map_err(|_| too_big())?;
        start.resize(ns, 1.0 / ns as f64);
        let transitions = RowTable::new(na, ns, ns).ok_or_else(too_big)?;
        let mut observation_table = RowTable::new(na, ns, nz).ok_or_else(too_big)?;
        if mdp {
            for a in 0..na {
                for s in 0..ns {
                    observation_table.set_constant(a, s, 1.0, Origin { line: 0, column: 0 });
                }
            }
        }
        let mut body = Self {
            lex,
            states,
            actions,
            observations,
            mdp,
            cost,
            discount,
            start,
            start_sparse: Rc::from(Vec::new()),
            transitions,
            observation_table,
            rewards: RewardStatements::default(),
            limits,
            fixed_bytes,
            reward_values: 0,
        };
        if body.lex.peek()?.tok == Tok::Keyword(Keyword::Start) {
            body.start()?;
        }
        body.start_sparse = body
            .start
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != 0.0)
            .map(|(i, &p)| (i as u32, p))
            .collect::<Vec<_>>()
            .into();
        Ok(body)
    }

    fn declared(&self, kind: Kind) -> &Declared {
        match kind {
            Kind::State => &self.states,
            Kind::Action => &self.actions,
            Kind::Observation => &self.observations,
        }
    }

    fn error(&self, t: &Token, message: String) -> ModelError {
        self.lex.error_at(t.line, t.column, message)
    }

    /// A name, an index or `*` in a position of `kind`.
    fn pattern(&mut self, kind: Kind) -> Result<Pattern, ModelError> {
        let t = self.lex.next_token()?;
        let d = self.declared(kind);
        let n = d.space.len();
        match &t.tok {
            Tok::Star => Ok(Pattern::All),
            Tok::Int(Some(i), _) if *i < n => Ok(Pattern::One(*i)),
            Tok::Int(_, v) => Err(self.error(
                &t,
                format!(
                    "{} index {v} is out of range: the file declares {n} {}s (0 to {})",
                    kind.word(),
                    kind.word(),
                    n - 1
                ),
            )),
            Tok::Name(name) => match d.index.get(name) {
                Some(&i) => Ok(Pattern::One(i)),
                None => {
                    let hint = if d.space.names().is_some() {
                        String::new()
                    } else {
                        format!(" (the {}s are numbered 0 to {})", kind.word(), n - 1)
                    };
                    Err(self.error(
                        &t,
                        format!("{} '{name}' is not declared{hint}", kind.word()),
                    ))
                }
            },
            other => Err(self.error(
                &t,
                format!(
                    "expected {} (a name, an index or '*'), found {other}",
                    article(kind)
                ),
            )),
        }
    }

    /// `start: …`, `start include: …` or `start exclude: …`.
    fn start(&mut self) -> Result<(), ModelError> {
        let start_tok = self.lex.next_token()?;
        let ns = self.states.space.len();
        let t = self.lex.next_token()?;
        match t.tok {
            Tok::Colon => {
                let next = self.lex.peek()?.clone();
                match next.tok {
                    Tok::Keyword(Keyword::Uniform) => {
                        self.lex.next_token()?;
                        no_more_numbers(self.lex, 0, "'start: uniform'")?;
                    }
                    Tok::Name(_) => {
                        let Pattern::One(s) = self.pattern(Kind::State)? else {
                            unreachable!("a name is one state")
                        };
                        self.start = vec![0.0; ns];
                        self.start[s] = 1.0;
                        no_more_numbers(self.lex, 0, "'start: <state>'")?;
                    }
                    _ => {
                        let mut start = vec![0.0; ns];
                        numbers(self.lex, ns, false, "the start distribution", |i, v| {
                            start[i] = v;
                            Ok(())
                        })?;
                        let sum: f64 = start.iter().sum();
                        if (sum - 1.0).abs() > DEFAULT_TOLERANCE {
                            return Err(self.error(
                                &start_tok,
                                format!(
                                    "the start distribution sums to {sum} (expected 1 within {DEFAULT_TOLERANCE})"
                                ),
                            ));
                        }
                        self.start = start;
                    }
                }
            }
            Tok::Keyword(k @ (Keyword::Include | Keyword::Exclude)) => {
                expect_colon(self.lex, &format!("'start {}'", k.as_str()))?;
                let mut listed = vec![false; ns];
                let mut any = false;
                while matches!(
                    self.lex.peek()?.tok,
                    Tok::Name(_) | Tok::Int(..) | Tok::Star
                ) {
                    let at = self.lex.peek()?.clone();
                    match self.pattern(Kind::State)? {
                        Pattern::One(s) => listed[s] = true,
                        Pattern::All => {
                            return Err(self.error(
                                &at,
                                format!(
                                    "'*' is not supported in 'start {}:': list the states",
                                    k.as_str()
                                ),
                            ));
                        }
                    }
                    any = true;
                }
                if !any {
                    let at = self.lex.peek()?.clone();
                    return Err(self.error(
                        &at,
                        format!(
                            "expected at least one state after 'start {}:', found {}",
                            k.as_str(),
                            at.tok
                        ),
                    ));
                }
                let keep = k == Keyword::Include;
                let support = listed.iter().filter(|&&l| l == keep).count();
                if support == 0 {
                    return Err(
                        self.error(&start_tok, "'start exclude:' excludes every state".into())
                    );
                }
                let p = 1.0 / support as f64;
                self.start = listed
                    .iter()
                    .map(|&l| if l == keep { p } else { 0.0 })
                    .collect();
            }
            ref other => {
                return Err(self.error(
                    &t,
                    format!("expected ':', 'include' or 'exclude' after 'start', found {other}"),
                ));
            }
        }
        Ok(())
    }

    /// The T/O/R statements up to the end of the file.
    fn statements(&mut self) -> Result<(), ModelError> {
        loop {
            let t = self.lex.peek()?.clone();
            match &t.tok {
                Tok::Eof => return Ok(()),
                Tok::Keyword(Keyword::T) => {
                    self.probabilities(Table::Transition)?;
                    self.check_memory(&t)?;
                }
                Tok::Keyword(Keyword::O) if self.mdp => {
                    return Err(self.error(
                        &t,
                        "an O: statement needs an 'observations:' declaration in the preamble"
                            .into(),
                    ));
                }
                Tok::Keyword(Keyword::O) => {
                    self.probabilities(Table::Observation)?;
                    self.check_memory(&t)?;
                }
                Tok::Keyword(Keyword::R) => self.reward()?,
                Tok::Keyword(
                    k @ (Keyword::Discount
                    | Keyword::Values
                    | Keyword::States
                    | Keyword::Actions
                    | Keyword::Observations
                    | Keyword::Start),
                ) => {
                    return Err(self.error(
                        &t,
                        format!(
                            "'{}' must come before the T:, O: and R: statements (and the preamble before 'start')",
                            k.as_str()
                        ),
                    ));
                }
                Tok::Name(name) => {
                    return Err(self.error(
                        &t,
                        format!("unknown keyword '{name}': expected a T:, O: or R: statement"),
                    ));
                }
                other => {
                    return Err(self.error(
                        &t,
                        format!("expected a T:, O: or R: statement, found {other}"),
                    ));
                }
            }
        }
    }

    /// `T:` or `O:` in its single-entry, row or matrix form.
    fn probabilities(&mut self, table: Table) -> Result<(), ModelError> {
        let head = self.lex.next_token()?;
        let origin = Origin {
            line: head.line,
            column: head.column,
        };
        // Static labels: this runs once per statement, so no formatting here.
        let (letter, article, after_head, entry, single, row_label, row_kind, col_kind) =
            match table {
                Table::Transition => (
                    "T",
                    "a",
                    "'T'",
                    "a T: entry",
                    "a single T: entry",
                    "a T: row",
                    Kind::State,
                    Kind::State,
                ),
                Table::Observation => (
                    "O",
                    "an",
                    "'O'",
                    "an O: entry",
                    "a single O: entry",
                    "an O: row",
                    Kind::State,
                    Kind::Observation,
                ),
            };
        let (ns, nc) = (self.states.space.len(), self.declared(col_kind).space.len());
        expect_colon(self.lex, after_head)?;
        let actions = self.pattern(Kind::Action)?.range(self.actions.space.len());
        if self.lex.peek()?.tok == Tok::Colon {
            self.lex.next_token()?;
            let rows = self.pattern(row_kind)?.range(ns);
            if self.lex.peek()?.tok == Tok::Colon {
                self.lex.next_token()?;
                let col = self.pattern(col_kind)?;
                let p = probability(self.lex, entry)?;
                no_more_numbers(self.lex, 1, single)?;
                let tab = self.table_mut(table);
                for a in actions {
                    for s in rows.clone() {
                        match col {
                            Pattern::All => tab.set_constant(a, s, p, origin),
                            Pattern::One(c) => tab.set_entry(a, s, c, p, origin),
                        }
                    }
                }
                return Ok(());
            }
            let next = self.lex.peek()?.clone();
            let row: Rc<[(u32, f64)]> = match next.tok {
                Tok::Keyword(Keyword::Uniform) => {
                    self.lex.next_token()?;
                    let tab = self.table_mut(table);
                    for a in actions {
                        for s in rows.clone() {
                            tab.set_constant(a, s, 1.0 / nc as f64, origin);
                        }
                    }
                    return Ok(());
                }
                Tok::Keyword(Keyword::Reset) if table == Table::Transition => {
                    self.lex.next_token()?;
                    Rc::clone(&self.start_sparse)
                }
                _ if at_number(self.lex)? => {
                    let (limits, in_use) = (self.limits, self.bytes_in_use());
                    let mut pairs = Vec::new();
                    numbers(self.lex, nc, false, row_label, |c, v| {
                        if v != 0.0 {
                            pairs.push((c as u32, v));
                            held(&limits, in_use, pairs.len(), row_label)?;
                        }
                        Ok(())
                    })?;
                    pairs.into()
                }
                ref other => {
                    let words = if table == Table::Transition {
                        "'uniform', 'reset'"
                    } else {
                        "'uniform'"
                    };
                    return Err(self.error(
                        &next,
                        format!("expected ':', {words} or {nc} probabilities for {article} {letter}: row, found {other}"),
                    ));
                }
            };
            let tab = self.table_mut(table);
            for a in actions {
                for s in rows.clone() {
                    tab.set_sparse(a, s, &row, origin);
                }
            }
            return Ok(());
        }
        let next = self.lex.peek()?.clone();
        match next.tok {
            Tok::Keyword(Keyword::Uniform) => {
                self.lex.next_token()?;
                let tab = self.table_mut(table);
                for a in actions {
                    for s in 0..ns {
                        tab.set_constant(a, s, 1.0 / nc as f64, origin);
                    }
                }
            }
            Tok::Keyword(Keyword::Identity) if table == Table::Transition => {
                self.lex.next_token()?;
                let tab = self.table_mut(table);
                for s in 0..ns {
                    let row: Rc<[(u32, f64)]> = Rc::from(vec![(s as u32, 1.0)]);
                    for a in actions.clone() {
                        tab.set_sparse(a, s, &row, origin);
                    }
                }
            }
            _ if at_number(self.lex)? => {
                let what = format!("{article} {letter}: matrix ({ns} x {nc})");
                let (limits, in_use) = (self.limits, self.bytes_in_use());
                let mut pairs = Vec::new();
                let mut rows = Vec::with_capacity(ns);
                let mut nonzeros = 0;
                numbers(self.lex, ns * nc, false, &what, |i, v| {
                    if v != 0.0 {
                        pairs.push(((i % nc) as u32, v));
                        nonzeros += 1;
                        held(&limits, in_use, nonzeros, &what)?;
                    }
                    if i % nc == nc - 1 {
                        rows.push(Rc::<[(u32, f64)]>::from(std::mem::take(&mut pairs)));
                    }
                    Ok(())
                })?;
                let tab = self.table_mut(table);
                for (s, row) in rows.iter().enumerate() {
                    for a in actions.clone() {
                        tab.set_sparse(a, s, row, origin);
                    }
                }
            }
            ref other => {
                let words = if table == Table::Transition {
                    "'uniform', 'identity'"
                } else {
                    "'uniform'"
                };
                return Err(self.error(
                    &next,
                    format!("expected ':', {words} or a {ns} x {nc} matrix of probabilities after '{letter}: <action>', found {other}"),
                ));
            }
        }
        Ok(())
    }

    fn table_mut(&mut self, table: Table) -> &mut RowTable {
        match table {
            Table::Transition => &mut self.transitions,
            Table::Observation => &mut self.observation_table,
        }
    }

    /// `R:` in its single-entry, per-observation row or per-(s', o) matrix form.
    fn reward(&mut self) -> Result<(), ModelError> {
        self.lex.next_token()?;
        expect_colon(self.lex, "'R'")?;
        let (ns, nz) = (self.states.space.len(), self.observations.space.len());
        let sign = if self.cost { -1.0 } else { 1.0 };
        let action = self.pattern(Kind::Action)?;
        let statement = if self.lex.peek()?.tok == Tok::Colon {
            self.lex.next_token()?;
            let state = self.pattern(Kind::State)?;
            if self.lex.peek()?.tok == Tok::Colon {
                self.lex.next_token()?;
                let next_state = self.pattern(Kind::State)?;
                if self.lex.peek()?.tok == Tok::Colon {
                    self.lex.next_token()?;
                    let observation = self.pattern(Kind::Observation)?;
                    let v = signed_number(self.lex, "an R: entry")?;
                    no_more_numbers(self.lex, 1, "a single R: entry")?;
                    RewardStatement::single(action, state, next_state, observation, sign * v)
                } else {
                    let values =
                        self.reward_values(nz, sign, "an R: row (one value per observation)")?;
                    RewardStatement {
                        action,
                        state,
                        next_state,
                        observation: Pattern::All,
                        values,
                        s_stride: 0,
                        next_stride: 0,
                        obs_stride: 1,
                    }
                }
            } else {
                let what = format!("an R: matrix ({ns} next states x {nz} observations)");
                let values = self.reward_values(ns * nz, sign, &what)?;
                RewardStatement {
                    action,
                    state,
                    next_state: Pattern::All,
                    observation: Pattern::All,
                    values,
                    s_stride: 0,
                    next_stride: nz,
                    obs_stride: 1,
                }
            }
        } else if self.mdp {
            let what = format!("an MDP R: matrix ({ns} x {ns})");
            let values = self.reward_values(ns * ns, sign, &what)?;
            RewardStatement {
                action,
                state: Pattern::All,
                next_state: Pattern::All,
                observation: Pattern::All,
                values,
                s_stride: ns,
                next_stride: 1,
                obs_stride: 0,
            }
        } else {
            let t = self.lex.peek()?.clone();
            return Err(self.error(
                &t,
                format!("expected ':' after 'R: <action>', found {} (the 'R: <action>' matrix form is only for MDP files)", t.tok),
            ));
        };
        self.rewards.push(statement);
        Ok(())
    }

    /// Reads the `n` values of an `R:` statement, refusing first (at the
    /// statement's values) when holding them would pass the memory limit.
    fn reward_values(&mut self, n: usize, sign: f64, what: &str) -> Result<Vec<f64>, ModelError> {
        let at = self.lex.peek()?.clone();
        let needed = self.bytes_in_use() + n as u128 * 8;
        self.limits
            .check(needed, || format!("{what}: {n} reward values"))
            .map_err(|message| self.error(&at, message))?;
        let mut values = Vec::new();
        numbers(self.lex, n, true, what, |_, v| {
            values.push(sign * v);
            Ok(())
        })?;
        self.reward_values += n as u64;
        Ok(values)
    }

    /// The memory the model read so far will need once built: the declared
    /// sizes, the reward values, the non-zeros T and O can have at most, and
    /// the single entries held while reading.
    fn bytes_in_use(&self) -> u128 {
        let (t, o) = (&self.transitions, &self.observation_table);
        self.fixed_bytes
            + u128::from(self.reward_values) * 8
            + u128::from(t.nonzero_bound()) * u128::from(NONZERO_BYTES)
            + u128::from(o.nonzero_bound()) * u128::from(OBSERVATION_NONZERO_BYTES)
            + u128::from(t.entries() + o.entries()) * u128::from(ENTRY_BYTES)
    }

    /// Refuses, at the statement starting at `at`, a model that has grown
    /// past the memory limit.
    fn check_memory(&self, at: &Token) -> Result<(), ModelError> {
        let (t, o) = (&self.transitions, &self.observation_table);
        self.limits
            .check(self.bytes_in_use(), || {
                format!(
                    "the model as read up to this statement ({} transition and {} observation non-zeros at most, {} reward values)",
                    t.nonzero_bound(),
                    o.nonzero_bound(),
                    self.reward_values
                )
            })
            .map_err(|message| self.error(at, message))
    }

    /// Builds the final matrices, checks every row with the line that last
    /// wrote it, reduces the rewards and validates the model.
    fn finish(self) -> Result<Pomdp, ModelError> {
        let end = self.lex.peek()?.clone();
        let na = self.actions.space.len();
        let transitions: Vec<CsrMatrix> = (0..na).map(|a| self.transitions.matrix(a)).collect();
        let observation_model: Vec<CsrMatrix> =
            (0..na).map(|a| self.observation_table.matrix(a)).collect();
        for (letter, kind, row_kind, table, mats) in [
            ("T", "transition", "state", &self.transitions, &transitions),
            (
                "O",
                "observation",
                "next state",
                &self.observation_table,
                &observation_model,
            ),
        ] {
            for (a, m) in mats.iter().enumerate() {
                for (s, _, vals) in m.rows() {
                    let sum = vals.iter().sum::<f64>() + 0.0;
                    if (sum - 1.0).abs() <= DEFAULT_TOLERANCE {
                        continue;
                    }
                    let origin = table.origin(a, s);
                    let (line, column, note) = if origin.line == 0 {
                        (
                            end.line,
                            end.column,
                            format!("; no {letter}: statement sets this row"),
                        )
                    } else {
                        (origin.line, origin.column, String::new())
                    };
                    return Err(self.lex.error_at(
                        line,
                        column,
                        format!(
                            "{kind} row for action {}, {row_kind} {} sums to {sum} (expected 1 within {DEFAULT_TOLERANCE}){note}",
                            self.actions.space.describe(a),
                            self.states.space.describe(s),
                        ),
                    ));
                }
            }
        }
        let max_terms = self.limits.max_reward_terms();
        let rewards = self
            .rewards
            .expected(&transitions, &observation_model, max_terms)
            .map_err(|terms| {
                self.lex.error_at(
                    end.line,
                    end.column,
                    format!(
                        "reducing the R: statements to R(s,a) would take {terms} terms \
                         (one per reachable state, action, next state and observation), \
                         above the reader's limit of {max_terms} (the caller can raise it: \
                         pomdp_model::ReadLimits::reward_terms)"
                    ),
                )
            })?;
        let data = PomdpData {
            states: self.states.space,
            actions: self.actions.space,
            observations: self.observations.space,
            discount: self.discount,
            transitions,
            observation_model,
            rewards,
            initial_belief: self.start,
        };
        Pomdp::from_data(data, DEFAULT_TOLERANCE)
    }
}

/// `Err(message)` when `count` more sparse entries of `what`, read into a
/// model already needing `in_use` bytes, pass the limit.
fn held(limits: &ReadLimits, in_use: u128, count: usize, what: &str) -> Result<(), String> {
    limits.check(in_use + count as u128 * u128::from(ENTRY_BYTES), || {
        format!("{what} with {count} non-zeros")
    })
}

fn article(kind: Kind) -> &'static str {
    match kind {
        Kind::State => "a state",
        Kind::Action => "an action",
        Kind::Observation => "an observation",
    }
}
