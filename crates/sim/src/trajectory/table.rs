//! Table trajectories: checking, finite differences, interpolation and the CSV reader.

use super::Trajectory;
use resodrive_core::{Error, InputError, ParamError, Real, Setpoint};

/// The column names a trajectory CSV may have (the first two are required).
pub(super) const COLUMNS: [&str; 4] = ["t_s", "position_m", "velocity_m_s", "acceleration_m_s2"];

/// Interpolates the table at `t_s` (binary search; no allocation).
#[inline]
pub(super) fn interpolate(
    times_s: &[Real],
    positions_m: &[Real],
    velocities_m_s: &[Real],
    accelerations_m_s2: &[Real],
    t_s: Real,
) -> Setpoint {
    // Number of samples at or before t.
    let after = times_s.partition_point(|&t| t <= t_s);
    let hold = |i: usize| Setpoint {
        position_m: positions_m.get(i).copied().unwrap_or(0.0),
        velocity_m_s: 0.0,
        acceleration_m_s2: 0.0,
    };
    if after == 0 {
        return hold(0);
    }
    if after >= times_s.len() {
        return hold(times_s.len() - 1);
    }
    let i = after - 1;
    let frac = (t_s - times_s[i]) / (times_s[i + 1] - times_s[i]);
    let lerp = |y: &[Real]| y[i] + frac * (y[i + 1] - y[i]);
    Setpoint {
        position_m: lerp(positions_m),
        velocity_m_s: lerp(velocities_m_s),
        acceleration_m_s2: lerp(accelerations_m_s2),
    }
}

/// Pushes the direction changes of the sampled velocities within `[t0_s, t1_s]`.
pub(super) fn reversals(
    times_s: &[Real],
    velocities_m_s: &[Real],
    t0_s: Real,
    t1_s: Real,
    out: &mut Vec<Real>,
) {
    // The last sample with a non-zero velocity.
    let mut last_moving: Option<usize> = None;
    for (i, &v) in velocities_m_s.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        if let Some(j) = last_moving
            && velocities_m_s[j].signum() != v.signum()
        {
            let t = if j + 1 == i {
                // Zero crossing of the straight line between the two samples.
                let vj = velocities_m_s[j];
                times_s[j] + (times_s[i] - times_s[j]) * vj / (vj - v)
            } else {
                // A dwell at rest between samples j + 1 and i − 1: its middle.
                0.5 * (times_s[j + 1] + times_s[i - 1])
            };
            if t >= t0_s && t <= t1_s {
                out.push(t);
            }
        }
        last_moving = Some(i);
    }
}

