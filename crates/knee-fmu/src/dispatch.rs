//! The knee's get/set dispatch, derived at compile time from its variable
//! table ([`super::variables`]): per value reference where a real lives
//! (fmi2GetReal), per phase the accepted ranges and slots (fmi2SetReal), and
//! the block of all inputs (the master's usual call). Columns rather than
//! records, so that a call is checked in vector registers without a branch
//! per value; the generic checks of the layer are the cold path.

use super::variables::{Kind, ROWS, Storage, VARIABLE_COUNT, Variable};
use knee_model::Inputs;

/// What fmi2GetReal needs of a variable, packed for the step path: derived
/// at compile time from [`VARIABLES`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RealAccess {
    /// Where the value lives ([`RealAccess::NOT_REAL`] for choice parameters).
    pub target: u8,
    /// Index into that storage.
    pub index: u8,
}

impl RealAccess {
    pub(super) const NOT_REAL: u8 = 0;
    pub(super) const INPUT: u8 = 1;
    pub(super) const PARAMETER: u8 = 2;
    pub(super) const OUTPUT: u8 = 3;
}

const fn real_access(table: &[Variable; VARIABLE_COUNT]) -> [RealAccess; VARIABLE_COUNT + 1] {
    let mut out = [RealAccess {
        target: RealAccess::NOT_REAL,
        index: 0,
    }; VARIABLE_COUNT + 1];
    let mut i = 0;
    while i < table.len() {
        if let Kind::Real(_) = &table[i].kind {
            let (target, index) = match table[i].storage {
                Storage::Input(k) => (RealAccess::INPUT, k),
                Storage::Parameter(k) => (RealAccess::PARAMETER, k),
                Storage::Output(k) => (RealAccess::OUTPUT, k),
                Storage::Choice(k) | Storage::String(k) => (RealAccess::NOT_REAL, k),
                Storage::State(_) => panic!("the knee has no continuous states"),
            };
            out[i] = RealAccess {
                target,
                index: index as u8,
            };
        }
        i += 1;
    }
    out
}

/// [`RealAccess`] per value reference, and past the table one row
/// ([`RealSetters::row`]) that is not real.
pub(super) static REAL_ACCESS: [RealAccess; VARIABLE_COUNT + 1] = real_access(&ROWS);

/// What fmi2SetReal needs of the variables in one phase of the instance,
/// per value reference, derived at compile time from [`VARIABLES`]; columns
/// rather than records, so that a run of values is checked in vector
/// registers. One row more than there are variables: a value reference past
/// the table reads that row ([`RealSetters::row`]), which no value passes,
/// so that a call is checked without a branch per value.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RealSetters {
    /// Accepted range: the table's bounds, or ±`f64::MAX` where it has none,
    /// so that `min <= v && v <= max` also rejects NaN and ±∞. NaN for a
    /// variable that cannot be set in this phase: no value passes.
    pub min: [f64; VARIABLE_COUNT + 1],
    pub max: [f64; VARIABLE_COUNT + 1],
    /// Slot in the inputs followed by the real parameters
    /// (`Inputs::COUNT + PARAMETER_NAMES.len()` of them); 0 where no value passes.
    pub slot: [u8; VARIABLE_COUNT + 1],
}

impl RealSetters {
    /// The row of value reference `vr`: its own, or past the table the
    /// last, which accepts nothing.
    #[inline]
    pub(super) fn row(vr: u32) -> usize {
        (vr as usize).min(VARIABLE_COUNT)
    }

    /// Whether fmi2SetReal accepts `value` for value reference `vr`: two
    /// compares, false for NaN and for a variable not settable now.
    #[inline]
    pub(super) fn accepts(&self, vr: u32, value: f64) -> bool {
        let row = Self::row(vr);
        (self.min[row] <= value) & (value <= self.max[row])
    }
}

/// The two phases of fmi2SetReal: parameters are settable until
/// fmi2ExitInitializationMode, inputs always.
pub(super) const BEFORE_INITIALIZED: usize = 0;
pub(super) const INITIALIZED: usize = 1;

