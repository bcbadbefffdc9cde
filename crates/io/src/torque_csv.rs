//! Torque sequences for the open-loop controller, from CSV files: a header `t, tau1, ...,
//! tauN`, then one row per sample (time in s, torques in N m), times strictly increasing
//! from 0. Lines starting with `#` and blank lines are skipped. Errors name the file, the
//! row (the line number) and the column.

use sacm_core::config::OpenLoopSpec;

use crate::LoadError;

fn at(path: &str, row: usize, col: usize, name: &str) -> String {
    format!("controller.file '{path}' row {row} column {col} ({name})")
}

fn bad(field: String, value: impl Into<String>, expected: impl Into<String>) -> LoadError {
    LoadError::Field {
        field,
        value: value.into(),
        expected: expected.into(),
    }
}

/// Reads the torque sequence of `path` (relative paths from the working directory) into
/// the samples of an open-loop controller.
pub fn load_torque_csv(path: &str) -> Result<OpenLoopSpec, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        bad(
            "controller.file".into(),
            format!("'{path}'"),
            format!("a readable CSV file t, tau1, ..., tauN ({e})"),
        )
    })?;
    parse_torque_csv(&text, path)
}

/// Parses torque-sequence CSV text; `path` is only used in messages.
pub fn parse_torque_csv(text: &str, path: &str) -> Result<OpenLoopSpec, LoadError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hrow, header) = lines.next().ok_or_else(|| {
        bad(
            format!("controller.file '{path}'"),
            "empty",
            "a header 't, tau1, ..., tauN' and one row per sample",
        )
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names.len() < 2 {
        return Err(bad(
            format!("controller.file '{path}' row {hrow}"),
            format!("'{header}'"),
            "a header 't, tau1, ..., tauN' (at least one joint)",
        ));
    }
    for (c, name) in names.iter().enumerate() {
        let want = if c == 0 {
            "t".to_string()
        } else {
            format!("tau{c}")
        };
        if *name != want {
            return Err(bad(
                at(path, hrow, c + 1, name),
                format!("'{name}'"),
                format!(
                    "'{want}' (the header is t, tau1, ..., tau{})",
                    names.len() - 1
                ),
            ));
        }
    }
    let mut spec = OpenLoopSpec::default();
    for (row, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(bad(
                format!("controller.file '{path}' row {row}"),
                format!("{} columns", fields.len()),
                format!("{} columns ({})", names.len(), names.join(", ")),
            ));
        }
        let mut values = Vec::with_capacity(fields.len());
        for (c, f) in fields.iter().enumerate() {
            let v: f64 = f
                .parse()
                .map_err(|_| bad(at(path, row, c + 1, names[c]), format!("'{f}'"), "a number"))?;
            if !v.is_finite() {
                return Err(bad(
                    at(path, row, c + 1, names[c]),
                    f.to_string(),
                    "a finite number",
                ));
            }
            values.push(v);
        }
        let t = values[0];
        match spec.t.last() {
            None if t != 0.0 => {
                return Err(bad(
                    at(path, row, 1, "t"),
                    t.to_string(),
                    "0 (the first sample starts the run)",
                ))
            }
            Some(&prev) if t <= prev => {
                return Err(bad(
                    at(path, row, 1, "t"),
                    t.to_string(),
                    format!("a time after the previous row's {prev} (strictly increasing)"),
                ))
            }
            _ => {}
        }
        spec.t.push(t);
        spec.tau.push(values[1..].to_vec());
    }
    if spec.t.is_empty() {
        return Err(bad(
            format!("controller.file '{path}'"),
            "a header without rows",
            "at least one sample row",
        ));
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(text: &str) -> String {
        parse_torque_csv(text, "tau.csv").unwrap_err().to_string()
    }

    #[test]
    fn reads_rows_and_skips_comments() {
        let s = parse_torque_csv(
            "# made by hand\nt, tau1, tau2\n0, 1, -1\n\n0.5, 2, -2\n",
            "x",
        )
        .unwrap();
        assert_eq!(s.t, [0.0, 0.5]);
        assert_eq!(s.tau, [vec![1.0, -1.0], vec![2.0, -2.0]]);
    }

    #[test]
    fn errors_name_the_file_row_and_column() {
        assert_eq!(
            msg("t,tau1,tau3\n0,1,2\n"),
            "controller.file 'tau.csv' row 1 column 3 (tau3) is 'tau3', expected 'tau2' (the header is t, tau1, ..., tau2)"
        );
        assert_eq!(
            msg("t,tau1,tau2\n0,1,2\n0.1,x,2\n"),
            "controller.file 'tau.csv' row 3 column 2 (tau1) is 'x', expected a number"
        );
        assert_eq!(
            msg("t,tau1\n0,1\n0.2,1\n0.1,1\n"),
            "controller.file 'tau.csv' row 4 column 1 (t) is 0.1, expected a time after the previous row's 0.2 (strictly increasing)"
        );
        assert_eq!(
            msg("t,tau1\n0.1,1\n"),
            "controller.file 'tau.csv' row 2 column 1 (t) is 0.1, expected 0 (the first sample starts the run)"
        );
        assert_eq!(
            msg("t,tau1\n0,1,2\n"),
            "controller.file 'tau.csv' row 2 is 3 columns, expected 2 columns (t, tau1)"
        );
        assert!(msg("t,tau1\n0,inf\n")
            .contains("row 2 column 2 (tau1) is inf, expected a finite number"));
        assert!(msg("").contains("'tau.csv' is empty"));
    }
}
