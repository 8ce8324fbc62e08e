//! Borrowed views of the frames, serialised straight into a reused buffer (no JSON tree).

use crate::chain::Pose;
use resodrive_core::{AxisFrame, Real, SubstepFrame, Tone};
use serde::ser::{Serialize, SerializeSeq, Serializer};

/// Simulated time [s] → MCAP log time [ns], rounded; negative or NaN times give 0.
#[inline]
pub fn time_ns(t_s: Real) -> u64 {
    // `as` saturates: negative → 0, NaN → 0, beyond ~584 years → u64::MAX.
    (t_s * 1e9).round() as u64
}

/// One tone field of every tone, as a JSON array.
struct ToneColumn<'a> {
    tones: &'a [Tone],
    field: fn(&Tone) -> Real,
}

impl Serialize for ToneColumn<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.tones.iter().map(self.field))
    }
}

#[derive(serde::Serialize)]
struct ServoMessage<'a> {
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
    tone_amplitudes_n: ToneColumn<'a>,
    tone_frequencies_hz: ToneColumn<'a>,
    electrode: i8,
    normal_load_n: Real,
    friction_n: Real,
    guide_friction_n: Real,
    vibrator_angle_rad: Real,
    vibrator_tip_velocity_m_s: Real,
}

/// Appends the `/resodrive/<axis>/servo` JSON of `f` to `buf`.
pub fn write_servo(
    buf: &mut Vec<u8>,
    cycle: u64,
    t_s: Real,
    f: &AxisFrame,
) -> serde_json::Result<()> {
    let tones = f.waveform.tones();
    let msg = ServoMessage {
        t_s,
        cycle,
        command_m: f.command_m,
        command_velocity_m_s: f.command_velocity_m_s,
        position_m: f.position_m,
        encoder_m: f.encoder_m,
        error_m: f.error_m,
        velocity_m_s: f.velocity_m_s,
        // The same figures in units a plot's axis steps through (a viewer's axis ticks do
        // not go below 1e-3, so a micrometre error in metres draws flat).
        command_um: f.command_m * 1e6,
        position_um: f.position_m * 1e6,
        encoder_um: f.encoder_m * 1e6,
        error_nm: f.error_m * 1e9,
        velocity_mm_s: f.velocity_m_s * 1e3,
        command_velocity_mm_s: f.command_velocity_m_s * 1e3,
        effort: f.effort,
        tone_amplitudes_n: ToneColumn {
            tones,
            field: |t| t.amplitude_n,
        },
        tone_frequencies_hz: ToneColumn {
            tones,
            field: |t| t.frequency_hz,
        },
        electrode: f.waveform.electrode.sign() as i8,
        normal_load_n: f.normal_load_n,
        friction_n: f.friction_n,
        guide_friction_n: f.guide_friction_n,
        vibrator_angle_rad: f.vibrator_angle_rad,
        vibrator_tip_velocity_m_s: f.vibrator_tip_velocity_m_s,
    };
    serde_json::to_writer(buf, &msg)
}

#[derive(serde::Serialize)]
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

/// Appends the `/resodrive/<axis>/substep` JSON of `f` to `buf`.
pub fn write_substep(buf: &mut Vec<u8>, f: &SubstepFrame) -> serde_json::Result<()> {
    let msg = SubstepMessage {
        t_s: f.t_s,
        position_m: f.position_m,
        velocity_m_s: f.velocity_m_s,
        acceleration_m_s2: f.acceleration_m_s2,
        drive_force_n: f.drive_force_n,
        normal_load_n: f.normal_load_n,
        friction_n: f.friction_n,
        guide_friction_n: f.guide_friction_n,
        vibrator_angle_rad: f.vibrator_angle_rad,
    };
    serde_json::to_writer(buf, &msg)
}

/// `foxglove.Time`.
#[derive(Clone, Copy, serde::Serialize)]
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

#[derive(serde::Serialize)]
struct Vector3 {
    x: Real,
    y: Real,
    z: Real,
}

#[derive(serde::Serialize)]
struct Quaternion {
    x: Real,
    y: Real,
    z: Real,
    w: Real,
}

#[derive(serde::Serialize)]
struct FrameTransform<'a> {
    timestamp: Stamp,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vector3,
    rotation: Quaternion,
}

/// Something that yields the `(parent, child, pose)` of each published frame, in order.
pub trait TransformSource {
    /// Number of transforms.
    fn len(&self) -> usize;
    /// Transform `i`: parent frame, child frame, pose.
    fn get(&self, i: usize) -> (&str, &str, Pose);
}

struct Transforms<'a, T: TransformSource> {
    stamp: Stamp,
    source: &'a T,
}

impl<T: TransformSource> Serialize for Transforms<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let n = self.source.len();
        let mut seq = s.serialize_seq(Some(n))?;
        for i in 0..n {
            let (parent_frame_id, child_frame_id, pose) = self.source.get(i);
            let [x, y, z] = pose.translation_m;
            let [qx, qy, qz, qw] = pose.rotation;
            seq.serialize_element(&FrameTransform {
                timestamp: self.stamp,
                parent_frame_id,
                child_frame_id,
                translation: Vector3 { x, y, z },
                rotation: Quaternion {
                    x: qx,
                    y: qy,
                    z: qz,
                    w: qw,
                },
            })?;
        }
        seq.end()
    }
}

#[derive(serde::Serialize)]
#[serde(bound = "")]
struct FrameTransforms<'a, T: TransformSource> {
    transforms: Transforms<'a, T>,
}

/// Appends a `foxglove.FrameTransforms` JSON message to `buf`.
pub fn write_frame_transforms<T: TransformSource>(
    buf: &mut Vec<u8>,
    stamp: Stamp,
    source: &T,
) -> serde_json::Result<()> {
    serde_json::to_writer(
        buf,
        &FrameTransforms {
            transforms: Transforms { stamp, source },
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_core::{Electrode, ModeDirection, Waveform};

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
            ..Default::default()
        };
        let mut buf = Vec::new();
        write_servo(&mut buf, 7, 3.5e-4, &frame).expect("serialises");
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
        let schema: serde_json::Value =
            serde_json::from_str(crate::schemas::SERVO_SCHEMA).expect("schema parses");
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
