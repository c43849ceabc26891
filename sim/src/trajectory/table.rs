//! A reference trajectory read from a CSV file: knots (t, q, and optionally q̇, q̈) joined by
//! quintic Hermite segments, then a hold at the last position.
//!
//! Columns, found by name in any order (extra columns ignored): `t_s` (or `t`), `q_i_rad` (or
//! `qi`), optionally `qd_i_rad_s` (or `qdi`) and `qdd_i_rad_s2` (or `qddi`), i = 1…6. Time
//! starts at 0 and increases strictly (steps may vary); at least two rows.
//!
//! Missing derivatives come from interpolating cubic splines with natural ends: without q̇, the
//! spline through the positions gives q̇ and q̈ at every knot (q̈ = 0 at the first and the last);
//! with q̇ but no q̈, the spline through the velocities gives q̈. Between knots the reference is the
//! quintic Hermite polynomial matching q, q̇ and q̈ at both ends, so it is twice continuously
//! differentiable and passes through every row (q, q̇ and q̈ at the row's time, from t = 0 on).
//! Before t = 0 it is the first row's position at rest, from the last row on the last position at
//! rest (a file that does not end at rest jumps to rest there; the settle time is the last row's
//! time).
//!
//! Every row's position must lie in its joint's position range (±100 rad for a continuous joint)
//! and every row's velocity, given or interpolated, within the joint's velocity limit (checked at
//! the rows; the quintic between rows may overshoot them slightly); a violation names the line,
//! the joint and the value.

use controllers::{DOF, Reference};

use super::arc::hermite5;
use super::{Trajectory, held};
use crate::csv_table::{CsvTable, TableError};

/// Rows read at most (a reference at 1 kHz for 2.8 hours).
pub const MAX_ROWS: usize = 10_000_000;

/// A reference trajectory through the rows of a table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableTrajectory {
    times: Vec<f64>,
    knots: Vec<Reference>,
}

/// Second derivatives of the natural cubic spline through (t_k, y_k) (Thomas algorithm).
fn natural_spline_second_derivatives(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // interior equations h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k + h_k M_{k+1} = 6 (Δ_k − Δ_{k−1})
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for k in 1..n - 1 {
        diag[k] = 2.0 * (h[k - 1] + h[k]);
        rhs[k] = 6.0 * (slope[k] - slope[k - 1]);
    }
    // forward elimination over k = 1 … n−2 (M_0 = M_{n−1} = 0)
    for k in 2..n - 1 {
        let w = h[k - 1] / diag[k - 1];
        diag[k] -= w * h[k - 1];
        rhs[k] -= w * rhs[k - 1];
    }
    for k in (1..n - 1).rev() {
        let next = if k + 1 < n - 1 { h[k] * m[k + 1] } else { 0.0 };
        m[k] = (rhs[k] - next) / diag[k];
    }
    m
}

/// The natural spline's first derivative at every knot.
fn spline_slopes(t: &[f64], y: &[f64], m: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|k| {
            if k + 1 < n {
                let h = t[k + 1] - t[k];
                (y[k + 1] - y[k]) / h - h * (2.0 * m[k] + m[k + 1]) / 6.0
            } else {
                let h = t[k] - t[k - 1];
                (y[k] - y[k - 1]) / h + h * (m[k - 1] + 2.0 * m[k]) / 6.0
            }
        })
        .collect()
}

