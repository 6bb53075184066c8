//! Open-loop replay of actuator torques through the arm2 model (`skillmem-edge simulate`).
//!
//! Input CSV, header `t,tau1,tau2` (any column order, extra columns ignored),
//! rows exactly one integration step (1 ms) apart: torques in N·m on the two
//! actuated joints, each held for one step. The arm starts at rest with all
//! four joint angles zero (straight along +x, gravity along −y, angles
//! counter-clockwise). Output CSV, header `t,q_a1,q_p1,q_a2,q_p2`, one row per
//! input row: the state after applying it, at `t + step` (so the first output
//! row is at t = 0.001 when the input starts at 0). No controller, no limits.
//!
//! The whole input is validated before anything is written: a missing column,
//! a value that is not a finite number, or uneven spacing is a
//! [`SimulateError`] that names the line (1-based, the header is line 1).

use std::io::{Read, Write};

use thiserror::Error;

use crate::plant::arm2::{Arm2, Arm2Params};

/// Torque rows read from the input.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueSeries {
    /// Time of each row, s.
    pub t: Vec<f64>,
    /// Torques `[tau1, tau2]` of each row, N·m.
    pub tau: Vec<[f64; 2]>,
}

/// What is wrong with a `simulate` input.
#[derive(Debug, Error)]
pub enum SimulateError {
    /// The file could not be parsed as CSV.
    #[error("line {line}: {message}")]
    Csv {
        /// 1-based line.
        line: u64,
        /// What the CSV reader said.
        message: String,
    },
    /// A required column is absent from the header.
    #[error("line 1: missing column `{column}` (the header must contain t,tau1,tau2)")]
    MissingColumn {
        /// The column.
        column: &'static str,
    },
    /// A field is not a finite number.
    #[error("line {line}: column `{column}` = {value:?} is not a finite number")]
    BadValue {
        /// 1-based line.
        line: u64,
        /// Column.
        column: &'static str,
        /// The text found.
        value: String,
    },
    /// Rows are not one step apart.
    #[error("line {line}: t = {t} is {dt} s after the previous row, expected {expected} s (rows must be evenly spaced)")]
    Spacing {
        /// 1-based line.
        line: u64,
        /// Time found.
        t: f64,
        /// Spacing found.
        dt: f64,
        /// Spacing expected.
        expected: f64,
    },
    /// No data rows.
    #[error("no data rows after the header")]
    Empty,
    /// The load is not a finite, non-negative mass.
    #[error("--load {0} kg: must be a finite mass ≥ 0")]
    Load(f64),
}

const COLUMNS: [&str; 3] = ["t", "tau1", "tau2"];

/// Reads and validates the torque series; rows must be `step_s` apart.
pub fn read_torques<R: Read>(input: R, step_s: f64) -> Result<TorqueSeries, SimulateError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(input);
    let csv_err = |e: csv::Error| SimulateError::Csv {
        line: e.position().map_or(1, |p| p.line()),
        message: e.to_string(),
    };
    let headers = reader.headers().map_err(csv_err)?.clone();
    let mut index = [0usize; 3];
    for (slot, column) in index.iter_mut().zip(COLUMNS) {
        *slot = headers
            .iter()
            .position(|h| h == column)
            .ok_or(SimulateError::MissingColumn { column })?;
    }
    let mut series = TorqueSeries {
        t: Vec::new(),
        tau: Vec::new(),
    };
    let tolerance = 1e-6 * step_s;
    for record in reader.records() {
        let record = record.map_err(csv_err)?;
        let line = record.position().map_or(0, |p| p.line());
        let mut values = [0.0; 3];
        for ((v, &i), column) in values.iter_mut().zip(&index).zip(COLUMNS) {
            let text = record.get(i).unwrap_or("");
            *v = text
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| SimulateError::BadValue {
                    line,
                    column,
                    value: text.to_string(),
                })?;
        }
        if let Some(&prev) = series.t.last() {
            let dt = values[0] - prev;
            if (dt - step_s).abs() > tolerance {
                return Err(SimulateError::Spacing {
                    line,
                    t: values[0],
                    dt,
                    expected: step_s,
                });
            }
        }
        series.t.push(values[0]);
        series.tau.push([values[1], values[2]]);
    }
    if series.t.is_empty() {
        return Err(SimulateError::Empty);
    }
    Ok(series)
}

