//! The data recorder of the virtual C-867: up to [`TABLES`] tables of [`POINTS`] points,
//! one sample every `RTR` servo cycles from the trigger on (`RTR`, `DRC`, `DRT`, `DRL?`,
//! `DRR?`, `HDR?`). Memory is fixed: the tables stop filling when full.

use crate::gcs::{self, GcsError};
use resodrive_core::Real;

/// Number of record tables.
pub const TABLES: usize = 8;
/// Points per table (a C-867.2U2 holds 8192; `HDR?` says so).
pub const POINTS: usize = 8192;

/// What a table records (`DRC table source option`): the C-867's record options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordOption {
    /// 0: nothing.
    Nothing,
    /// 1: commanded (target) position of the profile [PI units].
    CommandedPosition,
    /// 2: actual position, the encoder [PI units].
    ActualPosition,
    /// 3: position error, commanded − encoder [PI units].
    PositionError,
    /// 70: commanded velocity [PI units/s].
    CommandedVelocity,
    /// 72: actual velocity [PI units/s].
    ActualVelocity,
    /// 73: motor output, the controller's effort in [−1, 1].
    MotorOutput,
    /// 200: normal load at the drive tip [N] (resodrive's own option).
    NormalLoad,
}

impl RecordOption {
    /// Every option with its number and the name `HDR?` and `DRR?` show.
    pub const ALL: [(u32, RecordOption, &'static str); 8] = [
        (0, RecordOption::Nothing, "Nothing is recorded"),
        (
            1,
            RecordOption::CommandedPosition,
            "Commanded position of axis",
        ),
        (2, RecordOption::ActualPosition, "Real position of axis"),
        (3, RecordOption::PositionError, "Position error of axis"),
        (
            70,
            RecordOption::CommandedVelocity,
            "Commanded velocity of axis",
        ),
        (72, RecordOption::ActualVelocity, "Actual velocity of axis"),
        (
            73,
            RecordOption::MotorOutput,
            "Motor output (effort -1..1) of axis",
        ),
        (
            200,
            RecordOption::NormalLoad,
            "Normal load at the drive tip (N) of axis",
        ),
    ];

    fn from_number(n: u64) -> Option<Self> {
        Self::ALL
            .iter()
            .find(|(k, _, _)| u64::from(*k) == n)
            .map(|(_, o, _)| *o)
    }

    fn number(self) -> u32 {
        Self::ALL
            .iter()
            .find(|(_, o, _)| *o == self)
            .expect("listed")
            .0
    }

    fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, o, _)| *o == self)
            .expect("listed")
            .2
    }
}

/// One sample of one axis, in PI units, from which every option reads.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisSample {
    /// Commanded position [PI units].
    pub commanded: Real,
    /// Encoder position [PI units].
    pub actual: Real,
    /// Commanded velocity [PI units/s].
    pub commanded_velocity: Real,
    /// True velocity [PI units/s].
    pub actual_velocity: Real,
    /// Effort in [−1, 1].
    pub effort: Real,
    /// Normal load at the tip [N].
    pub normal_load_n: Real,
}

impl AxisSample {
    fn read(&self, option: RecordOption) -> Real {
        match option {
            RecordOption::Nothing => 0.0,
            RecordOption::CommandedPosition => self.commanded,
            RecordOption::ActualPosition => self.actual,
            RecordOption::PositionError => self.commanded - self.actual,
            RecordOption::CommandedVelocity => self.commanded_velocity,
            RecordOption::ActualVelocity => self.actual_velocity,
            RecordOption::MotorOutput => self.effort,
            RecordOption::NormalLoad => self.normal_load_n,
        }
    }
}

/// When recording starts (`DRT table source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trigger {
    /// 0 (default) and 1: the next command that changes a target (`MOV`, `MVR`, `FRF`).
    NextMove,
    /// 2: the next command of any kind (then back to 0).
    NextCommand,
    /// 4: at once.
    Immediately,
}

#[derive(Clone, Copy, Debug)]
struct Table {
    axis: usize,
    option: RecordOption,
}

/// The recorder state.
#[derive(Debug)]
pub struct Recorder {
    rate: u32,
    tables: [Table; TABLES],
    trigger: Trigger,
    trigger_code: u32,
    data: Vec<Real>,
    recorded: usize,
    recording: bool,
    phase: u32,
}

impl Default for Recorder {
    fn default() -> Self {
        Self::new()
    }
}

