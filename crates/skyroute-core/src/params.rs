//! Planner parameters by name, as the scenario's `[planner.params]`, Python keyword
//! arguments and the CLI give them.
//!
//! Every parameter is declared once, as a [`ParamSpec`]: its name (with its unit, as in
//! `step_m`), the older names that stay as aliases, what it holds and accepts
//! ([`ParamKind`]: its default and range), its unit and a one-line doc. A planner reads
//! its plain struct of documented defaults through the declarations with a
//! [`ParamReader`], which validates each value from its declaration and rejects unknown
//! names, naming the parameter. The declarations are what `skyroute planners --json`
//! prints and what the parameter tables of the docs are written from
//! ([`crate::planners::declared`]).
//!
//! ```
//! use skyroute_core::params::{ParamKind, ParamReader, ParamSpec, ParamValue, Params, Range};
//! const STEP: ParamSpec = ParamSpec {
//!     name: "step_m",
//!     aliases: &["step"],
//!     kind: ParamKind::number(0.5, Range::POSITIVE),
//!     unit: "m",
//!     doc: "the length of one step",
//! };
//! let mut p = Params::new();
//! p.insert("step".into(), ParamValue::Float(0.25)); // the old name still reads
//! let mut r = ParamReader::new(&p);
//! assert_eq!(r.number(&STEP).unwrap(), 0.25);
//! r.finish().unwrap();
//!
//! p.insert("step".into(), ParamValue::Float(-1.0));
//! let err = ParamReader::new(&p).number(&STEP).unwrap_err().to_string();
//! assert!(err.contains("step") && err.contains("must be > 0"), "{err}");
//! ```

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// One parameter value.
#[derive(Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// `true` / `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A number.
    Float(f64),
    /// A string.
    Str(String),
}

/// Shown as the value itself (`2.0`, `true`, `"x_axis"`), as error messages quote it.
impl std::fmt::Debug for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Float(x) => write!(f, "{x:?}"),
            ParamValue::Str(s) => write!(f, "{s:?}"),
        }
    }
}

/// Parameters by name.
pub type Params = BTreeMap<String, ParamValue>;

/// A default: a fixed value, or a rule computed from other parameters or the scenario
/// (`"step_m"`, `"2 * step_m"`, `"none"`), which the reader passes in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fallback<T: 'static> {
    /// This value.
    Value(T),
    /// Computed by the planner, as the text says.
    Rule(&'static str),
}

/// The interval a number must lie in: each end open, closed or absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The lower end and whether it is allowed.
    pub lo: Option<(f64, bool)>,
    /// The upper end and whether it is allowed.
    pub hi: Option<(f64, bool)>,
}

impl Range {
    /// Any finite number.
    pub const ANY: Range = Range { lo: None, hi: None };
    /// `> 0`.
    pub const POSITIVE: Range = Range { lo: Some((0.0, false)), hi: None };
    /// `>= 0`.
    pub const NON_NEGATIVE: Range = Range { lo: Some((0.0, true)), hi: None };

    /// `>= lo`.
    pub const fn at_least(lo: f64) -> Range {
        Range { lo: Some((lo, true)), hi: None }
    }

    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range { lo: Some((lo, true)), hi: Some((hi, true)) }
    }

    /// `(lo, hi]`.
    pub const fn left_open(lo: f64, hi: f64) -> Range {
        Range { lo: Some((lo, false)), hi: Some((hi, true)) }
    }

    /// True when `v` lies in the range.
    pub fn contains(&self, v: f64) -> bool {
        let lo_ok = match self.lo {
            None => true,
            Some((a, true)) => v >= a,
            Some((a, false)) => v > a,
        };
        let hi_ok = match self.hi {
            None => true,
            Some((b, true)) => v <= b,
            Some((b, false)) => v < b,
        };
        lo_ok && hi_ok
    }

    /// The range as a condition: `> 0`, `>= 1`, `in [0, 1]`, `in (0, 90]`.
    pub fn describe(&self) -> String {
        match (self.lo, self.hi) {
            (None, None) => "finite".into(),
            (Some((a, incl)), None) => format!("{} {a}", if incl { ">=" } else { ">" }),
            (None, Some((b, incl))) => format!("{} {b}", if incl { "<=" } else { "<" }),
            (Some((a, ai)), Some((b, bi))) => {
                format!("in {}{a}, {b}{}", if ai { "[" } else { "(" }, if bi { "]" } else { ")" })
            }
        }
    }
}

