//! State files for `sacm dynamics`: `{"q": [[..], ..], "qd": [[..], ..], "qdd": [[..], ..],
//! "tau": [[..], ..]}`, one row per state, `tau` optional, angles in rad.

use serde::Deserialize;

use crate::LoadError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StatesFile {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: Option<Vec<Vec<f64>>>,
}

/// Validated states: every row has `dof` finite entries.
#[derive(Clone, Debug)]
pub struct States {
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    pub tau: Option<Vec<Vec<f64>>>,
}

impl States {
    pub fn len(&self) -> usize {
        self.q.len()
    }
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

/// Parses and validates state JSON for a model with `dof` joints.
pub fn parse_states(text: &str, path: &str, dof: usize) -> Result<States, LoadError> {
    // serde_json rejects NaN literals itself (with line and column); we check finiteness too.
    let f: StatesFile = serde_json::from_str(text).map_err(|e| LoadError::Json {
        path: path.into(),
        source: e,
    })?;
    let n = f.q.len();
    let check = |name: &str, rows: &[Vec<f64>]| -> Result<(), LoadError> {
        if rows.len() != n {
            return Err(LoadError::Field {
                field: format!("{path}: {name}"),
                value: format!("{} rows", rows.len()),
                expected: format!("{n} rows (as many as q)"),
            });
        }
        for (i, r) in rows.iter().enumerate() {
            if r.len() != dof {
                return Err(LoadError::Field {
                    field: format!("{path}: {name}[{i}]"),
                    value: format!("a row of {} numbers", r.len()),
                    expected: format!("{dof} numbers (one per joint)"),
                });
            }
            if let Some(k) = r.iter().position(|x| !x.is_finite()) {
                return Err(LoadError::Field {
                    field: format!("{path}: {name}[{i}][{k}]"),
                    value: r[k].to_string(),
                    expected: "a finite number".into(),
                });
            }
        }
        Ok(())
    };
    check("q", &f.q)?;
    check("qd", &f.qd)?;
    check("qdd", &f.qdd)?;
    if let Some(t) = &f.tau {
        check("tau", t)?;
    }
    Ok(States {
        q: f.q,
        qd: f.qd,
        qdd: f.qdd,
        tau: f.tau,
    })
}
