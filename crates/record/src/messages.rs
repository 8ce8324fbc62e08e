//! The JSON messages, written straight into a reused buffer from fixed layouts (no
//! serializer, no JSON tree).

use crate::chain::Pose;
use resodrive_core::{AxisFrame, Channel, Real, Signals, SubstepFrame};

/// Simulated time [s] → MCAP log time [ns], rounded; negative or NaN times give 0.
#[inline]
pub fn time_ns(t_s: Real) -> u64 {
    // `as` saturates: negative → 0, NaN → 0, beyond ~584 years → u64::MAX.
    (t_s * 1e9).round() as u64
}

/// Appends `v` as serde_json writes an `f64`: the shortest round-trip digits (zmij, the
/// formatter serde_json uses), `null` for NaN and ±∞.
#[inline]
fn put_f64(buf: &mut Vec<u8>, v: Real) {
    if v.is_finite() {
        buf.extend_from_slice(zmij::Buffer::new().format_finite(v).as_bytes());
    } else {
        buf.extend_from_slice(b"null");
    }
}

/// Appends `key` (a JSON fragment such as `,"cycle":`, written once in the source) and `v`.
#[inline]
fn field(buf: &mut Vec<u8>, key: &[u8], v: Real) {
    buf.extend_from_slice(key);
    put_f64(buf, v);
}

/// Appends `,"<name>":` and `v` for a motor channel (its name needs no JSON escaping: letters,
/// digits and `_`, as [`Channel::name`] says).
#[inline]
fn channel_field(buf: &mut Vec<u8>, channel: &Channel, v: Real) {
    debug_assert!(
        channel
            .name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_')
    );
    buf.extend_from_slice(b",\"");
    buf.extend_from_slice(channel.name.as_bytes());
    buf.extend_from_slice(b"\":");
    put_f64(buf, v);
}

/// Appends `items` as a JSON array of numbers.
#[inline]
fn put_array(buf: &mut Vec<u8>, items: impl Iterator<Item = Real>) {
    buf.push(b'[');
    for (i, v) in items.enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        put_f64(buf, v);
    }
    buf.push(b']');
}

/// Appends `s` as a JSON string, escaped as serde_json escapes it.
fn put_str(buf: &mut Vec<u8>, s: &str) {
    // Writing into a Vec cannot fail and a &str always serialises.
    let _ = serde_json::to_writer(&mut *buf, s);
}

/// Appends the `/resodrive/<axis>/servo` JSON of `f` to `buf`: the object serde_json wrote
/// from the message struct (the same keys in the same order, the same number formatting, so
/// the same bytes; `servo_bytes_equal_serde_json` checks it), from field names fixed at
/// compile time and one float formatter call per number, with no serializer in between.
/// The motor's channels close the object, named as `signals` (the axis' schema) declares.
pub fn write_servo(buf: &mut Vec<u8>, signals: &Signals, cycle: u64, t_s: Real, f: &AxisFrame) {
    let tones = f.waveform.tones();
    field(buf, b"{\"t_s\":", t_s);
    buf.extend_from_slice(b",\"cycle\":");
    buf.extend_from_slice(itoa::Buffer::new().format(cycle).as_bytes());
    field(buf, b",\"command_m\":", f.command_m);
    field(buf, b",\"command_velocity_m_s\":", f.command_velocity_m_s);
    field(buf, b",\"position_m\":", f.position_m);
    field(buf, b",\"encoder_m\":", f.encoder_m);
    field(buf, b",\"error_m\":", f.error_m);
    field(buf, b",\"velocity_m_s\":", f.velocity_m_s);
    // The same figures in units a plot's axis steps through (a viewer's axis ticks do not go
    // below 1e-3, so a micrometre error in metres draws flat).
    field(buf, b",\"command_um\":", f.command_m * 1e6);
    field(buf, b",\"position_um\":", f.position_m * 1e6);
    field(buf, b",\"encoder_um\":", f.encoder_m * 1e6);
    field(buf, b",\"error_nm\":", f.error_m * 1e9);
    field(buf, b",\"velocity_mm_s\":", f.velocity_m_s * 1e3);
    field(
        buf,
        b",\"command_velocity_mm_s\":",
        f.command_velocity_m_s * 1e3,
    );
    field(buf, b",\"effort\":", f.effort);
    buf.extend_from_slice(b",\"tone_amplitudes_n\":");
    put_array(buf, tones.iter().map(|t| t.amplitude_n));
    buf.extend_from_slice(b",\"tone_frequencies_hz\":");
    put_array(buf, tones.iter().map(|t| t.frequency_hz));
    buf.extend_from_slice(b",\"electrode\":");
    buf.extend_from_slice(
        itoa::Buffer::new()
            .format(f.waveform.electrode.sign() as i8)
            .as_bytes(),
    );
    field(buf, b",\"normal_load_n\":", f.normal_load_n);
    field(buf, b",\"friction_n\":", f.friction_n);
    field(buf, b",\"guide_friction_n\":", f.guide_friction_n);
    for (channel, &v) in signals.channels.iter().zip(&f.channels) {
        channel_field(buf, channel, v);
    }
    buf.push(b'}');
}