/// What a declared parameter holds, with its default and the values it accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    /// A finite number in `range`.
    Number {
        /// Its default.
        default: Fallback<f64>,
        /// The values allowed.
        range: Range,
    },
    /// An integer `>= min`.
    Integer {
        /// Its default.
        default: i64,
        /// The smallest value allowed.
        min: i64,
    },
    /// `true` or `false`.
    Flag {
        /// Its default.
        default: bool,
    },
    /// One word of `options`.
    Word {
        /// Its default.
        default: Fallback<&'static str>,
        /// The words allowed.
        options: &'static [&'static str],
    },
}

impl ParamKind {
    /// A number with a fixed default.
    pub const fn number(default: f64, range: Range) -> ParamKind {
        ParamKind::Number { default: Fallback::Value(default), range }
    }

    /// A number whose default the planner computes, as `rule` says.
    pub const fn number_by(rule: &'static str, range: Range) -> ParamKind {
        ParamKind::Number { default: Fallback::Rule(rule), range }
    }

    /// The kind's name in the JSON of the declarations.
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamKind::Number { .. } => "number",
            ParamKind::Integer { .. } => "integer",
            ParamKind::Flag { .. } => "flag",
            ParamKind::Word { .. } => "word",
        }
    }

    /// The default as the docs show it (`0.5`, `true`, `tangent`, or the rule).
    pub fn default_text(&self) -> String {
        match self {
            ParamKind::Number { default: Fallback::Value(v), .. } => format!("{v}"),
            ParamKind::Number { default: Fallback::Rule(r), .. } => (*r).into(),
            ParamKind::Integer { default, .. } => format!("{default}"),
            ParamKind::Flag { default } => format!("{default}"),
            ParamKind::Word { default: Fallback::Value(w), .. } => (*w).into(),
            ParamKind::Word { default: Fallback::Rule(r), .. } => (*r).into(),
        }
    }

    /// The values allowed, as the docs show them (`> 0`, `in [0, 1]`, `tangent | x_axis`).
    pub fn allowed_text(&self) -> String {
        match self {
            ParamKind::Number { range, .. } => range.describe(),
            ParamKind::Integer { min, .. } => format!(">= {min}"),
            ParamKind::Flag { .. } => "true | false".into(),
            ParamKind::Word { options, .. } => options.join(" | "),
        }
    }
}

/// A declared parameter. A planner declares each of its parameters once and reads it
/// through the declaration, which validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// The parameter's name in `[planner.params]` (with its unit where it has one).
    pub name: &'static str,
    /// Older names that still read (given with the name, it is an error).
    pub aliases: &'static [&'static str],
    /// What it holds, its default and the values it accepts.
    pub kind: ParamKind,
    /// Its unit (`""`: none).
    pub unit: &'static str,
    /// What it does, in one line.
    pub doc: &'static str,
}

impl ParamSpec {
    /// The name and the aliases.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        std::iter::once(self.name).chain(self.aliases.iter().copied())
    }

    /// The declaration as JSON: `name`, `aliases`, `type`, `default`, `allowed`, `unit`,
    /// `doc` (and `min`/`max`, `options` where they apply).
    pub fn to_json(&self) -> serde_json::Value {
        let mut o = serde_json::json!({
            "name": self.name,
            "aliases": self.aliases,
            "type": self.kind.type_name(),
            "default": self.kind.default_text(),
            "allowed": self.kind.allowed_text(),
            "unit": self.unit,
            "doc": self.doc,
        });
        match self.kind {
            ParamKind::Number { default: Fallback::Value(v), .. } => o["default_value"] = serde_json::json!(v),
            ParamKind::Integer { default, .. } => o["default_value"] = serde_json::json!(default),
            ParamKind::Flag { default } => o["default_value"] = serde_json::json!(default),
            ParamKind::Word { default: Fallback::Value(w), .. } => o["default_value"] = serde_json::json!(w),
            _ => {}
        }
        if let ParamKind::Word { options, .. } = self.kind {
            o["options"] = serde_json::json!(options);
        }
        o
    }
}

/// True when `name` is the name or an alias of one of `specs`.
pub fn declares(specs: &[ParamSpec], name: &str) -> bool {
    specs.iter().any(|s| s.names().any(|n| n == name))
}

