//! One sink for several: tuples and `Option` of sinks fan frames out without boxing, and
//! substeps go only to the members that want them.

use crate::record_support;

use record_support::*;
use resodrive::core::{AxisFrame, Real, SubstepFrame, TraceSink};
use resodrive::record::{CsvConfig, CsvSink, McapConfig, McapSink, WavConfig, WavSink};
use std::io::Cursor;

/// Counts calls; wants substeps when told to.
#[derive(Default)]
struct Counter {
    wants: bool,
    servo: u64,
    substeps: u64,
}

impl TraceSink for Counter {
    fn servo(&mut self, _cycle: u64, _t_s: Real, _axes: &[AxisFrame]) {
        self.servo += 1;
    }
    fn wants_substeps(&self) -> bool {
        self.wants
    }
    fn substep(&mut self, _axis: usize, _frame: &SubstepFrame) {
        self.substeps += 1;
    }
}

#[test]
fn tuples_fan_out_and_route_substeps_to_who_wants_them() {
    let mut sinks = (
        Counter {
            wants: true,
            ..Counter::default()
        },
        Counter::default(),
        None::<Counter>,
    );
    assert!(sinks.wants_substeps());
    drive(&mut sinks, 100, 2);
    assert_eq!((sinks.0.servo, sinks.1.servo), (100, 100));
    assert_eq!(sinks.0.substeps, 100 * 2 * SUBSTEPS_PER_CYCLE as u64);
    assert_eq!(
        sinks.1.substeps, 0,
        "a sink that does not want substeps gets none"
    );

    let mut quiet = (Counter::default(), None::<Counter>);
    assert!(
        !quiet.wants_substeps(),
        "no member wants substeps: the engine builds none"
    );
    drive(&mut quiet, 10, 2);
    assert_eq!(quiet.0.substeps, 0);
}

#[test]
fn mcap_csv_and_wav_record_together() {
    let mcap = McapSink::new(
        Cursor::new(Vec::new()),
        &run_info(3),
        &xy_chain(),
        &McapConfig::default(),
    )
    .expect("mcap");
    let csv = CsvSink::new(Vec::new(), &XY_AXES, &CsvConfig::default()).expect("csv");
    let wav = WavSink::new(&WavConfig {
        servo_rate_hz: 1.0 / SERVO_PERIOD_S,
        gain: Default::default(),
        axis: None,
        expected_cycles: 500,
    })
    .expect("wav");
    let mut all = (Some(mcap), Some(csv), Some(wav));
    drive(&mut all, 500, 2);
    let (mcap, csv, wav) = all;

    let bytes = mcap
        .expect("mcap")
        .finish(&metrics())
        .expect("mcap closes")
        .into_inner();
    let servo_x = resodrive::record::mcap::MessageStream::new(&bytes)
        .expect("stream")
        .filter(|m| {
            m.as_ref()
                .is_ok_and(|m| m.channel.topic == "/resodrive/x/servo")
        })
        .count();
    assert_eq!(servo_x, 500);
    assert_eq!(
        bytes,
        mcap_bytes(500, &McapConfig::default(), 3),
        "the tee changes nothing"
    );

    let csv = csv.expect("csv");
    assert_eq!(csv.rows(), 500);
    let wav = wav.expect("wav");
    assert_eq!(wav.samples().len(), 500);
}