/// Appends the `/resodrive/<axis>/substep` JSON of `f` to `buf` (as [`write_servo`]: fixed
/// keys, serde_json's bytes), with the channels `signals` reports per substep.
pub fn write_substep(buf: &mut Vec<u8>, signals: &Signals, f: &SubstepFrame) {
    field(buf, b"{\"t_s\":", f.t_s);
    field(buf, b",\"position_m\":", f.position_m);
    field(buf, b",\"velocity_m_s\":", f.velocity_m_s);
    field(buf, b",\"acceleration_m_s2\":", f.acceleration_m_s2);
    field(buf, b",\"drive_force_n\":", f.drive_force_n);
    field(buf, b",\"normal_load_n\":", f.normal_load_n);
    field(buf, b",\"friction_n\":", f.friction_n);
    field(buf, b",\"guide_friction_n\":", f.guide_friction_n);
    for (i, channel) in signals.substep_channels() {
        channel_field(buf, channel, f.channels[i]);
    }
    buf.push(b'}');
}

/// `foxglove.Time`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp {
    sec: u64,
    nsec: u32,
}

impl Stamp {
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// Something that yields the `(parent, child, pose)` of each published frame, in order.
pub trait TransformSource {
    /// Number of transforms.
    fn len(&self) -> usize;
    /// Transform `i`: parent frame, child frame, pose.
    fn get(&self, i: usize) -> (&str, &str, Pose);
}

/// Appends a `foxglove.FrameTransforms` JSON message to `buf` (serde_json's bytes for
/// `{"transforms":[{"timestamp":{"sec","nsec"},"parent_frame_id","child_frame_id",
/// "translation":{"x","y","z"},"rotation":{"x","y","z","w"}}, ...]}`).
pub fn write_frame_transforms<T: TransformSource>(buf: &mut Vec<u8>, stamp: Stamp, source: &T) {
    let mut sec = itoa::Buffer::new();
    let mut nsec = itoa::Buffer::new();
    let (sec, nsec) = (sec.format(stamp.sec), nsec.format(stamp.nsec));
    buf.extend_from_slice(b"{\"transforms\":[");
    for i in 0..source.len() {
        let (parent, child, pose) = source.get(i);
        let [x, y, z] = pose.translation_m;
        let [qx, qy, qz, qw] = pose.rotation;
        if i > 0 {
            buf.push(b',');
        }
        buf.extend_from_slice(b"{\"timestamp\":{\"sec\":");
        buf.extend_from_slice(sec.as_bytes());
        buf.extend_from_slice(b",\"nsec\":");
        buf.extend_from_slice(nsec.as_bytes());
        buf.extend_from_slice(b"},\"parent_frame_id\":");
        put_str(buf, parent);
        buf.extend_from_slice(b",\"child_frame_id\":");
        put_str(buf, child);
        field(buf, b",\"translation\":{\"x\":", x);
        field(buf, b",\"y\":", y);
        field(buf, b",\"z\":", z);
        field(buf, b"},\"rotation\":{\"x\":", qx);
        field(buf, b",\"y\":", qy);
        field(buf, b",\"z\":", qz);
        field(buf, b",\"w\":", qw);
        buf.push(b'}');
        buf.push(b'}');
    }
    buf.extend_from_slice(b"]}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_core::{Electrode, ModeDirection, Tone, Waveform};

    #[test]
    fn servo_message_carries_every_field_and_tone() {
        let mut waveform = Waveform::silent();
        waveform.push(Tone {
            amplitude_n: 12.5,
            frequency_hz: 155e3,
            phase_rad: 0.0,
            mode: ModeDirection::OBLIQUE,
        });
        waveform.push(Tone {
            amplitude_n: 3.0,
            frequency_hz: 310e3,
            phase_rad: 0.0,
            mode: ModeDirection::TANGENTIAL,
        });
        waveform.electrode = Electrode::Reverse;
        let frame = AxisFrame {
            position_m: 1.25e-6,
            error_m: -3.5e-9,
            effort: -0.5,
            waveform,
            signals: &reference::PLATE,
            channels: [2.5e-6, -1e-3, 0.0, 0.0],
            ..Default::default()
        };
        let mut buf = Vec::new();
        write_servo(&mut buf, &reference::PLATE, 7, 3.5e-4, &frame);
        let v: serde_json::Value = serde_json::from_slice(&buf).expect("valid JSON");
        assert_eq!(v["cycle"], 7);
        assert_eq!(v["t_s"], 3.5e-4);
        assert_eq!(v["position_m"], 1.25e-6);
        assert!((v["position_um"].as_f64().expect("number") - 1.25).abs() < 1e-12);
        assert!((v["error_nm"].as_f64().expect("number") + 3.5).abs() < 1e-12);
        assert_eq!(v["effort"], -0.5);
        assert_eq!(v["electrode"], -1);
        assert_eq!(v["tone_amplitudes_n"], serde_json::json!([12.5, 3.0]));
        assert_eq!(v["tone_frequencies_hz"], serde_json::json!([155e3, 310e3]));
        assert_eq!(v["vibrator_angle_rad"], 2.5e-6);
        assert_eq!(v["vibrator_tip_velocity_m_s"], -1e-3);
        let schema: serde_json::Value =
            serde_json::from_str(&crate::schemas::servo_schema(&reference::PLATE))
                .expect("schema parses");
        let keys: Vec<&String> = v.as_object().expect("object").keys().collect();
        let required: Vec<&str> = schema["required"]
            .as_array()
            .expect("array")
            .iter()
            .filter_map(|k| k.as_str())
            .collect();
        assert_eq!(keys.len(), required.len());
        for k in keys {
            assert!(
                required.contains(&k.as_str()),
                "{k} missing from the schema"
            );
        }
    }

    /// The messages as serde_json wrote them from structs (the layout before it was fixed
    /// in the source): the reference the fixed layouts must equal byte for byte.
    mod reference {
        use super::super::{Pose, TransformSource};
        use resodrive_core::{AxisFrame, Channel, Real, Signals, SubstepFrame};
        use serde::Serialize;

        /// A channel named `name` (the messages carry names only), per substep or not.
        const fn named(name: &'static str, substep: bool) -> Channel {
            let substep = if substep { Some("") } else { None };
            let (unit, description) = ("", "");
            Channel {
                name,
                unit,
                description,
                substep,
            }
        }

        /// The resonant plate's channel names (the motor crate is not a dependency of this
        /// one): the angle per substep and per cycle, the tip velocity per cycle.
        pub const PLATE: Signals = Signals {
            channels: &[
                named("vibrator_angle_rad", true),
                named("vibrator_tip_velocity_m_s", false),
            ],
            noise: Some(1),
        };

        #[derive(Serialize)]
        struct ServoMessage {
            t_s: Real,
            cycle: u64,
            command_m: Real,
            command_velocity_m_s: Real,
            position_m: Real,
            encoder_m: Real,
            error_m: Real,
            velocity_m_s: Real,
            command_um: Real,
            position_um: Real,
            encoder_um: Real,
            error_nm: Real,
            velocity_mm_s: Real,
            command_velocity_mm_s: Real,
            effort: Real,
            tone_amplitudes_n: Vec<Real>,
            tone_frequencies_hz: Vec<Real>,
            electrode: i8,
            normal_load_n: Real,
            friction_n: Real,
            guide_friction_n: Real,
            vibrator_angle_rad: Real,
            vibrator_tip_velocity_m_s: Real,
        }

        pub fn servo(cycle: u64, t_s: Real, f: &AxisFrame) -> Vec<u8> {
            let tones = f.waveform.tones();
            serde_json::to_vec(&ServoMessage {
                t_s,
                cycle,
                command_m: f.command_m,
                command_velocity_m_s: f.command_velocity_m_s,
                position_m: f.position_m,
                encoder_m: f.encoder_m,
                error_m: f.error_m,
                velocity_m_s: f.velocity_m_s,
                command_um: f.command_m * 1e6,
                position_um: f.position_m * 1e6,
                encoder_um: f.encoder_m * 1e6,
                error_nm: f.error_m * 1e9,
                velocity_mm_s: f.velocity_m_s * 1e3,
                command_velocity_mm_s: f.command_velocity_m_s * 1e3,
                effort: f.effort,
                tone_amplitudes_n: tones.iter().map(|t| t.amplitude_n).collect(),
                tone_frequencies_hz: tones.iter().map(|t| t.frequency_hz).collect(),
                electrode: f.waveform.electrode.sign() as i8,
                normal_load_n: f.normal_load_n,
                friction_n: f.friction_n,
                guide_friction_n: f.guide_friction_n,
                vibrator_angle_rad: f.channels[0],
                vibrator_tip_velocity_m_s: f.channels[1],
            })
            .expect("serialises")
        }

        #[derive(Serialize)]
        struct SubstepMessage {
            t_s: Real,
            position_m: Real,
            velocity_m_s: Real,
            acceleration_m_s2: Real,
            drive_force_n: Real,
            normal_load_n: Real,
            friction_n: Real,
            guide_friction_n: Real,
            vibrator_angle_rad: Real,
        }

        pub fn substep(f: &SubstepFrame) -> Vec<u8> {
            serde_json::to_vec(&SubstepMessage {
                t_s: f.t_s,
                position_m: f.position_m,
                velocity_m_s: f.velocity_m_s,
                acceleration_m_s2: f.acceleration_m_s2,
                drive_force_n: f.drive_force_n,
                normal_load_n: f.normal_load_n,
                friction_n: f.friction_n,
                guide_friction_n: f.guide_friction_n,
                vibrator_angle_rad: f.channels[0],
            })
            .expect("serialises")
        }

        #[derive(Serialize)]
        struct Stamp {
            sec: u64,
            nsec: u32,
        }
        #[derive(Serialize)]
        struct Vector3 {
            x: Real,
            y: Real,
            z: Real,
        }
        #[derive(Serialize)]
        struct Quaternion {
            x: Real,
            y: Real,
            z: Real,
            w: Real,
        }
        #[derive(Serialize)]
        struct FrameTransform<'a> {
            timestamp: Stamp,
            parent_frame_id: &'a str,
            child_frame_id: &'a str,
            translation: Vector3,
            rotation: Quaternion,
        }
        #[derive(Serialize)]
        struct FrameTransforms<'a> {
            transforms: Vec<FrameTransform<'a>>,
        }

        pub fn frame_transforms<T: TransformSource>(ns: u64, source: &T) -> Vec<u8> {
            let transforms = (0..source.len())
                .map(|i| {
                    let (parent_frame_id, child_frame_id, pose): (&str, &str, Pose) = source.get(i);
                    let [x, y, z] = pose.translation_m;
                    let [qx, qy, qz, qw] = pose.rotation;
                    FrameTransform {
                        timestamp: Stamp {
                            sec: ns / 1_000_000_000,
                            nsec: (ns % 1_000_000_000) as u32,
                        },
                        parent_frame_id,
                        child_frame_id,
                        translation: Vector3 { x, y, z },
                        rotation: Quaternion {
                            x: qx,
                            y: qy,
                            z: qz,
                            w: qw,
                        },
                    }
                })
                .collect();
            serde_json::to_vec(&FrameTransforms { transforms }).expect("serialises")
        }
    }

