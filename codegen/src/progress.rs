//! The stages of generating one model, reported to an optional callback as each one starts
//! ([`crate::derivation::Derivation::with_progress`], [`crate::emit::module::module_with_progress`]),
//! so a front end can show progress (the CLI draws a bar on a terminal).

/// A stage of code generation, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The chain in body frames, symbolic `M(q)` and `τ(q, q̇, q̈)`.
    Mechanics,
    /// Regressor columns and the minimal coefficients (numerical rank).
    Coefficients,
    /// `M`, `C`, `c`, `g`, `τ`, `Y_M`, `Y` in the minimal coefficients.
    Dynamics,
    /// Kinematics of the named frames.
    Kinematics,
    /// Derivatives, `M⁻¹` and the forward dynamics.
    Derivatives,
    /// Straight-line code for every function.
    Emission,
    /// Formatting the module's source.
    Formatting,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 7] = [
        Stage::Mechanics,
        Stage::Coefficients,
        Stage::Dynamics,
        Stage::Kinematics,
        Stage::Derivatives,
        Stage::Emission,
        Stage::Formatting,
    ];

    /// Position in [`Stage::ALL`].
    pub fn position(self) -> usize {
        self as usize
    }

    /// A short description for people ("minimal coefficients").
    pub fn label(self) -> &'static str {
        match self {
            Stage::Mechanics => "mechanics",
            Stage::Coefficients => "minimal coefficients",
            Stage::Dynamics => "dynamics in the coefficients",
            Stage::Kinematics => "frame kinematics",
            Stage::Derivatives => "derivatives and forward dynamics",
            Stage::Emission => "straight-line code",
            Stage::Formatting => "formatting",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Stage;

    #[test]
    fn positions_follow_the_order_of_all() {
        for (k, s) in Stage::ALL.iter().enumerate() {
            assert_eq!(s.position(), k, "{s:?}");
            assert!(!s.label().is_empty());
        }
    }

    #[test]
    fn generation_reports_every_stage_once_in_order() {
        let text = include_str!("../../models/planar_4r.toml");
        let robot = crate::model::parse_str(text, "models/planar_4r.toml", "planar_4r")
            .expect("the seed model parses");
        let mut seen = Vec::new();
        let d = crate::derivation::Derivation::with_progress(&robot, &mut |s| seen.push(s))
            .expect("derives");
        let with = crate::emit::module::module_with_progress(&d, &Default::default(), &mut |s| {
            seen.push(s)
        })
        .expect("emits");
        assert_eq!(seen, Stage::ALL);
        // the callback changes nothing
        let plain = crate::emit::module::module(&d, &Default::default()).expect("emits");
        assert_eq!(with, plain);
    }
}
