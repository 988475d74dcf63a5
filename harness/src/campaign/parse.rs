//! Reading a campaign spec's values: positive settings, numeric axes (lists or ranges) and
//! names; every error names the spec file, the line and the key.

use super::{CampaignError, Result};
use std::path::Path;
use toml::Spanned;

type Span = std::ops::Range<usize>;

/// A TOML number as f64 (integers included).
fn number(x: &toml::Value) -> Option<f64> {
    match x {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The spec being read: its file (for messages) and text (for line numbers).
pub(super) struct Ctx<'a> {
    pub path: &'a Path,
    pub text: &'a str,
}

impl Ctx<'_> {
    pub fn line(&self, at: usize) -> usize {
        self.text[..at.min(self.text.len())].bytes().filter(|&b| b == b'\n').count() + 1
    }
    pub fn err<T>(&self, span: Span, key: &str, msg: impl std::fmt::Display) -> Result<T> {
        Err(CampaignError::Spec(format!("{}:{}: `{key}`: {msg}", self.path.display(), self.line(span.start))))
    }
    pub fn positive(&self, v: &Option<Spanned<f64>>, key: &str, default: f64) -> Result<f64> {
        match v {
            None => Ok(default),
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => Ok(*s.get_ref()),
            Some(s) => self.err(s.span(), key, format!("{} must be finite and > 0", s.get_ref())),
        }
    }
    /// A numeric axis: a list of numbers or a range table; values within [lo, hi].
    pub fn numbers(&self, v: &Spanned<toml::Value>, key: &str, lo: f64, hi: f64) -> Result<Vec<f64>> {
        let vals: Vec<f64> = match v.get_ref() {
            toml::Value::Array(a) => self.list(a, v.span(), key)?,
            toml::Value::Table(t) => self.range(t, v.span(), key)?,
            other => {
                return self.err(
                    v.span(),
                    key,
                    format!("expected a list of numbers or a range table, found `{other}`"),
                )
            }
        };
        if vals.is_empty() {
            return self.err(v.span(), key, "an axis needs at least one value");
        }
        for &x in &vals {
            if !(x >= lo && x <= hi) {
                return self.err(v.span(), key, format!("value {x} outside the allowed range [{lo}, {hi}]"));
            }
        }
        Ok(vals)
    }

    /// A list of numbers.
    fn list(&self, a: &[toml::Value], span: Span, key: &str) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(a.len());
        for (k, x) in a.iter().enumerate() {
            match number(x) {
                Some(f) => out.push(f),
                None => return self.err(span, key, format!("element {} `{x}` is not a number", k + 1)),
            }
        }
        Ok(out)
    }

    /// A range table `{ from, to, count }` (count points, ends included) or `{ from, to, step }`.
    fn range(&self, t: &toml::Table, span: Span, key: &str) -> Result<Vec<f64>> {
        for k in t.keys() {
            if !["from", "to", "count", "step"].contains(&k.as_str()) {
                return self.err(
                    span,
                    key,
                    format!("unknown range key `{k}` (allowed: from, to, count, step)"),
                );
            }
        }
        let get = |k: &str| t.get(k).map(|x| number(x).ok_or(()));
        let (from, to) = match (get("from"), get("to")) {
            (Some(Ok(a)), Some(Ok(b))) => (a, b),
            _ => return self.err(span, key, "a range needs numbers `from` and `to`"),
        };
        if !(from.is_finite() && to.is_finite()) {
            return self.err(span, key, "range ends must be finite");
        }
        match (get("count"), get("step")) {
            (Some(Ok(c)), None) => {
                if !(c >= 1.0 && c.fract() == 0.0 && c <= 1e7) || (c == 1.0 && from != to) {
                    return self.err(
                        span,
                        key,
                        format!("count = {c}: must be an integer in [2, 1e7] (1 only when from = to)"),
                    );
                }
                let n = c as usize;
                Ok((0..n)
                    .map(|k| {
                        if n == 1 {
                            from
                        } else if k + 1 == n {
                            to
                        } else {
                            from + (to - from) * k as f64 / (n - 1) as f64
                        }
                    })
                    .collect())
            }
            (None, Some(Ok(h))) => {
                let n = ((to - from) / h + 1e-9).floor();
                if !(h.is_finite() && h != 0.0 && (0.0..1e7).contains(&n)) {
                    return self.err(
                        span,
                        key,
                        format!(
                            "step = {h}: must be non-zero, pointing from `from` to `to`, giving < 1e7 points"
                        ),
                    );
                }
                Ok((0..=n as usize).map(|k| from + h * k as f64).collect())
            }
            _ => self.err(span, key, "a range needs exactly one of `count` or `step` (numbers)"),
        }
    }

    /// A list of names from `allowed` (case-insensitive).
    pub fn names<T: Copy>(
        &self,
        v: &Spanned<Vec<Spanned<String>>>,
        key: &str,
        allowed: &[(&str, T)],
    ) -> Result<Vec<T>> {
        if v.get_ref().is_empty() {
            return self.err(v.span(), key, "an axis needs at least one value");
        }
        v.get_ref()
            .iter()
            .map(|s| {
                allowed
                    .iter()
                    .find(|(n, _)| n.eq_ignore_ascii_case(s.get_ref()))
                    .map(|(_, t)| *t)
                    .map_or_else(
                        || {
                            let names: Vec<&str> = allowed.iter().map(|(n, _)| *n).collect();
                            self.err(
                                s.span(),
                                key,
                                format!("unknown value `{}` (allowed: {})", s.get_ref(), names.join(", ")),
                            )
                        },
                        Ok,
                    )
            })
            .collect()
    }
}