impl TableTrajectory {
    /// Reads the table `text` (see the module docs), checking positions against
    /// `position_limit` (rad; `None` = continuous, ±100 rad) and velocities against
    /// `velocity_limit` (rad/s).
    ///
    /// # Errors
    /// [`TableError`] naming the line, column and value.
    pub fn parse(
        text: &str,
        position_limit: &[Option<[f64; 2]>; DOF],
        velocity_limit: &[f64; DOF],
    ) -> Result<TableTrajectory, TableError> {
        let table = CsvTable::parse(text)?;
        let h = table.header_line();
        let err = |line, message| TableError { line, message };
        let (t_col, q_cols) = table.time_and_position_columns()?;
        let optional = |long, unit, short: &str, what: &str| match table
            .joint_columns(long, unit, short)
        {
            Some(cols) => Ok(Some(cols)),
            None if table.has_any_joint_column(long, unit, short) => Err(err(
                h,
                format!(
                    "{what} columns `{long}_i_{unit}` (or `{short}i`) must be given for all six joints or none"
                ),
            )),
            None => Ok(None),
        };
        let qd_cols = optional("qd", "rad_s", "qd", "velocity")?;
        let qdd_cols = optional("qdd", "rad_s2", "qdd", "acceleration")?;
        if qdd_cols.is_some() && qd_cols.is_none() {
            return Err(err(
                h,
                "acceleration columns need velocity columns too".into(),
            ));
        }
        if table.len() < 2 {
            return Err(err(
                h,
                format!("{} data rows: need at least 2", table.len()),
            ));
        }
        if table.len() > MAX_ROWS {
            return Err(err(
                h,
                format!("{} data rows: at most {MAX_ROWS}", table.len()),
            ));
        }
        let mut times: Vec<f64> = Vec::with_capacity(table.len());
        let mut lines = Vec::with_capacity(table.len());
        let mut knots: Vec<Reference> = Vec::with_capacity(table.len());
        for row in table.rows() {
            let t = row.value(t_col)?;
            match times.last() {
                None if t != 0.0 => {
                    return Err(err(
                        row.line,
                        format!("the first time is {t} s: it must be 0"),
                    ));
                }
                Some(&last) if t <= last => {
                    return Err(err(
                        row.line,
                        format!("time {t} s does not increase (previous {last} s)"),
                    ));
                }
                _ => {}
            }
            let q = row.joints(&q_cols)?;
            for i in 0..DOF {
                let [lo, hi] = position_limit[i].unwrap_or([
                    -crate::dynamics_io::CONTINUOUS_JOINT_BOUND,
                    crate::dynamics_io::CONTINUOUS_JOINT_BOUND,
                ]);
                if !(lo..=hi).contains(&q[i]) {
                    return Err(err(
                        row.line,
                        format!(
                            "q_{}_rad = {} rad is outside joint {}'s position range [{lo}, {hi}] rad",
                            i + 1,
                            q[i],
                            i + 1
                        ),
                    ));
                }
            }
            let qd = match &qd_cols {
                Some(c) => row.joints(c)?,
                None => [0.0; DOF],
            };
            let qdd = match &qdd_cols {
                Some(c) => row.joints(c)?,
                None => [0.0; DOF],
            };
            times.push(t);
            lines.push(row.line);
            knots.push(Reference { q, qd, qdd });
        }
        // derivatives the file does not give, from natural cubic splines
        for i in 0..DOF {
            if qd_cols.is_none() {
                let y: Vec<f64> = knots.iter().map(|k| k.q[i]).collect();
                let m = natural_spline_second_derivatives(&times, &y);
                let v = spline_slopes(&times, &y, &m);
                for (k, knot) in knots.iter_mut().enumerate() {
                    knot.qd[i] = v[k];
                    knot.qdd[i] = m[k];
                }
            } else if qdd_cols.is_none() {
                let y: Vec<f64> = knots.iter().map(|k| k.qd[i]).collect();
                let m = natural_spline_second_derivatives(&times, &y);
                let a = spline_slopes(&times, &y, &m);
                for (k, knot) in knots.iter_mut().enumerate() {
                    knot.qdd[i] = a[k];
                }
            }
        }
        for (k, knot) in knots.iter().enumerate() {
            for i in 0..DOF {
                if knot.qd[i].abs() > velocity_limit[i] {
                    let how = if qd_cols.is_some() {
                        ""
                    } else {
                        " (interpolated)"
                    };
                    return Err(err(
                        lines[k],
                        format!(
                            "q̇_{} = {} rad/s{how} exceeds joint {}'s velocity limit {} rad/s",
                            i + 1,
                            knot.qd[i],
                            i + 1,
                            velocity_limit[i]
                        ),
                    ));
                }
            }
        }
        Ok(TableTrajectory { times, knots })
    }

    /// The first row's position (rad).
    pub fn start(&self) -> [f64; DOF] {
        self.knots[0].q
    }

    /// The last row's position (rad), held afterwards.
    pub fn end(&self) -> [f64; DOF] {
        self.knots[self.knots.len() - 1].q
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.knots.len()
    }

    /// Always false (a table has at least two rows).
    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// The knot at row `k`: the file's values, or the interpolated derivatives.
    pub fn knot(&self, k: usize) -> Option<(f64, Reference)> {
        Some((*self.times.get(k)?, *self.knots.get(k)?))
    }
}

impl Trajectory for TableTrajectory {
    fn sample(&self, t: f64) -> Reference {
        let last = self.knots.len() - 1;
        // t = 0 is the first row with its q̇ and q̈ (a file may start moving); before 0, NaN and
        // from the last row on, the held positions at rest
        let inside = t >= 0.0 && t < self.times[last];
        if !inside
            && let Some(rest) = held(t, self.times[last], &self.knots[0].q, &self.knots[last].q)
        {
            return rest;
        }
        // the segment [t_k, t_{k+1}) holding t
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(last - 1);
        let h = self.times[k + 1] - self.times[k];
        hermite5(
            &self.knots[k],
            &self.knots[k + 1],
            (t - self.times[k]) / h,
            h,
        )
    }

    fn settle_time(&self) -> f64 {
        self.times[self.times.len() - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_natural_spline_reproduces_a_line_and_a_known_second_derivative() {
        let t = [0.0, 0.3, 1.0, 1.2, 2.0];
        let line: Vec<f64> = t.iter().map(|x| 2.0 * x - 1.0).collect();
        let m = natural_spline_second_derivatives(&t, &line);
        assert!(m.iter().all(|v| v.abs() < 1e-14), "{m:?}");
        let v = spline_slopes(&t, &line, &m);
        assert!(v.iter().all(|s| (s - 2.0).abs() < 1e-14), "{v:?}");
        // a smooth function: the second derivatives solve the interior spline equations
        let y: Vec<f64> = t.iter().map(|x: &f64| x.sin()).collect();
        let m = natural_spline_second_derivatives(&t, &y);
        for k in 1..t.len() - 1 {
            let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
            let lhs = h0 * m[k - 1] + 2.0 * (h0 + h1) * m[k] + h1 * m[k + 1];
            let rhs = 6.0 * ((y[k + 1] - y[k]) / h1 - (y[k] - y[k - 1]) / h0);
            assert!((lhs - rhs).abs() < 1e-12, "row {k}: {lhs} vs {rhs}");
        }
        assert_eq!((m[0], m[t.len() - 1]), (0.0, 0.0));
    }
}
