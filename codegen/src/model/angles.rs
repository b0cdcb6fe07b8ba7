//! Near-special angles: numeric angles of a model (URDF roll-pitch-yaw, DH twists and offsets,
//! frame orientations) that lie close to, but not at, a multiple of π/4, such as the 1.5708 that
//! many URDFs write for π/2. Left as written they are honoured exactly (cos 1.5708 = −3.7e-6, not
//! 0), which is correct but costs: nothing folds away in the generated code and the numerical
//! rank of the regressor sees near-dependencies. They are always reported; the model-file key
//! `[model] snap_angles = true` (written by `robodyn import --snap-angles`) replaces each by the
//! exact multiple of π/4, never silently: every snapped angle is reported too.

use super::robot::{Geometry, Robot};
use super::scalar::Scalar;
use crate::expr::Number;

/// Angles farther than this from a multiple of π/4 are taken as meant (radians).
pub const NEAR: f64 = 1e-3;
/// Angles closer than this are exact already (the expression engine folds them; radians).
pub const EXACT: f64 = 1e-10;

/// One numeric angle of a model close to a multiple of π/4.
#[derive(Debug, Clone, PartialEq)]
pub struct NearAngle {
    /// Where it is: `joint `j2` origin rpy[0]`, `frame `tool` rpy[2]`, `joint `j3` alpha`.
    pub place: String,
    /// The value as written.
    pub value: f64,
    /// The multiple `k` of π/4 it is close to.
    pub quarter_turns_of_pi: i64,
}

impl NearAngle {
    /// `pi/2`, `-3*pi/4`, `0`, ... for the exact angle.
    pub fn exact_text(&self) -> String {
        let k = self.quarter_turns_of_pi;
        let (num, den) = reduce(k, 4);
        match (num, den) {
            (0, _) => "0".to_string(),
            (n, 1) => format!("{}pi", coefficient(n)),
            (n, d) => format!("{}pi/{d}", coefficient(n)),
        }
    }
    /// The exact angle in radians.
    pub fn exact(&self) -> f64 {
        self.quarter_turns_of_pi as f64 * std::f64::consts::FRAC_PI_4
    }
    /// A sentence for a warning.
    pub fn describe(&self) -> String {
        format!(
            "{} = {} is {:.1e} from {}",
            self.place,
            self.value,
            (self.value - self.exact()).abs(),
            self.exact_text()
        )
    }
}

fn coefficient(n: i64) -> String {
    match n {
        1 => String::new(),
        -1 => "-".to_string(),
        n => format!("{n}*"),
    }
}

