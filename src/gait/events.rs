//! Gait events of the right foot from its markers (docs/model.md §6): heel
//! strike and toe-off where the heel's and the toe's forward speeds cross a
//! fraction of their peak, and the stance mask they imply.

use super::*;

/// Which foot event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    HeelStrike,
    ToeOff,
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EventKind::HeelStrike => "heel strike",
            EventKind::ToeOff => "toe-off",
        })
    }
}

/// One gait event at a sample index (0-based; the file's frame is index + 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaitEvent {
    pub kind: EventKind,
    pub index: usize,
}

/// Frames a speed must stay below (after heel strike) or have stayed below
/// (before toe-off) the threshold.
pub(super) const EVENT_HOLD_FRAMES: usize = 5;
/// The threshold as a fraction of the peak forward speed.
pub(super) const EVENT_SPEED_FRACTION: f64 = 0.10;

/// Gait events of the right foot, in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitEvents {
    pub events: Vec<GaitEvent>,
}

impl GaitEvents {
    /// Heel strike: the heel's forward speed falls below 10 % of its peak and
    /// stays there for 5 frames. Toe-off: the toe's forward speed rises above
    /// 10 % of its peak after 5 frames below. From raw (unfiltered) markers.
    pub fn detect(m: &Markers) -> Result<Self, GaitError> {
        let (Some(heel), Some(toe)) = (&m.heel, &m.toe) else {
            return Err(GaitError::TooShort {
                what: "heel and toe markers (needed for gait events)",
                samples: 0,
                needed: 1,
            });
        };
        if m.len() < 4 {
            return Err(GaitError::TooShort {
                what: "marker record",
                samples: m.len(),
                needed: 4,
            });
        }
        let below = |v: &[f64]| {
            let peak = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            v.iter()
                .map(|s| *s < EVENT_SPEED_FRACTION * peak)
                .collect::<Vec<bool>>()
        };
        let heel_low = below(&first_derivative(&heel.x, m.dt));
        let toe_low = below(&first_derivative(&toe.x, m.dt));
        let hold = EVENT_HOLD_FRAMES;
        let mut events = Vec::new();
        for i in 1..m.len() {
            if !heel_low[i - 1] && i + hold <= m.len() && heel_low[i..i + hold].iter().all(|&b| b) {
                events.push(GaitEvent {
                    kind: EventKind::HeelStrike,
                    index: i,
                });
            }
            if i >= hold && !toe_low[i] && toe_low[i - hold..i].iter().all(|&b| b) {
                events.push(GaitEvent {
                    kind: EventKind::ToeOff,
                    index: i,
                });
            }
        }
        events.sort_by_key(|e| e.index);
        Ok(GaitEvents { events })
    }

    /// Indices of the heel strikes.
    pub(crate) fn heel_strikes(&self) -> Vec<usize> {
        self.of(EventKind::HeelStrike)
    }

    /// Indices of the toe-offs.
    pub fn toe_offs(&self) -> Vec<usize> {
        self.of(EventKind::ToeOff)
    }

    fn of(&self, kind: EventKind) -> Vec<usize> {
        self.events
            .iter()
            .filter(|e| e.kind == kind)
            .map(|e| e.index)
            .collect()
    }

    /// The first stride: from a heel strike to the next, both included.
    pub fn first_stride(&self) -> Option<std::ops::RangeInclusive<usize>> {
        let hs = self.heel_strikes();
        (hs.len() >= 2).then(|| hs[0]..=hs[1])
    }

    /// 1.0 in stance (from heel strike up to, not including, toe-off) and 0.0
    /// in swing, for `n` samples. Before the first event the phase is the one
    /// that the first event ends.
    pub fn stance_mask(&self, n: usize) -> Vec<f64> {
        let mut stance = match self.events.first() {
            Some(e) => e.kind == EventKind::ToeOff,
            None => true,
        };
        let mut events = self.events.iter().peekable();
        (0..n)
            .map(|i| {
                while let Some(e) = events.next_if(|e| e.index <= i) {
                    stance = e.kind == EventKind::HeelStrike;
                }
                if stance { 1.0 } else { 0.0 }
            })
            .collect()
    }
}
