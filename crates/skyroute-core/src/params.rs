//! Planner parameters by name, as the scenario's `[planner.params]`, Python keyword
//! arguments and the CLI give them. Each planner reads its own plain struct of documented
//! defaults from a [`Params`] map with a [`ParamReader`], which rejects unknown names and
//! bad values with an error that names the parameter.
//!
//! ```
//! use skyroute_core::params::{Params, ParamValue, ParamReader};
//! let mut p = Params::new();
//! p.insert("step".into(), ParamValue::Float(0.5));
//! let mut r = ParamReader::new(&p);
//! assert_eq!(r.positive("step", 1.0).unwrap(), 0.5);
//! assert_eq!(r.positive("rho0", 4.0).unwrap(), 4.0);
//! r.finish().unwrap();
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

/// A declared parameter: its name, default, lower bound, unit and a one-line doc. A
/// planner declares each of its parameters once and reads it through the declaration
/// ([`ParamReader::declared_float`], [`ParamReader::declared_bool`]), which validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// The parameter's name in `[planner.params]`.
    pub name: &'static str,
    /// Its default.
    pub default: ParamDefault,
    /// The smallest value allowed (numbers only).
    pub min: Option<f64>,
    /// Its unit (`""`: none).
    pub unit: &'static str,
    /// What it does, in one line.
    pub doc: &'static str,
}

/// The default of a declared parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamDefault {
    /// A number.
    Float(f64),
    /// A flag.
    Bool(bool),
}

/// `heuristic_weight`: the grid searches' `f = g + w * h`, `w >= 1`, validated here once
/// for `astar`, `theta_star` and `hybrid`.
pub const HEURISTIC_WEIGHT: ParamSpec = ParamSpec {
    name: "heuristic_weight",
    default: ParamDefault::Float(1.0),
    min: Some(1.0),
    unit: "",
    doc: "A*'s heuristic weight: f = g + w * h (1: optimal paths)",
};

/// `corner_cutting`: a diagonal grid move needs only its target cell free (`astar`,
/// `hybrid`).
pub const CORNER_CUTTING: ParamSpec = ParamSpec {
    name: "corner_cutting",
    default: ParamDefault::Bool(false),
    min: None,
    unit: "",
    doc: "allow diagonal moves past blocked corners",
};

/// The grid-search parameters shared by `astar`, `theta_star` (the weight only) and
/// `hybrid`.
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
        Ok(match r.choice("grid", "auto", &GRID_CHOICES)?.as_str() {
            "dense" => GridChoice::Dense,
            "sparse" => GridChoice::Sparse,
            _ => GridChoice::Auto,
        })
    }
}

/// Reads typed parameters from a [`Params`] map, remembering which were used.
pub struct ParamReader<'a> {
    params: &'a Params,
    used: BTreeSet<String>,
}

impl<'a> ParamReader<'a> {
    /// A reader of `params`; call [`ParamReader::finish`] when done.
    pub fn new(params: &'a Params) -> Self {
        ParamReader { params, used: BTreeSet::new() }
    }

    fn get(&mut self, name: &str) -> Option<&'a ParamValue> {
        self.used.insert(name.to_string());
        self.params.get(name)
    }

    /// The number `spec` declares: its default when absent, at least `spec.min`.
    ///
    /// ```
    /// use skyroute_core::params::{ParamReader, ParamValue, Params, HEURISTIC_WEIGHT};
    /// let mut p = Params::new();
    /// assert_eq!(ParamReader::new(&p).declared_float(&HEURISTIC_WEIGHT).unwrap(), 1.0);
    /// p.insert("heuristic_weight".into(), ParamValue::Float(0.5));
    /// let e = ParamReader::new(&p).declared_float(&HEURISTIC_WEIGHT).unwrap_err();
    /// assert_eq!(e.to_string(), "planner.params.heuristic_weight = 0.5: must be >= 1");
    /// ```
    pub fn declared_float(&mut self, spec: &ParamSpec) -> Result<f64> {
        let default = match spec.default {
            ParamDefault::Float(x) => x,
            ParamDefault::Bool(_) => return Err(Error::param(spec.name, "declared", "is a flag, not a number")),
        };
        let v = self.float(spec.name, default)?;
        if let Some(lo) = spec.min {
            if v < lo {
                return Err(Error::param(spec.name, v, format!("must be >= {lo}")));
            }
        }
        Ok(v)
    }

    /// The flag `spec` declares: its default when absent.
    pub fn declared_bool(&mut self, spec: &ParamSpec) -> Result<bool> {
        match spec.default {
            ParamDefault::Bool(b) => self.boolean(spec.name, b),
            ParamDefault::Float(_) => Err(Error::param(spec.name, "declared", "is a number, not a flag")),
        }
    }

    /// A finite float (ints are accepted).
    pub fn float(&mut self, name: &str, default: f64) -> Result<f64> {
        let v = match self.get(name) {
            None => return Ok(default),
            Some(ParamValue::Float(x)) => *x,
            Some(ParamValue::Int(i)) => *i as f64,
            Some(other) => return Err(Error::param(name, other, "must be a number")),
        };
        if !v.is_finite() {
            return Err(Error::param(name, v, "must be a finite number"));
        }
        Ok(v)
    }

    /// A finite float > 0.
    pub fn positive(&mut self, name: &str, default: f64) -> Result<f64> {
        let v = self.float(name, default)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(Error::param(name, v, "must be > 0"))
        }
    }

    /// A finite float >= 0.
    pub fn non_negative(&mut self, name: &str, default: f64) -> Result<f64> {
        let v = self.float(name, default)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(Error::param(name, v, "must be >= 0"))
        }
    }

    /// A finite float in `[lo, hi]`.
    pub fn in_range(&mut self, name: &str, default: f64, lo: f64, hi: f64) -> Result<f64> {
        let v = self.float(name, default)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(Error::param(name, v, format!("must be in [{lo}, {hi}]")))
        }
    }

    /// An integer >= `min`.
    pub fn int(&mut self, name: &str, default: i64, min: i64) -> Result<i64> {
        let v = match self.get(name) {
            None => default,
            Some(ParamValue::Int(i)) => *i,
            Some(ParamValue::Float(x)) if x.fract() == 0.0 && x.is_finite() => *x as i64,
            Some(other) => return Err(Error::param(name, other, "must be an integer")),
        };
        if v >= min {
            Ok(v)
        } else {
            Err(Error::param(name, v, format!("must be >= {min}")))
        }
    }

    /// A boolean.
    pub fn boolean(&mut self, name: &str, default: bool) -> Result<bool> {
        match self.get(name) {
            None => Ok(default),
            Some(ParamValue::Bool(b)) => Ok(*b),
            Some(other) => Err(Error::param(name, other, "must be true or false")),
        }
    }

    /// One of a fixed set of words.
    pub fn choice(&mut self, name: &str, default: &str, options: &[&str]) -> Result<String> {
        match self.get(name) {
            None => Ok(default.to_string()),
            Some(ParamValue::Str(s)) if options.contains(&s.as_str()) => Ok(s.clone()),
            Some(other) => Err(Error::param(name, other, format!("must be one of {}", options.join(", ")))),
        }
    }

    /// Fails on the first parameter that was given but never read (a typo).
    pub fn finish(self) -> Result<()> {
        for (k, v) in self.params {
            if !self.used.contains(k) {
                let known: Vec<&str> = self.used.iter().map(|s| s.as_str()).collect();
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