fn reduce(n: i64, d: i64) -> (i64, i64) {
    let g = gcd(n.abs(), d);
    if g == 0 { (0, 1) } else { (n / g, d / g) }
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The multiple of π/4 that a numeric angle is close to (within [`NEAR`], farther than
/// [`EXACT`]), if any.
fn near(s: &Scalar) -> Option<(f64, i64)> {
    let Scalar::Num(n) = s else { return None };
    let x = n.to_f64();
    let q = std::f64::consts::FRAC_PI_4;
    let k = (x / q).round();
    let d = (x - k * q).abs();
    (d > EXACT && d <= NEAR && k.abs() < 1e6).then_some((x, k as i64))
}

/// Every angle scalar of `robot` with a name for it, mutably.
fn angles(robot: &mut Robot) -> Vec<(String, &mut Scalar)> {
    let mut out = Vec::new();
    for j in &mut robot.joints {
        let name = &j.name;
        match &mut j.geometry {
            Geometry::Dh { alpha, theta, .. } | Geometry::Mdh { alpha, theta, .. } => {
                out.push((format!("joint `{name}` alpha"), alpha));
                out.push((format!("joint `{name}` theta"), theta));
            }
            Geometry::Origin { rpy, .. } => {
                for (k, r) in rpy.iter_mut().enumerate() {
                    out.push((format!("joint `{name}` origin rpy[{k}]"), r));
                }
            }
        }
    }
    for f in &mut robot.frames {
        for (k, r) in f.rpy.iter_mut().enumerate() {
            out.push((format!("frame `{}` rpy[{k}]", f.name), r));
        }
    }
    out
}

/// The near-special angles of `robot`, in model order.
pub fn near_special(robot: &Robot) -> Vec<NearAngle> {
    let mut copy = robot.clone();
    angles(&mut copy)
        .into_iter()
        .filter_map(|(place, s)| {
            near(s).map(|(value, k)| NearAngle {
                place,
                value,
                quarter_turns_of_pi: k,
            })
        })
        .collect()
}

/// Replaces every near-special angle of `robot` by its exact multiple of π/4; returns what it
/// replaced.
pub fn snap(robot: &mut Robot) -> Vec<NearAngle> {
    let mut out = Vec::new();
    for (place, s) in angles(robot) {
        if let Some((value, k)) = near(s) {
            let (num, den) = reduce(k, 4);
            *s = Scalar::Mul(
                Box::new(Scalar::Num(Number::ratio(num as i128, den as i128))),
                Box::new(Scalar::Pi),
            );
            out.push(NearAngle {
                place,
                value,
                quarter_turns_of_pi: k,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::parse_str;

    const MODEL: &str = r#"
[model]
name = "two"
[[joints]]
name = "a"
type = "revolute"
axis = [0.0, 0.0, 1.0]
origin = { xyz = [0.0, 0.0, 0.1], rpy = [-1.5708, 0.7854, 0.3] }
link = { mass = 1.0, com = [0.1, 0.0, 0.0], inertia = { ixx = 0.01, iyy = 0.01, izz = 0.01 } }
[[joints]]
name = "b"
type = "revolute"
axis = [0.0, 0.0, 1.0]
origin = { xyz = [0.3, 0.0, 0.0], rpy = [3.14159, 0.0, 1.5707963267948966] }
link = { mass = 1.0, com = [0.1, 0.0, 0.0], inertia = { ixx = 0.01, iyy = 0.01, izz = 0.01 } }
"#;

    /// 1.5708, 0.7854 and 3.14159 are reported with the multiple of π/4 they are near; 0.3
    /// (meant), 0 and the already exact π/2 are not.
    #[test]
    fn finds_rounded_multiples_of_quarter_pi() {
        let robot = parse_str(MODEL, "two.toml", "two").expect("parses");
        let found = near_special(&robot);
        let got: Vec<(&str, i64, String)> = found
            .iter()
            .map(|n| (n.place.as_str(), n.quarter_turns_of_pi, n.exact_text()))
            .collect();
        assert_eq!(
            got,
            vec![
                ("joint `a` origin rpy[0]", -2, "-pi/2".to_string()),
                ("joint `a` origin rpy[1]", 1, "pi/4".to_string()),
                ("joint `b` origin rpy[0]", 4, "pi".to_string()),
            ]
        );
        assert!(found[0].describe().contains("-1.5708"));
    }

    /// Snapping writes the exact angles (π/2 then folds to an exact zero cosine) and reports
    /// each; afterwards nothing is near-special.
    #[test]
    fn snapping_makes_the_angles_exact() {
        let mut robot = parse_str(MODEL, "two.toml", "two").expect("parses");
        let snapped = snap(&mut robot);
        assert_eq!(snapped.len(), 3);
        assert!(near_special(&robot).is_empty());
        let crate::model::Geometry::Origin { rpy, .. } = &robot.joints[0].geometry else {
            panic!("origin geometry")
        };
        let mut a = crate::expr::Arena::new();
        let c = crate::model::scalar::lower(&Scalar::Cos(Box::new(rpy[0].clone())), &mut a);
        assert!(a.is_zero(c), "cos(-pi/2) folds to an exact zero");
        let v = rpy[1].eval(&|_| f64::NAN);
        assert_eq!(v, std::f64::consts::FRAC_PI_4);
    }
}
