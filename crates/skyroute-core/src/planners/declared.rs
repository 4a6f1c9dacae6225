//! Every planner's parameters, as declared by the planners themselves (each module's
//! `PARAMS`, the APF models' shared sets, the post-processing options): what
//! `skyroute planners --json` prints and what the parameter tables of
//! `docs/planners/*.md` are written from (`tools/param_tables.py`, checked by a test).
//!
//! ```
//! use skyroute_core::planners::declared::{declared, declared_json};
//! let groups = declared("apf_improved").unwrap();
//! let names: Vec<&str> = groups.iter().flat_map(|g| g.params.iter().map(|p| p.name)).collect();
//! assert!(names.contains(&"step_m") && names.contains(&"kappa") && names.contains(&"shortcut"));
//! assert!(declared("nope").is_err());
//! let json = declared_json();
//! assert_eq!(json["planners"].as_array().unwrap().len(), 6);
//! ```

use super::{apf, apf3d_planes, apf_classic, apf_improved, astar, hybrid, post, theta_star, PLANNERS};
use crate::error::{Error, Result};
use crate::params::ParamSpec;

/// A set of parameters a planner reads, with a name and a note.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamGroup {
    /// The group's name (`astar`, `apf`, `ge_cui`, `post`).
    pub group: &'static str,
    /// What the group is.
    pub note: &'static str,
    /// Its parameters.
    pub params: &'static [ParamSpec],
}

const POST: ParamGroup =
    ParamGroup { group: "post", note: "post-processing, taken by every planner", params: post::PARAMS };
const APF: ParamGroup = ParamGroup {
    group: "apf",
    note: "the stepping and trap detection every APF model shares (apf.md sections 1 and 4)",
    params: apf::COMMON_PARAMS,
};
const GECUI: ParamGroup = ParamGroup {
    group: "ge_cui",
    note: "the Ge-Cui repulsion with its tangential term (apf.md section 2)",
    params: &apf_improved::GECUI_PARAMS,
};

/// The parameter groups planner `name` reads, its own first.
pub fn declared(name: &str) -> Result<Vec<ParamGroup>> {
    let own = |params: &'static [ParamSpec], note: &'static str| ParamGroup { group: "own", note, params };
    Ok(match name {
        "astar" => vec![own(astar::PARAMS, "grid A*"), POST],
        "theta_star" => vec![own(theta_star::PARAMS, "Lazy Theta* on the grid"), POST],
        "apf_classic" => vec![own(apf_classic::PARAMS, "Khatib's field"), APF, POST],
        "apf_improved" => vec![own(apf_improved::PARAMS, "the improved field's gains"), GECUI, APF, POST],
        "apf3d_planes" => {
            vec![own(&apf3d_planes::PARAMS, "the two planes' gains and the climb limit"), GECUI, APF, POST]
        }
        "hybrid" => {
            vec![own(hybrid::PARAMS, "the escapes; the field named by `apf` reads its own parameters too"), APF, POST]
        }
        other => return Err(Error::UnknownPlanner { name: other.into(), known: PLANNERS.join(", ") }),
    })
}

/// Every planner's declarations as JSON:
/// `{"planners": [{"name", "groups": [{"group", "note", "params": [ParamSpec::to_json]}]}]}`.
pub fn declared_json() -> serde_json::Value {
    let planners: Vec<serde_json::Value> = PLANNERS
        .iter()
        .map(|&name| {
            let groups: Vec<serde_json::Value> = declared(name)
                .unwrap_or_default()
                .iter()
                .map(|g| {
                    serde_json::json!({
                        "group": g.group,
                        "note": g.note,
                        "params": g.params.iter().map(ParamSpec::to_json).collect::<Vec<_>>(),
                    })
                })
                .collect();
            serde_json::json!({ "name": name, "groups": groups })
        })
        .collect();
    serde_json::json!({ "planners": planners })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn no_planner_declares_a_name_twice() {
        for name in PLANNERS {
            let mut seen = BTreeSet::new();
            for g in declared(name).unwrap() {
                for p in g.params {
                    for n in p.names() {
                        assert!(seen.insert(n), "{name}: `{n}` declared twice");
                    }
                }
            }
        }
    }

    #[test]
    fn lengths_carry_their_unit_in_the_name() {
        for name in PLANNERS {
            for g in declared(name).unwrap() {
                for p in g.params {
                    if !p.unit.is_empty() && p.unit != "steps" {
                        assert!(
                            p.name.ends_with(&format!("_{}", p.unit)),
                            "{}: unit {} not in the name",
                            p.name,
                            p.unit
                        );
                    }
                }
            }
        }
    }
}
