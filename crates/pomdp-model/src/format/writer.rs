//! Writes a model as `.pomdp` text that reads back to the same model.
//!
//! Numbers use Rust's shortest round-trip formatting (`{:?}`), so every
//! probability and reward reads back bit for bit. Names are written when the
//! model has them. Transitions and observations are written entry by entry
//! (`T: a : s : s' p`), rewards as `R: a : s : * : * v`, and the start belief
//! as a full vector.

use std::io::Write;

use super::lexer::is_reserved;
use crate::{ModelError, Pomdp, Space};

/// Writes `model` to `out`.
pub(crate) fn write<W: Write>(model: &Pomdp, out: &mut W, file: &str) -> Result<(), ModelError> {
    for (what, names) in [
        ("state", model.states()),
        ("action", model.actions()),
        ("observation", model.observations()),
    ] {
        check_names(what, names)?;
    }
    let io = |source| ModelError::Io {
        path: file.to_owned(),
        source,
    };
    write_all(model, out).map_err(io)
}

fn write_all<W: Write>(model: &Pomdp, out: &mut W) -> std::io::Result<()> {
    let (states, actions, observations) = (model.states(), model.actions(), model.observations());
    writeln!(out, "# Written by pomdp-model (beliefcomp).")?;
    writeln!(out, "discount: {:?}", model.discount())?;
    writeln!(out, "values: reward")?;
    declare(out, "states", states)?;
    declare(out, "actions", actions)?;
    declare(out, "observations", observations)?;
    write!(out, "start:")?;
    for (i, &p) in model.initial_belief().iter().enumerate() {
        if i % 16 == 0 {
            writeln!(out)?;
        } else {
            write!(out, " ")?;
        }
        number(out, p)?;
    }
    writeln!(out)?;
    for a in 0..model.n_actions() {
        let an = label(actions, a);
        writeln!(out)?;
        for (s, cols, vals) in model.transition(a).rows() {
            let sn = label(states, s);
            for (&c, &v) in cols.iter().zip(vals) {
                writeln!(out, "T: {an} : {sn} : {} {v:?}", label(states, c as usize))?;
            }
        }
        for (s, cols, vals) in model.observation(a).rows() {
            let sn = label(states, s);
            for (&c, &v) in cols.iter().zip(vals) {
                writeln!(
                    out,
                    "O: {an} : {sn} : {} {v:?}",
                    label(observations, c as usize)
                )?;
            }
        }
        for s in 0..model.n_states() {
            let r = model.reward(s, a);
            if r != 0.0 {
                writeln!(out, "R: {an} : {} : * : * {r:?}", label(states, s))?;
            }
        }
    }
    out.flush()
}

fn declare<W: Write>(out: &mut W, keyword: &str, space: &Space) -> std::io::Result<()> {
    match space.names() {
        Some(names) => writeln!(out, "{keyword}: {}", names.join(" ")),
        None => writeln!(out, "{keyword}: {}", space.len()),
    }
}

fn number<W: Write>(out: &mut W, v: f64) -> std::io::Result<()> {
    if v == 0.0 {
        write!(out, "0")
    } else {
        write!(out, "{v:?}")
    }
}

fn label(space: &Space, i: usize) -> std::borrow::Cow<'_, str> {
    match space.names() {
        Some(names) => std::borrow::Cow::Borrowed(names[i].as_str()),
        None => std::borrow::Cow::Owned(i.to_string()),
    }
}

/// Names must be identifiers of the format (a letter, then letters, digits,
/// `-` or `_`), not reserved words, and distinct.
fn check_names(space: &'static str, names: &Space) -> Result<(), ModelError> {
    let Some(names) = names.names() else {
        return Ok(());
    };
    let mut seen = std::collections::HashSet::new();
    for name in names {
        let mut chars = name.chars();
        let valid = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            && !is_reserved(name);
        if !valid {
            return Err(ModelError::UnwritableName {
                space,
                name: name.clone(),
            });
        }
        if !seen.insert(name.as_str()) {
            return Err(ModelError::DuplicateName {
                space,
                name: name.clone(),
            });
        }
    }
    Ok(())
}