/// Replays `series` open loop from rest at zero angles; one state per row.
#[must_use]
pub fn replay(params: Arm2Params, series: &TorqueSeries) -> Vec<(f64, [f64; 4])> {
    let mut arm = Arm2::new(params);
    series
        .t
        .iter()
        .zip(&series.tau)
        .map(|(&t, &tau)| {
            arm.rk4_step(tau);
            (t + params.step_s, arm.positions())
        })
        .collect()
}

/// Writes the replay as CSV `t,q_a1,q_p1,q_a2,q_p2` (angles at full precision).
pub fn write_states<W: Write>(out: W, states: &[(f64, [f64; 4])]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "t,q_a1,q_p1,q_a2,q_p2")?;
    for (t, q) in states {
        writeln!(w, "{t:.6},{:e},{:e},{:e},{:e}", q[0], q[1], q[2], q[3])?;
    }
    w.flush()
}

/// Checks the `--load` argument.
pub fn check_load(load_kg: f64) -> Result<(), SimulateError> {
    if load_kg.is_finite() && load_kg >= 0.0 {
        Ok(())
    } else {
        Err(SimulateError::Load(load_kg))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn read(text: &str) -> Result<TorqueSeries, SimulateError> {
        read_torques(text.as_bytes(), 0.001)
    }

    proptest! {
        /// Any text, and any damage to a valid file: a series of finite
        /// values or a typed error (a line number where there is one),
        /// never a panic.
        #[test]
        fn any_csv_is_a_series_or_a_typed_error(
            text in "\\PC{0,300}",
            cut in 0usize..60,
            junk in "[,.0-9a-z \n\"-]{0,8}",
        ) {
            if let Ok(s) = read(&text) {
                prop_assert!(s.tau.iter().flatten().all(|x| x.is_finite()));
            }
            let good = "t,tau1,tau2\n0,1,2\n0.001,1.5,2.5\n0.002,1,2\n";
            let at = cut.min(good.len());
            let damaged = format!("{}{junk}{}", &good[..at], &good[at..]);
            match read(&damaged) {
                Ok(s) => prop_assert!(s.tau.iter().flatten().all(|x| x.is_finite())),
                Err(SimulateError::BadValue { line, .. } | SimulateError::Spacing { line, .. }) => {
                    prop_assert!(line >= 1);
                }
                Err(_) => {}
            }
        }
    }

    #[test]
    fn reads_a_valid_series_in_any_column_order() {
        let s = read("tau2,t,tau1\n0.5,0.000,1\n0.25,0.001,2\n").expect("valid");
        assert_eq!(s.t, vec![0.0, 0.001]);
        assert_eq!(s.tau, vec![[1.0, 0.5], [2.0, 0.25]]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = read("t,tau1\n0,1\n").expect_err("missing column");
        assert!(e.to_string().contains("tau2"), "{e}");
        let e = read("t,tau1,tau2\n0,1,2\n0.001,NaN,2\n").expect_err("NaN");
        assert!(e.to_string().starts_with("line 3:"), "{e}");
        let e = read("t,tau1,tau2\n0,1,2\n0.001,1,2\n0.003,1,2\n").expect_err("gap");
        assert!(e.to_string().starts_with("line 4:"), "{e}");
        let e = read("t,tau1,tau2\n0,1,2\n0.001,abc,2\n").expect_err("text");
        assert!(e.to_string().contains("abc"), "{e}");
        let e = read("t,tau1,tau2\n0,1\n").expect_err("short row");
        assert!(e.to_string().starts_with("line 2:"), "{e}");
        assert!(matches!(read("t,tau1,tau2\n"), Err(SimulateError::Empty)));
    }

    #[test]
    fn replay_starts_from_rest_and_falls_under_gravity() {
        let series = TorqueSeries {
            t: (0..100).map(|i| i as f64 * 0.001).collect(),
            tau: vec![[0.0, 0.0]; 100],
        };
        let states = replay(Arm2Params::default(), &series);
        assert_eq!(states.len(), 100);
        assert!((states[0].0 - 0.001).abs() < 1e-12);
        // Unactuated, the arm falls: the shoulder turns clockwise (negative).
        assert!(states[99].1[0] < 0.0);
    }
}
