//! Issue "Faults and hostile input": generated broken inputs (scenarios, URDFs, DH tables,
//! states JSON) never panic the loaders; each error is a `LoadError` whose message names the
//! file and, where a number was replaced, the key whose value it was.

mod common;

use common::repo;
use proptest::prelude::*;
use sacm_io::resolve::resolve;
use sacm_io::scenario::parse_scenario;

/// What replaces a number: the values a careless or hostile file holds.
const HOSTILE: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1.0",
    "0",
    "0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "\"x\"",
    "[]",
    "[1.0, 2.0]",
    "{}",
    "true",
    "18446744073709551616",
    "-9223372036854775809",
];

/// The byte spans of the numbers in `text` (a digit run with its sign, point and exponent,
/// not inside a word).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len()
                && (b[e].is_ascii_digit()
                    || matches!(b[e], b'.' | b'e' | b'E')
                    || (matches!(b[e], b'-' | b'+') && matches!(b[e - 1], b'e' | b'E')))
            {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

/// The TOML key on the line of byte `at` (`key = ...`), if any, with its table
/// (`[table]` header above it): `table.key`.
fn key_at(text: &str, at: usize) -> Option<String> {
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[line_start..];
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    if k.is_empty() || !k.chars().all(|c| c.is_alphanumeric() || "_.\"".contains(c)) {
        return None;
    }
    let k = k.trim_matches('"');
    let table = text[..line_start].lines().rev().find_map(|l| {
        l.trim()
            .strip_prefix('[')
            .map(|h| h.trim_matches(|c| c == '[' || c == ']'))
    });
    Some(match table {
        Some(t) => format!("{t}.{k}"),
        None => k.to_string(),
    })
}

/// One mutation of `text`: a number replaced (`Some(key)` when it was a `key = value`
/// line's), a line deleted, or the text cut.
fn mutate(text: &str, kind: u8, pick: usize, hostile: usize) -> (String, Option<String>) {
    match kind % 3 {
        0 => {
            let spans = numbers(text);
            if spans.is_empty() {
                return (text.to_string(), None);
            }
            let (s, e) = spans[pick % spans.len()];
            let v = HOSTILE[hostile % HOSTILE.len()];
            (format!("{}{v}{}", &text[..s], &text[e..]), key_at(text, s))
        }
        1 => {
            let lines: Vec<&str> = text.lines().collect();
            let k = pick % lines.len().max(1);
            let kept: Vec<&str> = lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect();
            (kept.join("\n"), None)
        }
        _ => {
            let mut cut = pick % text.len().max(1);
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            (text[..cut].to_string(), None)
        }
    }
}

fn no_panic<T>(what: &str, f: impl FnOnce() -> T + std::panic::UnwindSafe) -> T {
    std::panic::catch_unwind(f).unwrap_or_else(|_| panic!("{what} panicked"))
}

fn read(p: &str) -> String {
    std::fs::read_to_string(repo(p)).unwrap()
}

proptest! {
    // A fixed seed: the same cases on every run (a failure reproduces; CI's time is known).
    #![proptest_config(ProptestConfig {
        cases: 96,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(22),
        ..ProptestConfig::default()
    })]

    /// A broken scenario is parsed and resolved (every field checked, the controller built)
    /// without a panic; a replaced number's error names its key.
    #[test]
    fn a_broken_scenario_is_an_error_naming_its_key_never_a_panic(
        file in 0usize..3, kind in 0u8..3, pick in 0usize..10_000, hostile in 0usize..64,
    ) {
        let name = ["switching-cycle", "ct-tracking", "pd-regulation"][file];
        let text = read(&format!("crates/io/scenarios/{name}.toml"));
        let (broken, key) = mutate(&text, kind, pick, hostile);
        let origin = format!("{name}-broken.toml");
        if std::env::var_os("SACM_HOSTILE_TRACE").is_some() {
            eprintln!("{name} kind {kind} pick {pick} hostile {hostile} key {key:?}");
        }
        let result = no_panic(&origin, || {
            parse_scenario(&broken, &origin, &[]).and_then(|s| resolve(&s).map(|_| ()))
        });
        if let (Err(e), Some(key)) = (&result, &key) {
            // The message names the key, its table (`trajectory` for a reference that
            // leaves the limits) or the file.
            let msg = e.to_string();
            let named = key.split('.').any(|part| msg.contains(part)) || msg.contains(&origin);
            prop_assert!(named, "{key} replaced: '{msg}'");
        }
    }

    /// A broken URDF loads or is an error naming the file.
    #[test]
    fn a_broken_urdf_is_an_error_naming_the_file_never_a_panic(
        file in 0usize..3, kind in 0u8..3, pick in 0usize..100_000, hostile in 0usize..64,
    ) {
        let path = ["models/urdf/panda/panda.urdf", "models/urdf/ur5/ur5.urdf", "models/urdf/z1/z1.urdf"][file];
        let (broken, _) = mutate(&read(path), kind, pick, hostile);
        let origin = "broken.urdf";
        let opts = sacm_io::urdf::UrdfOptions::default();
        let result = no_panic(origin, || sacm_io::urdf::load_urdf_str(&broken, origin, &opts));
        if let Err(e) = result {
            prop_assert!(e.to_string().contains(origin), "{e}");
        }
    }

    /// A broken DH table loads or is an error naming the file.
    #[test]
    fn a_broken_dh_table_is_an_error_naming_the_file_never_a_panic(
        kind in 0u8..3, pick in 0usize..10_000, hostile in 0usize..64,
    ) {
        let (broken, _) = mutate(&read("models/dh/puma560.toml"), kind, pick, hostile);
        let origin = "broken-dh.toml";
        let result = no_panic(origin, || sacm_io::dh_toml::load_dh_str(&broken, origin));
        if let Err(e) = result {
            prop_assert!(e.to_string().contains(origin), "{e}");
        }
    }

    /// A broken states file reads or is an error naming the file.
    #[test]
    fn a_broken_states_file_is_an_error_naming_the_file_never_a_panic(
        kind in 0u8..3, pick in 0usize..1000, hostile in 0usize..64,
    ) {
        let text = r#"{"q": [[0.1, 0.5, -0.9], [1.0, -0.3, 1.2]], "qd": [[0.2, -0.1, 0.4], [0, 0, 0]], "qdd": [[1, 2, 3], [0, 0, 0]], "tau": [[5, 100, 20], [0, 150, 30]]}"#;
        let (broken, _) = mutate(text, kind, pick, hostile);
        let origin = "broken-states.json";
        let result = no_panic(origin, || sacm_io::states::parse_states(&broken, origin, 3));
        if let Err(e) = result {
            prop_assert!(e.to_string().contains(origin), "{e}");
        }
    }
}

#[test]
fn the_mutations_find_the_numbers_and_their_keys() {
    let t = "a = 1.5\nb = [-2, 3e-4]\nname = \"ur5\"\n";
    let spans: Vec<&str> = numbers(t).iter().map(|&(s, e)| &t[s..e]).collect();
    assert_eq!(spans, ["1.5", "-2", "3e-4"]);
    assert_eq!(key_at(t, 4).as_deref(), Some("a"));
    let u = "[trajectory]\nB = [1.0]\n";
    assert_eq!(key_at(u, 18).as_deref(), Some("trajectory.B"));
    assert_eq!(
        mutate(t, 0, 1, 0).0,
        "a = 1.5\nb = [nan, 3e-4]\nname = \"ur5\"\n"
    );
}
