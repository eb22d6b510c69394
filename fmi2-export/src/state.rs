//! The FMI 2.0 Co-Simulation call-sequence state machine (FMI 2.0.4, section 4.2.4).
//!
//! Every exported function names the set of states it may be called in ([`Mask`]); a call in
//! any other state returns `fmi2Error` with a logged message and changes nothing.

use serde::{Deserialize, Serialize};

/// The states of a Co-Simulation slave. `StepInProgress` never occurs: `fmi2DoStep` is
/// synchronous (never returns `fmi2Pending`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmuState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl FmuState {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }
    pub fn name(self) -> &'static str {
        match self {
            FmuState::Instantiated => "Instantiated",
            FmuState::InitializationMode => "InitializationMode",
            FmuState::StepComplete => "StepComplete",
            FmuState::StepFailed => "StepFailed",
            FmuState::StepCanceled => "StepCanceled",
            FmuState::Terminated => "Terminated",
            FmuState::Error => "Error",
            FmuState::Fatal => "Fatal",
        }
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask(u16);

impl Mask {
    pub const fn of(states: &[FmuState]) -> Mask {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        Mask(bits)
    }
    pub const fn contains(self, s: FmuState) -> bool {
        self.0 & s.bit() != 0
    }
}

use FmuState::*;

/// The allowed-state mask of every function, one line each (the table of the specification).
pub mod allowed {
    use super::*;
    pub const SET_DEBUG_LOGGING: Mask =
        Mask::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const FREE_INSTANCE: Mask = SET_DEBUG_LOGGING;
    pub const SETUP_EXPERIMENT: Mask = Mask::of(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: Mask = Mask::of(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: Mask = Mask::of(&[InitializationMode]);
    pub const TERMINATE: Mask = Mask::of(&[StepComplete, StepFailed]);
    pub const RESET: Mask = SET_DEBUG_LOGGING;
    pub const GET_VARIABLE: Mask =
        Mask::of(&[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const SET_VARIABLE: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
    pub const FMU_STATE: Mask = SET_DEBUG_LOGGING;
    pub const GET_DIRECTIONAL_DERIVATIVE: Mask = GET_VARIABLE;
    pub const SET_REAL_INPUT_DERIVATIVES: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_REAL_OUTPUT_DERIVATIVES: Mask = Mask::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const DO_STEP: Mask = Mask::of(&[StepComplete]);
    /// `fmi2CancelStep` is only allowed in StepInProgress, which never occurs.
    pub const CANCEL_STEP: Mask = Mask::of(&[]);
    pub const GET_STATUS: Mask = Mask::of(&[StepComplete, StepFailed, Terminated]);
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn masks_match_the_specification_table() {
        assert!(allowed::DO_STEP.contains(StepComplete));
        assert!(!allowed::DO_STEP.contains(InitializationMode));
        assert!(!allowed::DO_STEP.contains(Terminated));
        assert!(allowed::SET_VARIABLE.contains(Instantiated));
        assert!(!allowed::SET_VARIABLE.contains(Terminated));
        assert!(!allowed::GET_VARIABLE.contains(Instantiated));
        assert!(allowed::GET_VARIABLE.contains(Error));
        assert!(!allowed::FREE_INSTANCE.contains(Fatal));
        assert!(!allowed::TERMINATE.contains(Instantiated));
        for s in [Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error, Fatal] {
            assert!(!allowed::CANCEL_STEP.contains(s));
        }
    }
}