/// Checks a table: equal non-empty columns, finite values, strictly increasing times.
pub(super) fn check(
    times_s: &[Real],
    positions_m: &[Real],
    velocities_m_s: &[Real],
    accelerations_m_s2: &[Real],
) -> Result<(), ParamError> {
    if times_s.is_empty() {
        return Err(ParamError::new("t_s", "a table needs at least one sample"));
    }
    let n = times_s.len();
    for (key, column) in [
        ("position_m", positions_m),
        ("velocity_m_s", velocities_m_s),
        ("acceleration_m_s2", accelerations_m_s2),
    ] {
        if column.len() != n {
            return Err(ParamError::new(
                key,
                format!("has {} samples, t_s has {n}", column.len()),
            ));
        }
    }
    for (key, column) in
        COLUMNS
            .iter()
            .zip([times_s, positions_m, velocities_m_s, accelerations_m_s2])
    {
        for (i, &value) in column.iter().enumerate() {
            ParamError::finite(&format!("{key}[{i}]"), value)?;
        }
    }
    for i in 1..n {
        if times_s[i] <= times_s[i - 1] {
            return Err(ParamError::new(
                format!("t_s[{i}]"),
                format!(
                    "times must increase strictly, got {} after {}",
                    times_s[i],
                    times_s[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Builds a checked table, filling missing derivatives by finite differences.
pub(super) fn from_samples(
    times_s: Vec<Real>,
    positions_m: Vec<Real>,
    velocities_m_s: Option<Vec<Real>>,
    accelerations_m_s2: Option<Vec<Real>>,
) -> Result<Trajectory, ParamError> {
    let n = times_s.len();
    // Check the given columns before differentiating them.
    let zeros = vec![0.0; n];
    check(
        &times_s,
        &positions_m,
        velocities_m_s.as_deref().unwrap_or(&zeros),
        accelerations_m_s2.as_deref().unwrap_or(&zeros),
    )?;
    let velocities_m_s = velocities_m_s.unwrap_or_else(|| derivative(&times_s, &positions_m));
    let accelerations_m_s2 =
        accelerations_m_s2.unwrap_or_else(|| derivative(&times_s, &velocities_m_s));
    Ok(Trajectory::Table {
        times_s,
        positions_m,
        velocities_m_s,
        accelerations_m_s2,
    })
}

/// dy/dt at each sample: the derivative of the parabola through the sample and its two
/// neighbours (second order on uneven spacing); one-sided at the ends; zero for one sample.
pub(super) fn derivative(times_s: &[Real], y: &[Real]) -> Vec<Real> {
    let n = times_s.len();
    let mut dy = vec![0.0; n];
    if n < 2 {
        return dy;
    }
    dy[0] = (y[1] - y[0]) / (times_s[1] - times_s[0]);
    dy[n - 1] = (y[n - 1] - y[n - 2]) / (times_s[n - 1] - times_s[n - 2]);
    for i in 1..n - 1 {
        let h_before = times_s[i] - times_s[i - 1];
        let h_after = times_s[i + 1] - times_s[i];
        let slope_before = (y[i] - y[i - 1]) / h_before;
        let slope_after = (y[i + 1] - y[i]) / h_after;
        // Slopes weighted by the opposite interval.
        dy[i] = (h_after * slope_before + h_before * slope_after) / (h_before + h_after);
    }
    dy
}

/// Parses a trajectory CSV (see [`Trajectory::from_csv_str`]).
pub(super) fn parse_csv(text: &str, file_name: &str) -> Result<Trajectory, Error> {
    // An error at 1-based `line`, `column` (in characters), about column `key` of the table.
    let at = |line: usize, column: usize, key: &str, message: String| -> Error {
        InputError::new(file_name, message)
            .at(line, column)
            .key(key)
            .into()
    };
    let located = |line: usize, message: String| at(line, 1, "", message);
    // Each line with the number of characters its trimming took off the front.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, raw)| {
            let line = raw.trim_start_matches('\u{feff}').trim();
            let lead = raw[..raw.len() - raw.trim_start_matches('\u{feff}').trim_start().len()]
                .chars()
                .count();
            (i + 1, line, lead)
        })
        .filter(|(_, line, _)| !line.is_empty() && !line.starts_with('#'));

    let Some((header_line, header, _)) = lines.next() else {
        return Err(located(
            1,
            format!(
                "empty file: expected a header naming the columns {}",
                columns_list()
            ),
        ));
    };
    // For each field of a row, which column it is (index into COLUMNS).
    let mut field_column = Vec::new();
    for name in header.split(',').map(str::trim) {
        let Some(column) = COLUMNS.iter().position(|&c| c == name) else {
            return Err(located(
                header_line,
                format!(
                    "unknown column `{name}`; allowed columns: {}",
                    columns_list()
                ),
            ));
        };
        if field_column.contains(&column) {
            return Err(located(
                header_line,
                format!("column `{name}` appears twice"),
            ));
        }
        field_column.push(column);
    }
    for (required, name) in COLUMNS.iter().enumerate().take(2) {
        if !field_column.contains(&required) {
            return Err(located(
                header_line,
                format!(
                    "missing column `{name}`; the header must name {} (found `{header}`)",
                    columns_list()
                ),
            ));
        }
    }

    let mut columns: [Vec<Real>; 4] = Default::default();
    let mut last_time: Option<Real> = None;
    let mut last_line = header_line;
    for (line_no, line, lead) in lines {
        last_line = line_no;
        let mut fields = 0;
        // 1-based character column where the current field starts.
        let mut start = lead + 1;
        for (field, raw) in line.split(',').enumerate() {
            let field_start = start + (raw.chars().count() - raw.trim_start().chars().count());
            start += raw.chars().count() + 1;
            let text = raw.trim();
            fields += 1;
            let Some(&column) = field_column.get(field) else {
                continue;
            };
            let name = COLUMNS[column];
            let value: Real = text.parse().map_err(|_| {
                at(
                    line_no,
                    field_start,
                    name,
                    format!("malformed number `{text}`"),
                )
            })?;
            if !value.is_finite() {
                return Err(at(
                    line_no,
                    field_start,
                    name,
                    format!("must be finite, got `{text}`"),
                ));
            }
            columns[column].push(value);
        }
        if fields != field_column.len() {
            return Err(located(
                line_no,
                format!("expected {} fields, found {fields}", field_column.len()),
            ));
        }
        let t = *columns[0].last().unwrap_or(&0.0);
        if let Some(previous) = last_time
            && t <= previous
        {
            let what = if t == previous {
                "repeats"
            } else {
                "runs backwards"
            };
            return Err(located(
                line_no,
                format!("time {what}: t_s = {t} after {previous} (times must increase strictly)"),
            ));
        }
        last_time = Some(t);
    }
    if columns[0].is_empty() {
        return Err(located(
            last_line,
            "no data rows after the header".to_string(),
        ));
    }
    let [times_s, positions_m, velocities_m_s, accelerations_m_s2] = columns;
    let given = |column: usize, values: Vec<Real>| field_column.contains(&column).then_some(values);
    from_samples(
        times_s,
        positions_m,
        given(2, velocities_m_s),
        given(3, accelerations_m_s2),
    )
    .map_err(|p| InputError::new(file_name, p.message).key(p.key).into())
}

fn columns_list() -> String {
    "`t_s`, `position_m` and optionally `velocity_m_s`, `acceleration_m_s2`".to_string()
}