/// The entries of `params` that `specs` declare (by name or alias).
pub fn select(params: &Params, specs: &[ParamSpec]) -> Params {
    params.iter().filter(|(k, _)| declares(specs, k)).map(|(k, v)| (k.clone(), v.clone())).collect()
}

/// `heuristic_weight`: the grid searches' `f = g + w * h`, `w >= 1`, validated here once
/// for every planner that searches a grid.
pub const HEURISTIC_WEIGHT: ParamSpec = ParamSpec {
    name: "heuristic_weight",
    aliases: &[],
    kind: ParamKind::number(1.0, Range::at_least(1.0)),
    unit: "",
    doc: "A*'s heuristic weight: f = g + w * h (1: optimal paths, more trades optimality for speed; \
          not given, the sparse lattice takes 1.01, docs/scale.md)",
};

/// `corner_cutting`: diagonal moves past blocked corners.
pub const CORNER_CUTTING: ParamSpec = ParamSpec {
    name: "corner_cutting",
    aliases: &[],
    kind: ParamKind::Flag { default: false },
    unit: "",
    doc: "allow a diagonal move past a blocked corner",
};

/// The grid-search parameters `astar` and the `hybrid`'s A* share (`theta_star` reads the
/// weight; its links are any-angle, so corners are its link test's).
pub const GRID_SEARCH_PARAMS: [ParamSpec; 2] = [HEURISTIC_WEIGHT, CORNER_CUTTING];

/// `grid`: the lattice a grid search (`astar`, `theta_star`, the `hybrid`'s escapes) runs
/// on, by name: the dense grid rasterised over the whole world, the sparse lattice
/// evaluated on demand (`planners::sparse_lattice`), or the choice by the world's size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GridChoice {
    /// `"dense"`: the world rasterised at `world.resolution` before the search.
    Dense,
    /// `"sparse"`: lattice nodes evaluated and stored only when the search reaches them.
    Sparse,
    /// `"auto"` (the default): sparse on a large analytic world, else dense.
    #[default]
    Auto,
}

/// The names [`GridChoice`] reads, in its order.
pub const GRID_CHOICES: [&str; 3] = ["dense", "sparse", "auto"];

/// `grid`: the declaration [`GridChoice::read`] reads.
pub const GRID: ParamSpec = ParamSpec {
    name: "grid",
    aliases: &[],
    kind: ParamKind::Word { default: Fallback::Value("auto"), options: &GRID_CHOICES },
    unit: "",
    doc: "the lattice searched: dense (rasterised first), sparse (nodes evaluated on demand), \
          auto (sparse above 2^20 nodes of an analytic world; docs/scale.md)",
};

impl GridChoice {
    /// Reads `grid` from `r` (default `"auto"`); any other word is an error naming
    /// `planner.params.grid`.
    ///
    /// ```
    /// use skyroute_core::params::{GridChoice, ParamReader, ParamValue, Params};
    /// let mut p = Params::new();
    /// assert_eq!(GridChoice::read(&mut ParamReader::new(&p)).unwrap(), GridChoice::Auto);
    /// p.insert("grid".into(), ParamValue::Str("octree".into()));
    /// let e = GridChoice::read(&mut ParamReader::new(&p)).unwrap_err();
    /// assert_eq!(e.to_string(), "planner.params.grid = \"octree\": must be one of dense, sparse, auto");
    /// ```
    pub fn read(r: &mut ParamReader) -> Result<Self> {
        Ok(match r.word(&GRID)?.as_str() {
            "dense" => GridChoice::Dense,
            "sparse" => GridChoice::Sparse,
            _ => GridChoice::Auto,
        })
    }
}

/// Reads parameters through their declarations: each value is looked up by its name or
/// an alias, checked against its kind and range, and the defaults filled in; what was
/// given and never read is an error ([`ParamReader::finish`]).
pub struct ParamReader<'a> {
    params: &'a Params,
    used: BTreeSet<&'static str>,
    known: BTreeSet<&'static str>,
    given: BTreeMap<&'static str, &'a str>,
}

impl<'a> ParamReader<'a> {
    /// A reader over `params`.
    pub fn new(params: &'a Params) -> Self {
        ParamReader { params, used: BTreeSet::new(), known: BTreeSet::new(), given: BTreeMap::new() }
    }

