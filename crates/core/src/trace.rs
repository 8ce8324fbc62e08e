use crate::{Real, Waveform};

/// Most channels a motor declares: the length of [`AxisFrame::channels`] and
/// [`SubstepFrame::channels`].
pub const MAX_CHANNELS: usize = 4;

/// The values of a motor's channels, in the order of its [`Signals::channels`] (the slots past
/// its last channel hold 0). Fixed size, so frames stay `Copy` and a cycle allocates nothing.
pub type ChannelValues = [Real; MAX_CHANNELS];

/// A signal a motor family reports about its own internals (a vibrator's rocking angle, an
/// inertia drive's element velocity), declared once by the family and named so in records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Channel {
    /// Record key, ending in its unit (`vibrator_angle_rad`): letters, digits and `_`.
    pub name: &'static str,
    /// Unit as the records print it in brackets (`rad`, `m/s`).
    pub unit: &'static str,
    /// What the per-servo-cycle value is, for people, without the unit.
    pub description: &'static str,
    /// What the per-substep value is, without the unit, or `None` when the channel is only
    /// reported once per servo cycle (its [`SubstepFrame`] slot is then 0 and not recorded).
    pub substep: Option<&'static str>,
}

/// What a motor family reports besides the slider's motion: its channels and which of them,
/// if any, is its noise signal (a velocity [m/s], what the WAV record plays and the noise
/// level is computed from).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Signals {
    /// The channels, at most [`MAX_CHANNELS`], in the order of [`AxisFrame::channels`].
    pub channels: &'static [Channel],
    /// Index into `channels` of the noise signal, `None` for a motor that declares none.
    pub noise: Option<usize>,
}

impl Signals {
    /// No channels and no noise signal.
    pub const NONE: Signals = Signals {
        channels: &[],
        noise: None,
    };

    /// Checks the declaration as a plugin wrote it: at most [`MAX_CHANNELS`] channels (the
    /// frames have that many slots), names of letters, digits and `_` that differ (they are
    /// record keys and CSV columns), and a noise index that names a channel. `key` is the
    /// stage key the error is reported under (the motor's `type`).
    pub fn validate(&self, key: &str) -> Result<(), crate::ParamError> {
        let fail = |msg: String| Err(crate::ParamError::new(key, msg));
        if self.channels.len() > MAX_CHANNELS {
            return fail(format!(
                "the motor family declares {} channels; at most {MAX_CHANNELS} fit in a frame",
                self.channels.len()
            ));
        }
        for (i, c) in self.channels.iter().enumerate() {
            let valid = !c.name.is_empty()
                && c.name
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_');
            if !valid {
                return fail(format!(
                    "the motor family's channel {i} is named {:?}; a record key needs letters, digits and _",
                    c.name
                ));
            }
            if self.channels[..i].iter().any(|o| o.name == c.name) {
                return fail(format!(
                    "the motor family declares the channel {:?} twice",
                    c.name
                ));
            }
        }
        if let Some(noise) = self.noise
            && noise >= self.channels.len()
        {
            return fail(format!(
                "the motor family's noise signal is channel {noise}, but it declares {}",
                self.channels.len()
            ));
        }
        Ok(())
    }

    /// The channels reported per substep, with their slot in [`SubstepFrame::channels`].
    pub fn substep_channels(&self) -> impl Iterator<Item = (usize, &'static Channel)> + '_ {
        self.channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.substep.is_some())
    }
}

impl Default for &'static Signals {
    fn default() -> Self {
        &Signals::NONE
    }
}

/// What one axis did during one servo cycle, handed to a [`TraceSink`] at its end.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisFrame {
    /// Commanded position [m].
    pub command_m: Real,
    /// Commanded velocity [m/s].
    pub command_velocity_m_s: Real,
    /// True position at the end of the cycle [m].
    pub position_m: Real,
    /// Encoder reading sampled at the start of the cycle [m].
    pub encoder_m: Real,
    /// Following error, command − encoder at the cycle start [m].
    pub error_m: Real,
    /// True velocity at the end of the cycle [m/s].
    pub velocity_m_s: Real,
    /// Controller effort u ∈ [−1, 1] held during the cycle.
    pub effort: Real,
    /// The waveform the drive applied during the cycle (ZOH).
    pub waveform: Waveform,
    /// Mean normal load at the motor contact over the cycle [N].
    pub normal_load_n: Real,
    /// Mean drive (tip) friction force on the slider over the cycle [N].
    pub friction_n: Real,
    /// Mean guide friction force over the cycle [N].
    pub guide_friction_n: Real,
    /// What the motor's channels are (names, units, the noise signal).
    pub signals: &'static Signals,
    /// The motor's channel values for the cycle, in the order of `signals.channels`.
    pub channels: ChannelValues,
}

impl AxisFrame {
    /// The motor's noise signal for the cycle [m/s], 0 for a motor that declares none.
    #[inline]
    pub fn noise_m_s(&self) -> Real {
        self.signals.noise.map_or(0.0, |i| self.channels[i])
    }

    /// The value of the motor channel named `name`, if the motor declares one.
    pub fn channel(&self, name: &str) -> Option<Real> {
        let i = self.signals.channels.iter().position(|c| c.name == name)?;
        Some(self.channels[i])
    }
}

