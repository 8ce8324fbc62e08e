//! The CSV trace reads back: header with units, one row per (decimated) servo cycle, every
//! value bit for bit.

use crate::common;
use crate::record_support;

use record_support::*;
use resodrive::core::MAX_TONES;
use resodrive::record::{CsvConfig, CsvSink};

fn write(cycles: u64, config: &CsvConfig) -> String {
    let mut sink = CsvSink::new(Vec::new(), &XY_AXES, config).expect("csv");
    drive(&mut sink, cycles, 2);
    assert_eq!(sink.rows(), cycles.div_ceil(u64::from(config.every)));
    String::from_utf8(sink.finish().expect("csv closes")).expect("UTF-8")
}

#[test]
fn header_names_every_column_with_its_unit_and_axis() {
    let text = write(1, &CsvConfig::default());
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let per_axis = 7 + 2 * MAX_TONES + 4 + SIGNALS.channels.len();
    assert_eq!(header.len(), 1 + 2 * per_axis);
    assert_eq!(header[0], "t_s");
    for axis in ["x", "y"] {
        for column in common::AXIS_CSV_COLUMNS {
            let name = format!("{axis}.{column}");
            assert_eq!(header.iter().filter(|h| **h == name).count(), 1, "{name}");
        }
    }
}

#[test]
fn rows_read_back_exactly_and_decimate() {
    let config = CsvConfig {
        every: 4,
        tone_columns: 2,
    };
    let text = write(1001, &config);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 251); // cycles 0, 4, …, 1000
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        let cycle = 4 * i as u64;
        let num = |name: &str| -> f64 { row[col(name)].parse().expect("a number") };
        assert_eq!(num("t_s"), cycle_end_s(cycle));
        for axis in [0, 1] {
            let f = frame(cycle, axis);
            let p = ["x", "y"][axis];
            assert_eq!(num(&format!("{p}.position_m")), f.position_m);
            assert_eq!(num(&format!("{p}.error_m")), f.error_m);
            assert_eq!(num(&format!("{p}.effort")), f.effort);
            assert_eq!(num(&format!("{p}.friction_n")), f.friction_n);
            assert_eq!(
                num(&format!("{p}.vibrator_tip_velocity_m_s")),
                f.channels[1]
            );
            assert_eq!(num(&format!("{p}.electrode")), f.waveform.electrode.sign());
            assert_eq!(
                num(&format!("{p}.tone0_frequency_hz")),
                f.waveform.tones()[0].frequency_hz
            );
        }
        // x drives one tone, y two: x's second slot is empty, y's is filled.
        assert_eq!(row[col("x.tone1_amplitude_n")], "");
        assert_eq!(
            num("y.tone1_frequency_hz"),
            frame(cycle, 1).waveform.tones()[1].frequency_hz
        );
    }
}

#[test]
fn zero_decimation_is_refused() {
    let err = CsvSink::new(
        Vec::new(),
        &XY_AXES[..1],
        &CsvConfig {
            every: 0,
            ..CsvConfig::default()
        },
    )
    .err()
    .expect("every = 0 refused");
    assert!(err.to_string().contains("every"), "{err}");
}