    /// Awkward doubles: zeros of both signs, subnormals, the extremes, non-finite values
    /// (`null`), integers, and values that need all 17 digits.
    const AWKWARD: [Real; 16] = [
        0.0,
        -0.0,
        5e-324,
        -2.2250738585072014e-308,
        Real::MAX,
        Real::MIN,
        Real::NAN,
        Real::INFINITY,
        Real::NEG_INFINITY,
        1.0,
        -12345678.0,
        1e21,
        0.1 + 0.2,
        1.25e-6,
        -3.5e-9,
        155_000.0,
    ];

    /// A deterministic stream of doubles over many magnitudes (xorshift, no dependency).
    fn doubles(seed: u64) -> impl FnMut() -> Real {
        let mut state = seed | 1;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            if state.is_multiple_of(7) {
                AWKWARD[(state >> 8) as usize % AWKWARD.len()]
            } else {
                // Random mantissa, exponent over ±40 decades.
                let m = (state >> 11) as Real / (1u64 << 53) as Real - 0.5;
                m * 10f64.powi(((state >> 3) % 81) as i32 - 40)
            }
        }
    }

    #[test]
    fn servo_bytes_equal_serde_json() {
        let mut next = doubles(0x5eed);
        let mut buf = Vec::new();
        for k in 0..5000u64 {
            let mut waveform = Waveform::silent();
            for _ in 0..(k % 4) {
                waveform.push(Tone {
                    amplitude_n: next(),
                    frequency_hz: next(),
                    phase_rad: 0.0,
                    mode: ModeDirection::OBLIQUE,
                });
            }
            waveform.electrode = if k % 3 == 0 {
                Electrode::Reverse
            } else {
                Electrode::Forward
            };
            let frame = AxisFrame {
                command_m: next(),
                command_velocity_m_s: next(),
                position_m: next(),
                encoder_m: next(),
                error_m: next(),
                velocity_m_s: next(),
                effort: next(),
                waveform,
                normal_load_n: next(),
                friction_n: next(),
                guide_friction_n: next(),
                signals: &reference::PLATE,
                channels: [next(), next(), 0.0, 0.0],
            };
            let cycle = if k % 5 == 0 { u64::MAX - k } else { k * 977 };
            let t_s = next();
            buf.clear();
            write_servo(&mut buf, &reference::PLATE, cycle, t_s, &frame);
            assert_eq!(
                String::from_utf8_lossy(&buf),
                String::from_utf8_lossy(&reference::servo(cycle, t_s, &frame)),
                "message {k}"
            );
        }
    }

    #[test]
    fn substep_bytes_equal_serde_json() {
        let mut next = doubles(0xface);
        let mut buf = Vec::new();
        for k in 0..5000 {
            let frame = SubstepFrame {
                t_s: next(),
                position_m: next(),
                velocity_m_s: next(),
                acceleration_m_s2: next(),
                drive_force_n: next(),
                normal_load_n: next(),
                friction_n: next(),
                guide_friction_n: next(),
                channels: [next(), next(), 0.0, 0.0],
            };
            buf.clear();
            write_substep(&mut buf, &reference::PLATE, &frame);
            assert_eq!(buf, reference::substep(&frame), "message {k}");
        }
    }

    /// Transforms with names that need escaping and drawn poses.
    struct Drawn(Vec<(String, String, Pose)>);

    impl TransformSource for Drawn {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn get(&self, i: usize) -> (&str, &str, Pose) {
            let (p, c, pose) = &self.0[i];
            (p, c, *pose)
        }
    }

    #[test]
    fn frame_transform_bytes_equal_serde_json() {
        let mut next = doubles(0xbeef);
        let names = [
            "base",
            "world",
            "x_carriage",
            "quote\"d",
            "back\\slash",
            "tab\t",
            "µ-stage",
        ];
        let mut buf = Vec::new();
        for k in 0..500usize {
            let transforms = (0..k % 5)
                .map(|j| {
                    (
                        names[(k + j) % names.len()].to_owned(),
                        names[(k + 2 * j + 1) % names.len()].to_owned(),
                        Pose {
                            translation_m: [next(), next(), next()],
                            rotation: [next(), next(), next(), next()],
                        },
                    )
                })
                .collect();
            let source = Drawn(transforms);
            let ns = (k as u64) * 1_234_567_891;
            buf.clear();
            write_frame_transforms(&mut buf, Stamp::from_ns(ns), &source);
            assert_eq!(
                String::from_utf8_lossy(&buf),
                String::from_utf8_lossy(&reference::frame_transforms(ns, &source)),
                "message {k}"
            );
        }
    }

    #[test]
    fn time_rounds_to_nanoseconds() {
        assert_eq!(time_ns(0.00005), 50_000);
        assert_eq!(time_ns(1.0 + 0.4e-9), 1_000_000_000);
        assert_eq!(time_ns(-1.0), 0);
        assert_eq!(time_ns(Real::NAN), 0);
        let s = Stamp::from_ns(2_500_000_001);
        assert_eq!((s.sec, s.nsec), (2, 500_000_001));
    }
}
