//! Expressions of case files (`"sin(2*pi*x) * exp(-t)"`), parsed once by `exmex` and evaluated
//! at particles. Variables are `x`, `y` and, where the key allows it, `t`; the constants `pi` and
//! `Re` (the case's Reynolds number) may be used everywhere.

use exmex::prelude::*;
use exmex::{literal_matcher_from_pattern, FlatEx, FloatOpsFactory, MatchLiteral};

// numbers as TOML writes them, with an optional exponent (`1.5e-3`); exmex's default has none
literal_matcher_from_pattern!(
    NumberWithExponent,
    r"^(\.?[0-9]+(\.[0-9]*)?([eE][+-]?[0-9]+)?)"
);

type Flat = FlatEx<f64, FloatOpsFactory<f64>, NumberWithExponent>;

/// What an expression's variables stand for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    X,
    Y,
    T,
    Constant(f64),
}

/// A parsed expression in `x, y` (and `t`).
#[derive(Clone)]
pub struct Expression {
    text: String,
    flat: Flat,
    slots: Vec<Slot>,
}

impl std::fmt::Debug for Expression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Expression({:?})", self.text)
    }
}

impl PartialEq for Expression {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text && self.slots == other.slots
    }
}

/// At most this many characters in one expression: parsing takes time growing faster than the
/// length (10,000 terms take 3.5 s), and a field of hundreds of terms is evaluated at every
/// particle and step.
pub const MAX_EXPRESSION_LENGTH: usize = 4096;

impl Expression {
    /// Parses `text`; `time` says whether `t` may appear; `re` is the value of `Re`. The error
    /// is a sentence for the user.
    pub fn parse(text: &str, time: bool, re: f64) -> Result<Self, String> {
        if text.len() > MAX_EXPRESSION_LENGTH {
            return Err(format!(
                "the expression has {} characters; at most {MAX_EXPRESSION_LENGTH}",
                text.len()
            ));
        }
        let flat = Flat::parse(text)
            .map_err(|e| format!("`{text}` is not a valid expression: {}", e.msg()))?;
        let slots = flat
            .var_names()
            .iter()
            .map(|v| match v.as_str() {
                "x" => Ok(Slot::X),
                "y" => Ok(Slot::Y),
                "t" if time => Ok(Slot::T),
                "pi" => Ok(Slot::Constant(std::f64::consts::PI)),
                "Re" => Ok(Slot::Constant(re)),
                other => {
                    let allowed = if time { "x, y, t" } else { "x, y" };
                    Err(format!(
                        "`{text}` uses the unknown variable `{other}` (allowed: {allowed}, \
                         and the constants pi, Re)"
                    ))
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            text: text.to_string(),
            flat,
            slots,
        })
    }

    /// A constant.
    pub fn constant(value: f64) -> Self {
        Self::parse(&format!("{value:e}"), false, 0.0).expect("a number parses")
    }

    /// The source text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The value at `(x, y)` and time `t` (NaN if the evaluation fails).
    pub fn eval(&self, x: f64, y: f64, t: f64) -> f64 {
        let mut vars = [0.0; 8];
        let n = self.slots.len().min(vars.len());
        for (v, s) in vars.iter_mut().zip(&self.slots) {
            *v = match *s {
                Slot::X => x,
                Slot::Y => y,
                Slot::T => t,
                Slot::Constant(c) => c,
            };
        }
        self.flat.eval(&vars[..n]).unwrap_or(f64::NAN)
    }

    /// True when the value does not depend on `x`, `y` or `t`.
    pub fn is_constant(&self) -> bool {
        self.slots.iter().all(|s| matches!(s, Slot::Constant(_)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variables_constants_and_errors() {
        let e = Expression::parse(
            "-exp(-8*pi^2*t/Re) * cos(2*pi*x) * sin(2*pi*y)",
            true,
            100.0,
        )
        .unwrap();
        let b = -8.0 * std::f64::consts::PI.powi(2) / 100.0;
        let expect = -(b * 0.3f64).exp() * (0.2 * std::f64::consts::TAU).cos() * 0.0f64.sin();
        assert!((e.eval(0.2, 0.0, 0.3) - expect).abs() < 1e-15);
        let e = Expression::parse("8/Re", false, 1.25e-2).unwrap();
        assert!(e.is_constant() && e.eval(0.0, 0.0, 0.0) == 8.0 / 1.25e-2);
        let err = Expression::parse("x + t", false, 1.0).unwrap_err();
        assert!(err.contains("unknown variable `t`"), "{err}");
        let err = Expression::parse("sin(x", true, 1.0).unwrap_err();
        assert!(err.contains("not a valid expression"), "{err}");
        assert!(Expression::parse("ln(x)", false, 1.0)
            .unwrap()
            .eval(-1.0, 0.0, 0.0)
            .is_nan());
        assert_eq!(Expression::constant(0.25).eval(9.0, 9.0, 9.0), 0.25);
        let e = Expression::parse("1.5e-3 * x + 2E+1", false, 1.0).unwrap();
        assert_eq!(e.eval(2.0, 0.0, 0.0), 1.5e-3 * 2.0 + 20.0);
    }

    /// Parsing time grows faster than the length (5e4 terms took 14.5 s): the length is capped
    /// before parsing, and the longest accepted expression parses at once.
    #[test]
    fn long_expressions_are_refused_before_parsing() {
        let terms = |n: usize| vec!["x"; n].join("+");
        let longest = terms(MAX_EXPRESSION_LENGTH / 2);
        let start = std::time::Instant::now();
        assert!(Expression::parse(&longest, false, 1.0).is_ok());
        assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
        let err = Expression::parse(&terms(200_000), false, 1.0).unwrap_err();
        assert!(err.contains("399999 characters; at most 4096"), "{err}");
        let nested = format!("{}x{}", "(".repeat(2000), ")".repeat(2000));
        assert!(Expression::parse(&nested, false, 1.0).is_ok());
    }
}