impl Recorder {
    /// The power-on state: rate 10, table i records option 0; trigger 0.
    pub fn new() -> Self {
        Self {
            rate: 10,
            tables: [Table {
                axis: 0,
                option: RecordOption::Nothing,
            }; TABLES],
            trigger: Trigger::NextMove,
            trigger_code: 0,
            data: vec![0.0; TABLES * POINTS],
            recorded: 0,
            recording: false,
            phase: 0,
        }
    }

    /// `RTR?`: servo cycles per sample.
    pub fn rate(&self) -> u32 {
        self.rate
    }

    /// `RTR n`.
    pub fn set_rate(&mut self, n: u64) -> Result<(), GcsError> {
        if n == 0 || n > 1_000_000 {
            return Err(GcsError::OutOfRange);
        }
        self.rate = n as u32;
        Ok(())
    }

    /// `DRC table axis option` (`table` from 1, `axis` an index).
    pub fn configure(&mut self, table: u64, axis: usize, option: u64) -> Result<(), GcsError> {
        let t = table_index(table)?;
        let option = RecordOption::from_number(option).ok_or(GcsError::OutOfRange)?;
        self.tables[t] = Table { axis, option };
        Ok(())
    }

    /// `DRC? table`: (axis index, option number).
    pub fn configuration(&self, table: u64) -> Result<(usize, u32), GcsError> {
        let t = &self.tables[table_index(table)?];
        Ok((t.axis, t.option.number()))
    }

    /// `DRT table source` (table 0: all; the C-867 has one trigger for all tables).
    pub fn set_trigger(&mut self, table: u64, source: u64) -> Result<(), GcsError> {
        if table != 0 {
            table_index(table)?;
        }
        self.trigger = match source {
            0 | 1 => Trigger::NextMove,
            2 => Trigger::NextCommand,
            4 => Trigger::Immediately,
            _ => return Err(GcsError::OutOfRange),
        };
        self.trigger_code = source as u32;
        if self.trigger == Trigger::Immediately {
            self.start();
        }
        Ok(())
    }

    /// `DRT?`: the trigger source number.
    pub fn trigger_code(&self) -> u32 {
        self.trigger_code
    }

    /// Tells the recorder a command arrived (`moves`: it changes a target): starts
    /// recording if the trigger waits for it.
    pub fn command(&mut self, moves: bool) {
        match self.trigger {
            Trigger::NextCommand => {
                self.start();
                self.trigger = Trigger::NextMove;
                self.trigger_code = 0;
            }
            Trigger::NextMove if moves => self.start(),
            _ => {}
        }
    }

    fn start(&mut self) {
        self.recorded = 0;
        self.recording = true;
        self.phase = 0;
    }

    /// Records the servo cycle just done, if a sample is due (`axes`: one sample per axis).
    pub fn sample(&mut self, axes: &[AxisSample]) {
        if !self.recording {
            return;
        }
        if self.phase == 0 {
            let row = self.recorded;
            for (t, table) in self.tables.iter().enumerate() {
                let v = axes.get(table.axis).map_or(0.0, |a| a.read(table.option));
                self.data[t * POINTS + row] = v;
            }
            self.recorded += 1;
            if self.recorded == POINTS {
                self.recording = false;
            }
        }
        self.phase = (self.phase + 1) % self.rate;
    }

    /// `DRL? table`: points recorded so far.
    pub fn recorded(&self, table: u64) -> Result<usize, GcsError> {
        table_index(table)?;
        Ok(self.recorded)
    }

