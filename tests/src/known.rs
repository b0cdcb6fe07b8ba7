//! Known disagreements between the generated code and the independent checks, found by this
//! test suite and reported to the code generator's maintainers. A listed check must still fail
//! (strict expected failure): when the generator is fixed, the check passes, the test fails with
//! a request to remove the entry, and the check is back to a plain assertion.

use std::panic::{AssertUnwindSafe, catch_unwind};

/// `(model, check, what is wrong)`.
/// Earlier discrepancies this suite found (the rotor position of motorised prismatic DH joints,
/// and UR5's non-minimal coefficient set) were fixed in the generator.
pub const KNOWN_DISCREPANCIES: &[(&str, &str, &str)] = &[(
    "iiwa",
    "base_parameters",
    "the iiwa's last link has ixx = iyy with its centre of mass on the axis, so the grouped \
     parameter XX7 - YY7 is exactly zero in the numeric model and the generator drops it (28 \
     full / 25 inertial coefficients), while the standard regressor counts that direction \
     (rank 29 / 26): the set is minimal for this model's values, not for identifying a real \
     iiwa whose XX7 and YY7 differ",
)];

/// The reason `check` is known to fail for `model`, if it is.
pub fn known_discrepancy(model: &str, check: &str) -> Option<&'static str> {
    KNOWN_DISCREPANCIES
        .iter()
        .find(|(m, c, _)| *m == model && *c == check)
        .map(|(_, _, why)| *why)
}

/// Runs `f`; for a listed `(model, check)` requires it to fail (and reports the reason).
pub fn run_check(model: &str, check: &str, f: impl FnOnce()) {
    match known_discrepancy(model, check) {
        None => f(),
        Some(why) => match catch_unwind(AssertUnwindSafe(f)) {
            Ok(()) => panic!(
                "{model}/{check} passes now but is listed in KNOWN_DISCREPANCIES ({why}): remove the entry"
            ),
            Err(_) => eprintln!("{model}/{check}: known discrepancy reproduced: {why}"),
        },
    }
}
