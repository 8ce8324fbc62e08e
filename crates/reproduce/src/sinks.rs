//! The trace sink of a reproduction run: per-cycle friction and rocking (for eq. 15) and
//! the substeps of a window of servo cycles (force waveforms).

use resodrive_core::{AxisFrame, Real, SubstepFrame, TraceSink};

/// Collects, for one axis, the servo-cycle mean tip friction and the rocking angle, and the
/// substep frames of the cycles in `window` = `[first, last)`.
///
/// The engine asks [`TraceSink::wants_substeps`] at the start of every cycle, before it
/// calls [`TraceSink::servo`] for that cycle at its end; so the sink knows the coming
/// cycle's index (one past the last one reported) and wants substeps only inside the window.
/// Capacity is reserved up front: nothing allocates inside the servo loop.
pub(super) struct ReproSink {
    axis: usize,
    next_cycle: u64,
    window: Option<(u64, u64)>,
    pub friction_n: Vec<Real>,
    pub vibrator_angle_rad: Vec<Real>,
    pub substeps: Vec<SubstepFrame>,
}

impl ReproSink {
    pub fn new(
        axis: usize,
        cycles: usize,
        window: Option<(u64, u64)>,
        substeps_per_cycle: usize,
    ) -> Self {
        let substep_capacity = window.map_or(0, |(a, b)| {
            (b.saturating_sub(a)) as usize * substeps_per_cycle
        });
        Self {
            axis,
            next_cycle: 0,
            window,
            friction_n: Vec::with_capacity(cycles),
            vibrator_angle_rad: Vec::with_capacity(cycles),
            substeps: Vec::with_capacity(substep_capacity),
        }
    }
}

impl TraceSink for ReproSink {
    fn servo(&mut self, cycle: u64, _t_s: Real, axes: &[AxisFrame]) {
        self.next_cycle = cycle + 1;
        if let Some(f) = axes.get(self.axis) {
            self.friction_n.push(f.friction_n);
            self.vibrator_angle_rad
                .push(f.channel("vibrator_angle_rad").unwrap_or(0.0));
        }
    }

    fn wants_substeps(&self) -> bool {
        self.window
            .is_some_and(|(a, b)| self.next_cycle >= a && self.next_cycle < b)
    }

    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        if axis == self.axis {
            self.substeps.push(*frame);
        }
    }
}