    /// `DRR? start n tables…` (`start` from 1; `tables` from 1, empty: every table whose
    /// option is not 0), with `axis_name` giving the axis identifiers and `servo_s` the
    /// servo period [s]. Asking beyond the recorded points is error 17.
    pub fn read(
        &self,
        start: u64,
        n: u64,
        tables: &[u64],
        axis_name: &dyn Fn(usize) -> String,
        servo_s: Real,
    ) -> Result<Vec<u8>, GcsError> {
        let tables: Vec<usize> = if tables.is_empty() {
            (0..TABLES)
                .filter(|&t| self.tables[t].option != RecordOption::Nothing)
                .collect()
        } else {
            tables
                .iter()
                .map(|&t| table_index(t))
                .collect::<Result<_, _>>()?
        };
        if tables.is_empty() || start == 0 || n == 0 {
            return Err(GcsError::OutOfRange);
        }
        let first = (start - 1) as usize;
        let n = n as usize;
        if first.checked_add(n).is_none_or(|end| end > self.recorded) {
            return Err(GcsError::OutOfRange);
        }
        let mut out = String::with_capacity(256 + n * tables.len() * 16);
        out.push_str("# VERSION = 1 \n# TYPE = 1 \n# SEPARATOR = 32 \n");
        out.push_str(&format!("# DIM = {} \n", tables.len()));
        out.push_str(&format!(
            "# SAMPLE_TIME = {:.6} \n",
            servo_s * Real::from(self.rate)
        ));
        out.push_str(&format!("# NDATA = {n} \n"));
        for (i, &t) in tables.iter().enumerate() {
            let table = &self.tables[t];
            out.push_str(&format!(
                "# NAME{i} = {} {} \n",
                table.option.name(),
                axis_name(table.axis)
            ));
        }
        out.push_str("# END_HEADER \n");
        for row in first..first + n {
            for (i, &t) in tables.iter().enumerate() {
                if i > 0 {
                    out.push(' ');
                }
                out.push_str(&gcs::fmt_g(self.data[t * POINTS + row]));
            }
            out.push_str(if row + 1 == first + n { "\n" } else { " \n" });
        }
        Ok(out.into_bytes())
    }

    /// `HDR?`: the record options, trigger options and table size.
    pub fn help(&self) -> Vec<u8> {
        let mut lines = vec!["#RecordOptions".to_string()];
        for (k, _, name) in RecordOption::ALL {
            lines.push(format!("{k}={name}"));
        }
        lines.push("#TriggerOptions".into());
        lines.push("0=Default setting (as 1)".into());
        lines.push("1=Any command changing position (MOV, MVR, FRF)".into());
        lines.push("2=Next command, then reset to 0".into());
        lines.push("4=Immediately".into());
        lines.push("#Additional information".into());
        lines.push(format!("{TABLES} data recorder tables"));
        lines.push(format!("{POINTS} datapoints per table"));
        gcs::lines(&lines)
    }
}

fn table_index(table: u64) -> Result<usize, GcsError> {
    if (1..=TABLES as u64).contains(&table) {
        Ok(table as usize - 1)
    } else {
        Err(GcsError::OutOfRange)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(x: Real) -> [AxisSample; 2] {
        [
            AxisSample {
                commanded: x,
                actual: x - 0.5,
                ..AxisSample::default()
            },
            AxisSample::default(),
        ]
    }

    #[test]
    fn records_every_rate_cycles_from_the_trigger_and_reads_back_rows() {
        let mut r = Recorder::new();
        r.set_rate(2).unwrap();
        r.configure(1, 0, 1).unwrap();
        r.configure(2, 0, 3).unwrap();
        r.set_trigger(0, 1).unwrap();
        r.sample(&sample(9.0)); // not triggered: nothing
        assert_eq!(r.recorded(1).unwrap(), 0);
        r.command(false);
        assert_eq!(r.recorded(1).unwrap(), 0);
        r.command(true);
        for k in 0..6 {
            r.sample(&sample(k as Real));
        }
        assert_eq!(r.recorded(1).unwrap(), 3);
        let text = String::from_utf8(
            r.read(2, 2, &[1, 2], &|i| format!("{}", i + 1), 5e-5)
                .unwrap(),
        )
        .unwrap();
        assert!(
            text.contains("# DIM = 2 \n# SAMPLE_TIME = 0.000100 \n# NDATA = 2 \n"),
            "{text}"
        );
        let data = text.split("# END_HEADER \n").nth(1).unwrap();
        assert_eq!(data, "2 0.5 \n4 0.5\n");
        assert_eq!(
            r.read(3, 2, &[1], &|_| "1".into(), 5e-5),
            Err(GcsError::OutOfRange)
        );
    }

    #[test]
    fn tables_stop_at_their_size() {
        let mut r = Recorder::new();
        r.set_rate(1).unwrap();
        r.configure(1, 0, 2).unwrap();
        r.set_trigger(0, 4).unwrap();
        for k in 0..POINTS + 100 {
            r.sample(&sample(k as Real));
        }
        assert_eq!(r.recorded(1).unwrap(), POINTS);
        assert!(r.configure(9, 0, 1).is_err());
        assert!(r.configure(1, 0, 99).is_err());
        assert!(r.set_trigger(0, 3).is_err());
    }
}