const fn real_setters(
    table: &[Variable; VARIABLE_COUNT],
    parameters_settable: bool,
) -> RealSetters {
    let mut out = RealSetters {
        min: [f64::NAN; VARIABLE_COUNT + 1],
        max: [f64::NAN; VARIABLE_COUNT + 1],
        slot: [0; VARIABLE_COUNT + 1],
    };
    let mut i = 0;
    while i < table.len() {
        if let Kind::Real(r) = &table[i].kind {
            let slot = match table[i].storage {
                Storage::Input(k) => Some(k),
                Storage::Parameter(k) if parameters_settable => Some(Inputs::COUNT + k),
                _ => None,
            };
            if let Some(slot) = slot {
                out.min[i] = match r.min {
                    Some(m) => m,
                    None => f64::MIN,
                };
                out.max[i] = match r.max {
                    Some(m) => m,
                    None => f64::MAX,
                };
                out.slot[i] = slot as u8;
            }
        }
        i += 1;
    }
    out
}

/// [`RealSetters`] per phase ([`BEFORE_INITIALIZED`], [`INITIALIZED`]).
pub(super) static REAL_SETTERS: [RealSetters; 2] =
    [real_setters(&ROWS, true), real_setters(&ROWS, false)];

/// The inputs' value references and accepted ranges in [`Inputs::NAMES`]
/// order, for the usual fmi2SetReal call that sets all inputs at once.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct InputBlock {
    pub value_references: [u32; Inputs::COUNT],
    /// As in [`RealSetters`]: ±`f64::MAX` where the table has no bound.
    pub min: [f64; Inputs::COUNT],
    pub max: [f64; Inputs::COUNT],
}

const fn input_block(table: &[Variable; VARIABLE_COUNT]) -> InputBlock {
    let setters = real_setters(table, false);
    let mut out = InputBlock {
        value_references: [u32::MAX; Inputs::COUNT],
        min: [f64::NAN; Inputs::COUNT],
        max: [f64::NAN; Inputs::COUNT],
    };
    let mut vr = 0;
    while vr < table.len() {
        if let Storage::Input(i) = table[vr].storage {
            out.value_references[i] = vr as u32;
            out.min[i] = setters.min[vr];
            out.max[i] = setters.max[vr];
        }
        vr += 1;
    }
    out
}

impl InputBlock {
    /// Whether every input value lies in its range (false for NaN and ±∞):
    /// fixed-size compares without branches, for the step path.
    #[inline(always)]
    pub(super) fn accepts(&self, values: &[f64; Inputs::COUNT]) -> bool {
        (self.min.iter().zip(&self.max).zip(values)).fold(true, |ok, ((min, max), value)| {
            ok & (min <= value) & (value <= max)
        })
    }
}

/// [`InputBlock`] of this FMU.
pub(super) static INPUT_BLOCK: InputBlock = input_block(&ROWS);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{VARIABLES, input_value_reference};

    /// The compile-time tables of fmi2SetReal say what the variable table says.
    #[test]
    fn set_real_tables_follow_the_variable_table() {
        for (phase, parameters_settable) in [(BEFORE_INITIALIZED, true), (INITIALIZED, false)] {
            let setters = &REAL_SETTERS[phase];
            for (vr, v) in VARIABLES.iter().enumerate() {
                let settable = match v.storage {
                    Storage::Input(_) => true,
                    Storage::Parameter(_) => parameters_settable,
                    _ => false,
                };
                if !settable {
                    assert!(
                        setters.min[vr].is_nan() && setters.max[vr].is_nan(),
                        "{}",
                        v.name
                    );
                    continue;
                }
                let r = v.real().unwrap();
                assert_eq!(setters.min[vr], r.min.unwrap_or(f64::MIN), "{}", v.name);
                assert_eq!(setters.max[vr], r.max.unwrap_or(f64::MAX), "{}", v.name);
                let slot = match v.storage {
                    Storage::Input(i) => i,
                    Storage::Parameter(i) => Inputs::COUNT + i,
                    _ => unreachable!(),
                };
                assert_eq!(setters.slot[vr] as usize, slot, "{}", v.name);
            }
            // Past the table: nothing is accepted.
            assert!(setters.min[VARIABLE_COUNT].is_nan() && setters.max[VARIABLE_COUNT].is_nan());
            for vr in [VARIABLE_COUNT as u32, u32::MAX] {
                assert!(!setters.accepts(vr, 0.0));
            }
        }
        for (i, name) in Inputs::NAMES.iter().enumerate() {
            let vr = input_value_reference(i);
            assert_eq!(INPUT_BLOCK.value_references[i], vr, "{name}");
            assert_eq!(
                INPUT_BLOCK.min[i],
                REAL_SETTERS[INITIALIZED].min[vr as usize]
            );
            assert_eq!(
                INPUT_BLOCK.max[i],
                REAL_SETTERS[INITIALIZED].max[vr as usize]
            );
        }
    }
}