/// One substep of one axis, for detailed traces and force-waveform figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubstepFrame {
    /// Absolute time at the end of the substep [s].
    pub t_s: Real,
    /// Slider position [m].
    pub position_m: Real,
    /// Slider velocity [m/s].
    pub velocity_m_s: Real,
    /// Slider acceleration over the substep [m/s²].
    pub acceleration_m_s2: Real,
    /// Tangential motor force on the slider F_acx (lumped) or contact force (tip contact) [N].
    pub drive_force_n: Real,
    /// Normal load at the contact N(t) [N].
    pub normal_load_n: Real,
    /// Tip friction force [N].
    pub friction_n: Real,
    /// Guide friction force [N].
    pub guide_friction_n: Real,
    /// The motor's channel values at the substep, in the order of its
    /// [`Signals::channels`] (0 for channels it reports per servo cycle only).
    pub channels: ChannelValues,
}

/// Receives what the servo loop produces. `()` is the no-op sink: pass `&mut ()` for
/// "no recording" and it compiles away.
pub trait TraceSink {
    /// One servo cycle `cycle` ended at absolute time `t_s`; `axes` holds one frame per axis,
    /// in stage order.
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]);

    /// Whether this sink wants substep frames (default: no, so none are built).
    fn wants_substeps(&self) -> bool {
        false
    }

    /// One substep of axis `axis` (only called when [`TraceSink::wants_substeps`] is true).
    fn substep(&mut self, _axis: usize, _frame: &SubstepFrame) {}
}

impl TraceSink for () {
    #[inline]
    fn servo(&mut self, _cycle: u64, _t_s: Real, _axes: &[AxisFrame]) {}
}

impl<S: TraceSink + ?Sized> TraceSink for &mut S {
    #[inline]
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        (**self).servo(cycle, t_s, axes)
    }
    #[inline]
    fn wants_substeps(&self) -> bool {
        (**self).wants_substeps()
    }
    #[inline]
    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        (**self).substep(axis, frame)
    }
}

/// `None` records nothing; `Some(sink)` forwards to the sink. Lets a caller switch a recorder
/// on or off at run time without boxing (e.g. `(Option<McapSink>, Option<CsvSink>)`).
impl<S: TraceSink> TraceSink for Option<S> {
    #[inline]
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        if let Some(sink) = self {
            sink.servo(cycle, t_s, axes)
        }
    }
    #[inline]
    fn wants_substeps(&self) -> bool {
        self.as_ref().is_some_and(TraceSink::wants_substeps)
    }
    #[inline]
    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        if let Some(sink) = self {
            sink.substep(axis, frame)
        }
    }
}

/// Fan-out: a tuple of sinks is a sink that hands every frame to each member in order.
/// Substep frames go only to the members that want them.
macro_rules! tuple_sink {
    ($($name:ident . $idx:tt),+) => {
        impl<$($name: TraceSink),+> TraceSink for ($($name,)+) {
            #[inline]
            fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
                $(self.$idx.servo(cycle, t_s, axes);)+
            }
            #[inline]
            fn wants_substeps(&self) -> bool {
                false $(|| self.$idx.wants_substeps())+
            }
            #[inline]
            fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
                $(if self.$idx.wants_substeps() {
                    self.$idx.substep(axis, frame);
                })+
            }
        }
    };
}

tuple_sink!(A.0, B.1);
tuple_sink!(A.0, B.1, C.2);
tuple_sink!(A.0, B.1, C.2, D.3);

#[cfg(test)]
mod tests {
    use super::*;

    const fn channel(name: &'static str) -> Channel {
        Channel {
            name,
            unit: "m",
            description: "a test channel",
            substep: None,
        }
    }

    static FIVE: [Channel; 5] = [
        channel("a_m"),
        channel("b_m"),
        channel("c_m"),
        channel("d_m"),
        channel("e_m"),
    ];
    static TWICE: [Channel; 2] = [channel("a_m"), channel("a_m")];
    static SPACED: [Channel; 1] = [channel("a m")];

    fn message(signals: Signals) -> Option<String> {
        signals.validate("type").err().map(|e| format!("{e:?}"))
    }

    #[test]
    fn a_declaration_that_would_not_fit_a_frame_is_refused() {
        let four = Signals {
            channels: &FIVE[..4],
            noise: Some(3),
        };
        assert_eq!(message(four), None);
        let five = message(Signals {
            channels: &FIVE,
            noise: None,
        });
        assert!(five.is_some_and(|m| m.contains("5 channels") && m.contains("at most 4")));
        let twice = message(Signals {
            channels: &TWICE,
            noise: None,
        });
        assert!(twice.is_some_and(|m| m.contains("twice")));
        let spaced = message(Signals {
            channels: &SPACED,
            noise: None,
        });
        assert!(spaced.is_some_and(|m| m.contains("letters, digits")));
        let noise = message(Signals {
            channels: &FIVE[..2],
            noise: Some(2),
        });
        assert!(noise.is_some_and(|m| m.contains("noise signal is channel 2")));
    }
}
