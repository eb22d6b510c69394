//! The FMI 3.0 spelling of the runtime's messages.
//!
//! The version-independent runtime (`fmi2-export`: guard, argument checks, values, FMU states,
//! step, Model Exchange, directional derivatives) writes every message once, naming functions,
//! arguments, states and types as FMI 2.0 does. An FMI 3.0 instance's logger passes each
//! message through [`translate`], which replaces those names, whole words only, by their FMI
//! 3.0 counterparts from [`TABLE`] (e.g. `fmi2GetReal` -> `fmi3GetFloat64`, `StepComplete` ->
//! `StepMode`, `vKnown_ref` -> `knowns`). The tests check that no FMI 2.0 name is left in any
//! message an FMI 3.0 instance logs.

/// FMI 2.0 word -> FMI 3.0 word.
pub const TABLE: &[(&str, &str)] = &[
    ("fmi2Instantiate", "fmi3Instantiate"),
    ("fmi2FreeInstance", "fmi3FreeInstance"),
    ("fmi2SetDebugLogging", "fmi3SetDebugLogging"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    ("fmi2Terminate", "fmi3Terminate"),
    ("fmi2Reset", "fmi3Reset"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("fmi2GetBoolean", "fmi3GetBoolean"),
    ("fmi2SetBoolean", "fmi3SetBoolean"),
    ("fmi2GetString", "fmi3GetString"),
    ("fmi2SetString", "fmi3SetString"),
    ("fmi2GetFMUstate", "fmi3GetFMUState"),
    ("fmi2SetFMUstate", "fmi3SetFMUState"),
    ("fmi2FreeFMUstate", "fmi3FreeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative"),
    ("fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives"),
    ("fmi2DoStep", "fmi3DoStep"),
    ("fmi2EnterEventMode", "fmi3EnterEventMode"),
    ("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"),
    ("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode"),
    ("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep"),
    ("fmi2SetTime", "fmi3SetTime"),
    ("fmi2SetContinuousStates", "fmi3SetContinuousStates"),
    ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"),
    ("fmi2GetEventIndicators", "fmi3GetEventIndicators"),
    ("fmi2GetContinuousStates", "fmi3GetContinuousStates"),
    ("fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates"),
    ("fmi2OK", "fmi3OK"),
    ("fmi2Warning", "fmi3Warning"),
    ("fmi2Discard", "fmi3Discard"),
    ("fmi2Error", "fmi3Error"),
    ("fmi2Fatal", "fmi3Fatal"),
    ("fmi2CoSimulation", "fmi3InstantiateCoSimulation"),
    ("fmi2ModelExchange", "fmi3InstantiateModelExchange"),
    ("fmi2eventInfo", "discreteStatesNeedUpdate"),
    ("StepComplete", "StepMode"),
    ("vUnknown_ref", "unknowns"),
    ("vKnown_ref", "knowns"),
    ("dvKnown", "seed"),
    ("dvUnknown", "sensitivity"),
    ("fmuGUID", "instantiationToken"),
    ("GUID", "instantiationToken"),
    ("nx", "nContinuousStates"),
    ("ni", "nEventIndicators"),
    ("Real", "Float64"),
    ("Integer", "Int32"),
    ("providesDirectionalDerivative", "providesDirectionalDerivatives"),
    ("canInterpolateInputs", "recommendedIntermediateInputSmoothness"),
];

fn word(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// `message` with every FMI 2.0 word of [`TABLE`] replaced, and "FMI 2.0" -> "FMI 3.0".
pub fn translate(message: &str) -> String {
    let message = message.replace("FMI 2.0", "FMI 3.0");
    let mut out = String::with_capacity(message.len() + 16);
    let mut rest = message.as_str();
    while let Some(start) = rest.find(word) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let end = tail.find(|c: char| !word(c)).unwrap_or(tail.len());
        let w = &tail[..end];
        out.push_str(TABLE.iter().find(|(from, _)| *from == w).map_or(w, |(_, to)| to));
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn whole_words_only() {
        assert_eq!(
            translate("fmi2GetReal: value reference 9 is `x`, a Real variable, not Integer (see the FMI 2.0 Co-Simulation state machine)"),
            "fmi3GetFloat64: value reference 9 is `x`, a Float64 variable, not Int32 (see the FMI 3.0 Co-Simulation state machine)"
        );
        assert_eq!(translate("fmi2DoStep: not allowed in state StepCompleted"), "fmi3DoStep: not allowed in state StepCompleted");
        assert_eq!(translate("vKnown_ref[1] = 99; nx = 3; x[0] = nan"), "knowns[1] = 99; nContinuousStates = 3; x[0] = nan");
        assert_eq!(translate(""), "");
        assert_eq!(translate("äö fmi2Reset ü"), "äö fmi3Reset ü");
    }
}
