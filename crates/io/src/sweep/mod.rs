//! Sweeps (`sacm sweep`): a base scenario run over axes of scenario keys (a grid, random
//! samples or a Latin hypercube), each case a plain record ([`Case`]) that any engine can
//! run with [`run_case`], its result one flat row ([`Row`]), and the summary per group of
//! axis values ([`summarize_groups`]). docs/SWEEPS.md gives the file format.

mod cases;
mod record;
mod spec;
mod stats;

pub use cases::{cases, set_string, Case, Shard, MAX_CASES};
pub use record::{cell, flatten, run_case, CaseRun, Row, Status};
pub use spec::{load_sweep, parse_sweep, Axis, AxisValues, Sampling, SuccessSpec, SweepSpec};
pub use stats::{quantile, summarize_groups, GroupSummary, Spread};

/// A column name's sort key: its `.`-separated parts, numbers by value
/// (`identification.2` before `identification.10`).
fn natural_key(name: &str) -> Vec<(u64, String)> {
    name.split('.')
        .map(|p| match p.parse::<u64>() {
            Ok(n) => (n, String::new()),
            Err(_) => (u64::MAX, p.to_string()),
        })
        .collect()
}

/// The table's column order: `case`, `case_id`, the axes, `status`, `reason`, the `cycle.*`
/// columns, then every other column of any row, sorted (numbers in names by value).
pub fn column_order(rows: &[Row], axes: &[String]) -> Vec<String> {
    let mut front: Vec<String> = vec!["case".into(), "case_id".into()];
    front.extend(axes.iter().cloned());
    front.extend(["status".into(), "reason".into()]);
    let mut cycle = std::collections::BTreeSet::new();
    let mut rest = std::collections::BTreeSet::new();
    for r in rows {
        for k in r.keys() {
            if front.contains(k) {
                continue;
            }
            if k.starts_with("cycle.") {
                cycle.insert(k.clone());
            } else {
                rest.insert(k.clone());
            }
        }
    }
    front.extend(cycle);
    let mut rest: Vec<String> = rest.into_iter().collect();
    rest.sort_by_cached_key(|k| natural_key(k));
    front.extend(rest);
    front
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn spec(text: &str) -> Result<SweepSpec, crate::LoadError> {
        parse_sweep(text, "test.toml", Path::new("."), "test")
    }

    #[test]
    fn a_grid_has_every_combination_with_the_last_axis_fastest() {
        let s = spec(
            r#"scenario = "switching-cycle"
set = ["duration=1.0"]
[[axis]]
key = "seed"
range = { from = 1, to = 3 }
[[axis]]
key = "sensors.kind"
values = ["ideal", "realistic"]"#,
        )
        .unwrap();
        let c = cases(&s).unwrap();
        assert_eq!(c.len(), 6);
        assert_eq!(
            c[1].sets,
            ["duration=1.0", "seed=1", "sensors.kind=\"realistic\""]
        );
        assert_eq!(c[2].sets[1], "seed=2");
        assert_eq!(c[5].id, "5");
        assert_eq!(s.group_by, ["sensors.kind"]);
    }

    #[test]
    fn a_real_grid_steps_to_its_end_without_rounding_noise() {
        let s = spec(
            "scenario = \"x\"\n[[axis]]\nkey = \"disturbance.amplitude_percent\"\nrange = { from = 0.0, to = 0.3, step = 0.1 }",
        )
        .unwrap();
        let v: Vec<String> = cases(&s)
            .unwrap()
            .iter()
            .map(|c| c.sets[0].clone())
            .collect();
        assert_eq!(
            v,
            [
                "disturbance.amplitude_percent=0.0",
                "disturbance.amplitude_percent=0.1",
                "disturbance.amplitude_percent=0.2",
                "disturbance.amplitude_percent=0.3"
            ]
        );
    }

    #[test]
    fn a_latin_hypercube_puts_one_case_in_every_stratum_of_every_axis() {
        let s = spec(
            r#"scenario = "x"
sampling = "latin-hypercube"
count = 20
seed = 7
[[axis]]
key = "a"
range = { from = 0.0, to = 2.0 }
[[axis]]
key = "b"
range = { from = 1, to = 20 }"#,
        )
        .unwrap();
        let c = cases(&s).unwrap();
        assert_eq!(c.len(), 20);
        let mut strata_a: Vec<usize> = c
            .iter()
            .map(|c| (c.axes[0].1.as_float().unwrap() / 2.0 * 20.0) as usize)
            .collect();
        strata_a.sort();
        assert_eq!(strata_a, (0..20).collect::<Vec<_>>());
        let mut b: Vec<i64> = c
            .iter()
            .map(|c| c.axes[1].1.as_integer().unwrap())
            .collect();
        b.sort();
        assert_eq!(b, (1..=20).collect::<Vec<_>>());
        // Its own seed: the same seed gives the same cases, another seed others.
        assert_eq!(cases(&s).unwrap(), c);
        let mut s2 = s.clone();
        s2.seed = 8;
        assert_ne!(cases(&s2).unwrap(), c);
    }

    #[test]
    fn random_sampling_stays_in_its_ranges() {
        let s = spec(
            "scenario = \"x\"\nsampling = \"random\"\ncount = 200\n[[axis]]\nkey = \"a\"\nrange = { from = -1.0, to = 1.0 }\n[[axis]]\nkey = \"b\"\nvalues = [\"p\", \"q\"]",
        )
        .unwrap();
        let c = cases(&s).unwrap();
        assert!(c
            .iter()
            .all(|c| c.axes[0].1.as_float().unwrap().abs() <= 1.0));
        let p = c
            .iter()
            .filter(|c| c.axes[1].1.as_str() == Some("p"))
            .count();
        // Binomial(200, 1/2): 5 standard deviations either side.
        assert!((65..=135).contains(&p), "{p}");
    }

    #[test]
    fn columns_sort_numbers_by_value() {
        let mut row = Row::new();
        for k in [
            "identification.10.t",
            "identification.2.t",
            "a",
            "cycle.complete",
            "status",
        ] {
            row.insert(k.into(), serde_json::Value::Null);
        }
        assert_eq!(
            column_order(&[row], &[]),
            [
                "case",
                "case_id",
                "status",
                "reason",
                "cycle.complete",
                "a",
                "identification.2.t",
                "identification.10.t"
            ]
        );
    }

    #[test]
    fn shards_partition_the_cases() {
        let s = spec("scenario = \"x\"\n[[axis]]\nkey = \"seed\"\nrange = { from = 1, to = 10 }")
            .unwrap();
        let c = cases(&s).unwrap();
        let mut seen = vec![0; c.len()];
        for i in 1..=3 {
            let sh = Shard::parse(&format!("{i}/3")).unwrap();
            for case in c.iter().filter(|x| sh.contains(x)) {
                seen[case.index] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
        for bad in ["0/3", "4/3", "1/0", "a/b", "3"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains("I/N"), "{e}");
        }
    }

    #[test]
    fn bad_sweeps_name_the_field() {
        let cases_ = [
            ("scenario = \"x\"\n[[axis]]\nkey = \"a\"", "axis[0].values"),
            (
                "scenario = \"x\"\n[[axis]]\nkey = \"a\"\nrange = { from = 0.0, to = 1.0 }",
                "axis[0].range.step",
            ),
            (
                "scenario = \"x\"\n[[axis]]\nkey = \"a\"\nrange = { from = 5, to = 1 }",
                "axis[0].range.to",
            ),
            (
                "scenario = \"x\"\nsampling = \"random\"\n[[axis]]\nkey = \"a\"\nvalues = [1]",
                "count",
            ),
            (
                "scenario = \"x\"\ngroup_by = [\"b\"]\n[[axis]]\nkey = \"a\"\nvalues = [1]",
                "group_by[0]",
            ),
            (
                "scenario = \"x\"\n[[axis]]\nkey = \"a\"\nvalues = [1]\n[[axis]]\nkey = \"a\"\nvalues = [2]",
                "axis[1].key",
            ),
            ("scenario = \"x\"\nsamplin = \"grid\"", "samplin"),
        ];
        for (text, field) in cases_ {
            let e = spec(text).unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
    }
}