    /// The name `spec` was given as (an alias, or its name): what an error about its
    /// value names, so the message speaks the user's words.
    pub fn given_name(&self, spec: &ParamSpec) -> &'a str {
        self.given.get(spec.name).copied().unwrap_or(spec.name)
    }

    /// The value given for `spec` (by its name or one alias) and the name it was given as.
    fn lookup(&mut self, spec: &ParamSpec) -> Result<Option<(&'a str, &'a ParamValue)>> {
        self.known.insert(spec.name);
        let mut found: Option<(&'a str, &'a ParamValue)> = None;
        for n in spec.names() {
            self.used.insert(n);
            if let Some((k, v)) = self.params.get_key_value(n) {
                if let Some((first, _)) = found {
                    return Err(Error::param(
                        spec.name,
                        v,
                        format!("is given twice, as `{first}` and as `{k}` (`{}` is the current name)", spec.name),
                    ));
                }
                found = Some((k.as_str(), v));
            }
        }
        if let Some((k, _)) = found {
            self.given.insert(spec.name, k);
        }
        Ok(found)
    }

    fn mismatch(spec: &ParamSpec, what: &str) -> Error {
        Error::param(spec.name, "declared", format!("is declared as a {}, read as a {what}", spec.kind.type_name()))
    }

    /// A number with a fixed default ([`ParamKind::number`]).
    pub fn number(&mut self, spec: &ParamSpec) -> Result<f64> {
        match spec.kind {
            ParamKind::Number { default: Fallback::Value(d), .. } => self.number_or(spec, d),
            _ => Err(Self::mismatch(spec, "number with a fixed default")),
        }
    }

    /// A number whose default the caller computes (`default`, by the declared rule).
    pub fn number_or(&mut self, spec: &ParamSpec, default: f64) -> Result<f64> {
        Ok(self.number_opt(spec)?.unwrap_or(default))
    }

    /// A number, or `None` when it was not given.
    pub fn number_opt(&mut self, spec: &ParamSpec) -> Result<Option<f64>> {
        let ParamKind::Number { range, .. } = spec.kind else {
            return Err(Self::mismatch(spec, "number"));
        };
        let Some((name, value)) = self.lookup(spec)? else { return Ok(None) };
        let v = match value {
            ParamValue::Float(x) => *x,
            ParamValue::Int(i) => *i as f64,
            other => return Err(Error::param(name, other, "must be a number")),
        };
        if !v.is_finite() {
            return Err(Error::param(name, v, "must be a finite number"));
        }
        if !range.contains(v) {
            return Err(Error::param(name, v, format!("must be {}", range.describe())));
        }
        Ok(Some(v))
    }

    /// An integer ([`ParamKind::Integer`]); a float with no fraction reads as one.
    pub fn integer(&mut self, spec: &ParamSpec) -> Result<i64> {
        let ParamKind::Integer { default, min } = spec.kind else {
            return Err(Self::mismatch(spec, "integer"));
        };
        let v = match self.lookup(spec)? {
            None => default,
            Some((_, ParamValue::Int(i))) => *i,
            Some((_, ParamValue::Float(x))) if x.fract() == 0.0 && x.abs() < 9.0e15 => *x as i64,
            Some((name, other)) => return Err(Error::param(name, other, "must be an integer")),
        };
        if v >= min {
            Ok(v)
        } else {
            Err(Error::param(self.given_name(spec), v, format!("must be >= {min}")))
        }
    }

    /// A flag ([`ParamKind::Flag`]).
    pub fn flag(&mut self, spec: &ParamSpec) -> Result<bool> {
        let ParamKind::Flag { default } = spec.kind else {
            return Err(Self::mismatch(spec, "flag"));
        };
        match self.lookup(spec)? {
            None => Ok(default),
            Some((_, ParamValue::Bool(b))) => Ok(*b),
            Some((name, other)) => Err(Error::param(name, other, "must be true or false")),
        }
    }

    /// A word with a fixed default ([`ParamKind::Word`]).
    pub fn word(&mut self, spec: &ParamSpec) -> Result<String> {
        match spec.kind {
            ParamKind::Word { default: Fallback::Value(d), .. } => self.word_or(spec, d),
            _ => Err(Self::mismatch(spec, "word with a fixed default")),
        }
    }

    /// A word whose default the caller computes.
    pub fn word_or(&mut self, spec: &ParamSpec, default: &str) -> Result<String> {
        let ParamKind::Word { options, .. } = spec.kind else {
            return Err(Self::mismatch(spec, "word"));
        };
        match self.lookup(spec)? {
            None => Ok(default.to_string()),
            Some((_, ParamValue::Str(s))) if options.contains(&s.as_str()) => Ok(s.clone()),
            Some((name, other)) => Err(Error::param(name, other, format!("must be one of {}", options.join(", ")))),
        }
    }

    /// Fails on the first parameter that was given but never read (a typo), listing the
    /// parameters this reader knows by their current names.
    pub fn finish(self) -> Result<()> {
        for (k, v) in self.params {
            if !self.used.contains(k.as_str()) {
                let known: Vec<&str> = self.known.iter().copied().collect();
                return Err(Error::param(
                    k,
                    v,
                    format!("unknown parameter for this planner (known: {})", known.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: ParamSpec = ParamSpec {
        name: "rule",
        aliases: &[],
        kind: ParamKind::Word { default: Fallback::Value("a"), options: &["a", "b"] },
        unit: "",
        doc: "a word",
    };
    const N: ParamSpec =
        ParamSpec { name: "n", aliases: &[], kind: ParamKind::Integer { default: 3, min: 1 }, unit: "", doc: "count" };
    const G: ParamSpec = ParamSpec {
        name: "gamma_deg",
        aliases: &["gamma"],
        kind: ParamKind::number(45.0, Range::left_open(0.0, 90.0)),
        unit: "deg",
        doc: "angle",
    };

    fn params(items: &[(&str, ParamValue)]) -> Params {
        items.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
    }

    #[test]
    fn values_are_checked_against_their_declaration() {
        let p = params(&[("gamma", ParamValue::Float(90.5))]);
        let e = ParamReader::new(&p).number(&G).unwrap_err().to_string();
        assert!(e.contains("gamma") && e.contains("in (0, 90]"), "{e}");
        let p = params(&[("gamma_deg", ParamValue::Int(90))]);
        assert_eq!(ParamReader::new(&p).number(&G).unwrap(), 90.0);
        let p = params(&[("n", ParamValue::Float(2.5))]);
        assert!(ParamReader::new(&p).integer(&N).unwrap_err().to_string().contains("must be an integer"));
        let p = params(&[("rule", ParamValue::Str("c".into()))]);
        assert!(ParamReader::new(&p).word(&W).unwrap_err().to_string().contains("one of a, b"));
        let empty = Params::new();
        let mut r = ParamReader::new(&empty);
        assert_eq!((r.number(&G).unwrap(), r.integer(&N).unwrap(), r.word(&W).unwrap()), (45.0, 3, "a".into()));
    }

    #[test]
    fn a_name_and_its_alias_together_are_an_error() {
        let p = params(&[("gamma", ParamValue::Float(10.0)), ("gamma_deg", ParamValue::Float(20.0))]);
        let e = ParamReader::new(&p).number(&G).unwrap_err().to_string();
        assert!(e.contains("given twice"), "{e}");
    }

    #[test]
    fn unknown_names_list_the_current_names() {
        let p = params(&[("gama", ParamValue::Float(10.0))]);
        let mut r = ParamReader::new(&p);
        r.number(&G).unwrap();
        r.integer(&N).unwrap();
        let e = r.finish().unwrap_err().to_string();
        assert!(e.contains("gama") && e.contains("known: gamma_deg, n"), "{e}");
    }

    #[test]
    fn reading_a_spec_as_another_kind_is_an_error_not_a_panic() {
        let empty = Params::new();
        assert!(ParamReader::new(&empty).flag(&G).is_err());
        let by_rule = ParamSpec { kind: ParamKind::number_by("2 * n", Range::POSITIVE), ..G };
        assert!(ParamReader::new(&empty).number(&by_rule).is_err());
        assert_eq!(ParamReader::new(&empty).number_or(&by_rule, 6.0).unwrap(), 6.0);
    }

    #[test]
    fn declarations_serialise_with_their_defaults() {
        let j = G.to_json();
        assert_eq!(j["name"], "gamma_deg");
        assert_eq!(j["aliases"][0], "gamma");
        assert_eq!(j["allowed"], "in (0, 90]");
        assert_eq!(j["default_value"], 45.0);
        assert_eq!(W.to_json()["options"][1], "b");
    }
}
