//! Physical quantities written with units, as input files and command lines give them:
//! `"7.5 N/mm"`, `"0.15 N/(mm/s)"`, `"235 mm"`, `"1200 rpm"`, `"0.7mm"`, `"206GPa"`,
//! `"7800 kg/m^3"`. A bare number is SI. Every quantity is checked against the dimension
//! the field expects, so `"7.5 N/mm"` is refused where a length is expected.
//!
//! The parser does dimensional analysis over the base dimensions mass, length, time and
//! angle (radian). Angles are a dimension of their own so that a rotational speed in rpm
//! (revolutions per minute) and a frequency in Hz (cycles per second) convert correctly:
//! `"1200 rpm"` is 125.66 rad/s as a rotational speed and 20 Hz as a frequency.
//!
//! Grammar: `number [unit]`, where `unit` is a product of factors separated by `*`, `·`, a
//! space or `/` (division binds to the next factor only, `N/mm/s` = N·mm⁻¹·s⁻¹), a factor
//! is an atom with an optional exponent (`m^3`, `m3`, `s^-1`, `m²`) or a parenthesised unit.

use std::fmt;

/// A quantity: a bare number (SI) or a string with a unit (`"7.5 N/mm"`).
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// A bare number, SI.
    Number(f64),
    /// A number with a unit.
    Text(String),
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Quantity::Number(v) => write!(f, "{v}"),
            Quantity::Text(s) => write!(f, "\"{s}\""),
        }
    }
}

struct QuantityVisitor;

impl serde::de::Visitor<'_> for QuantityVisitor {
    type Value = Quantity;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number (SI) or a string with a unit such as \"7.5 N/mm\"")
    }
    fn visit_f64<E>(self, v: f64) -> Result<Quantity, E> {
        Ok(Quantity::Number(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Quantity, E> {
        Ok(Quantity::Number(v as f64))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Quantity, E> {
        Ok(Quantity::Number(v as f64))
    }
    fn visit_str<E>(self, v: &str) -> Result<Quantity, E> {
        Ok(Quantity::Text(v.to_string()))
    }
}

impl<'de> serde::Deserialize<'de> for Quantity {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(QuantityVisitor)
    }
}

impl Quantity {
    /// The value in SI units: a bare number as it is, a string parsed for `kind`.
    ///
    /// # Errors
    /// [`UnitError`] for a malformed string, an unknown unit or the wrong dimension.
    pub fn si(&self, kind: Kind) -> Result<f64, UnitError> {
        match self {
            Quantity::Number(v) => Ok(*v),
            Quantity::Text(s) => parse(s, kind),
        }
    }
}

/// Exponents of mass, length, time and angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dim {
    /// Mass (kg).
    pub mass: i8,
    /// Length (m).
    pub length: i8,
    /// Time (s).
    pub time: i8,
    /// Angle (rad).
    pub angle: i8,
}

impl Dim {
    const fn new(mass: i8, length: i8, time: i8, angle: i8) -> Self {
        Dim {
            mass,
            length,
            time,
            angle,
        }
    }
    const NONE: Dim = Dim::new(0, 0, 0, 0);
    fn mul(self, o: Dim, power: i8) -> Dim {
        Dim::new(
            self.mass + o.mass * power,
            self.length + o.length * power,
            self.time + o.time * power,
            self.angle + o.angle * power,
        )
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (e, s) in [
            (self.mass, "kg"),
            (self.length, "m"),
            (self.time, "s"),
            (self.angle, "rad"),
        ] {
            match e {
                0 => {}
                1 => parts.push(s.to_string()),
                e => parts.push(format!("{s}^{e}")),
            }
        }
        if parts.is_empty() {
            write!(f, "dimensionless")
        } else {
            write!(f, "{}", parts.join(" "))
        }
    }
}

/// What a field expects; each kind names its SI unit, used for bare numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Kind {
    /// m
    Length,
    /// kg
    Mass,
    /// s
    Time,
    /// N
    Force,
    /// N/m
    Stiffness,
    /// N·s/m
    Damping,
    /// Pa
    Pressure,
    /// kg/m³
    Density,
    /// kg·m²
    Inertia,
    /// rad
    Angle,
    /// rad/s (accepts rpm, rad/s, Hz = 2π rad/s)
    AngularSpeed,
    /// Hz (accepts Hz, 1/s, rpm = 1/60 Hz)
    Frequency,
    /// dimensionless (ratios, Poisson's ratio)
    Ratio,
}

impl Kind {
    fn dim(self) -> Dim {
        match self {
            Kind::Length => Dim::new(0, 1, 0, 0),
            Kind::Mass => Dim::new(1, 0, 0, 0),
            Kind::Time => Dim::new(0, 0, 1, 0),
            Kind::Force => Dim::new(1, 1, -2, 0),
            Kind::Stiffness => Dim::new(1, 0, -2, 0),
            Kind::Damping => Dim::new(1, 0, -1, 0),
            Kind::Pressure => Dim::new(1, -1, -2, 0),
            Kind::Density => Dim::new(1, -3, 0, 0),
            Kind::Inertia => Dim::new(1, 2, 0, 0),
            Kind::Angle => Dim::new(0, 0, 0, 1),
            Kind::AngularSpeed => Dim::new(0, 0, -1, 1),
            Kind::Frequency => Dim::new(0, 0, -1, 0),
            Kind::Ratio => Dim::NONE,
        }
    }

    /// The SI unit a bare number is taken in.
    pub fn si_unit(self) -> &'static str {
        match self {
            Kind::Length => "m",
            Kind::Mass => "kg",
            Kind::Time => "s",
            Kind::Force => "N",
            Kind::Stiffness => "N/m",
            Kind::Damping => "N s/m",
            Kind::Pressure => "Pa",
            Kind::Density => "kg/m^3",
            Kind::Inertia => "kg m^2",
            Kind::Angle => "rad",
            Kind::AngularSpeed => "rad/s",
            Kind::Frequency => "Hz",
            Kind::Ratio => "(no unit)",
        }
    }

    /// A few units that are accepted, for messages.
    pub fn examples(self) -> &'static str {
        match self {
            Kind::Length => "m, mm, cm",
            Kind::Mass => "kg, g, t",
            Kind::Time => "s, ms, min",
            Kind::Force => "N, kN",
            Kind::Stiffness => "N/m, N/mm, kN/m",
            Kind::Damping => "N s/m, N/(mm/s), N/(m/s)",
            Kind::Pressure => "Pa, MPa, GPa, N/mm^2",
            Kind::Density => "kg/m^3, g/cm^3, t/mm^3",
            Kind::Inertia => "kg m^2, kg mm^2",
            Kind::Angle => "rad, deg",
            Kind::AngularSpeed => "rpm, rad/s, Hz",
            Kind::Frequency => "Hz, kHz, rpm",
            Kind::Ratio => "a plain number, or %",
        }
    }
}

/// Why a quantity could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnitError {
    /// The text does not start with a number.
    #[error("'{text}' is not a number with an optional unit (e.g. \"{example}\")")]
    NotANumber {
        /// The text.
        text: String,
        /// An example of the expected form.
        example: String,
    },
    /// A unit name is not known.
    #[error("unknown unit '{unit}' in '{text}'; for a {kind} use one of: {examples}")]
    UnknownUnit {
        /// The unknown atom.
        unit: String,
        /// The whole text.
        text: String,
        /// What was expected.
        kind: String,
        /// Accepted units.
        examples: String,
    },
    /// The unit is known but of the wrong dimension.
    #[error("'{text}' is a {found}, but a {kind} is expected here (units such as {examples})")]
    WrongDimension {
        /// The whole text.
        text: String,
        /// Dimension of what was written.
        found: String,
        /// What was expected.
        kind: String,
        /// Accepted units.
        examples: String,
    },
    /// Malformed unit expression (unbalanced parentheses, dangling `/`).
    #[error("cannot read the unit of '{text}': {why}")]
    Malformed {
        /// The whole text.
        text: String,
        /// What is wrong.
        why: String,
    },
}

fn kind_name(k: Kind) -> String {
    match k {
        Kind::AngularSpeed => "rotational speed".into(),
        Kind::Ratio => "plain ratio".into(),
        k => format!("{k:?}").to_lowercase(),
    }
}

/// Unit atoms: name, SI factor, dimension.
fn atom(name: &str) -> Option<(f64, Dim)> {
    use std::f64::consts::PI;
    let l = Dim::new(0, 1, 0, 0);
    let m = Dim::new(1, 0, 0, 0);
    let t = Dim::new(0, 0, 1, 0);
    let a = Dim::new(0, 0, 0, 1);
    let n = Dim::new(1, 1, -2, 0);
    let pa = Dim::new(1, -1, -2, 0);
    let hz = Dim::new(0, 0, -1, 0);
    Some(match name {
        "m" => (1.0, l),
        "mm" => (1e-3, l),
        "cm" => (1e-2, l),
        "km" => (1e3, l),
        "um" | "µm" => (1e-6, l),
        "in" => (0.0254, l),
        "kg" => (1.0, m),
        "g" => (1e-3, m),
        "t" => (1e3, m),
        "s" => (1.0, t),
        "ms" => (1e-3, t),
        "min" => (60.0, t),
        "h" => (3600.0, t),
        "N" => (1.0, n),
        "kN" => (1e3, n),
        "mN" => (1e-3, n),
        "Pa" => (1.0, pa),
        "kPa" => (1e3, pa),
        "MPa" => (1e6, pa),
        "GPa" => (1e9, pa),
        "rad" => (1.0, a),
        "deg" | "°" => (PI / 180.0, a),
        "rev" | "r" => (2.0 * PI, a),
        "rpm" => (2.0 * PI / 60.0, Dim::new(0, 0, -1, 1)),
        "Hz" => (1.0, hz),
        "kHz" => (1e3, hz),
        "%" => (0.01, Dim::NONE),
        _ => return None,
    })
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    text: &'a str,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i] == b' ' {
            self.i += 1;
        }
    }
    fn malformed(&self, why: &str) -> UnitError {
        UnitError::Malformed {
            text: self.text.to_string(),
            why: why.to_string(),
        }
    }
    /// product := factor (('*' | '·' | ' ' | '/') factor)*
    fn product(&mut self, kind: Kind) -> Result<(f64, Dim), UnitError> {
        let (mut f, mut d) = self.factor(kind)?;
        loop {
            self.skip_ws();
            if self.i >= self.s.len() || self.s[self.i] == b')' {
                return Ok((f, d));
            }
            let div = match self.s[self.i] {
                b'/' => {
                    self.i += 1;
                    true
                }
                b'*' => {
                    self.i += 1;
                    false
                }
                _ if self.s[self.i..].starts_with("·".as_bytes()) => {
                    self.i += "·".len();
                    false
                }
                _ => false, // juxtaposition: "N s/m", "kg m^2"
            };
            self.skip_ws();
            if self.i >= self.s.len() {
                return Err(self.malformed("a unit is missing after the last operator"));
            }
            let (g, e) = self.factor(kind)?;
            if div {
                f /= g;
                d = d.mul(e, -1);
            } else {
                f *= g;
                d = d.mul(e, 1);
            }
        }
    }
    /// factor := ( '(' product ')' | atom ) exponent?
    fn factor(&mut self, kind: Kind) -> Result<(f64, Dim), UnitError> {
        self.skip_ws();
        let (f, d) = if self.s.get(self.i) == Some(&b'(') {
            self.i += 1;
            let r = self.product(kind)?;
            if self.s.get(self.i) != Some(&b')') {
                return Err(self.malformed("a closing parenthesis is missing"));
            }
            self.i += 1;
            r
        } else {
            let start = self.i;
            while self.i < self.s.len() {
                let c = self.s[self.i];
                if c.is_ascii_alphabetic()
                    || c == b'%'
                    || c >= 0x80
                        && !self.s[self.i..].starts_with("·".as_bytes())
                        && !self.s[self.i..].starts_with("²".as_bytes())
                        && !self.s[self.i..].starts_with("³".as_bytes())
                {
                    self.i += 1;
                } else {
                    break;
                }
            }
            let name = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            if name.is_empty() {
                return Err(self.malformed("a unit name is expected"));
            }
            atom(name).ok_or_else(|| UnitError::UnknownUnit {
                unit: name.to_string(),
                text: self.text.to_string(),
                kind: kind_name(kind),
                examples: kind.examples().to_string(),
            })?
        };
        // exponent: ^-2, ^3, 3, ², ³
        let mut power: i32 = 1;
        if self.s[self.i..].starts_with("²".as_bytes()) {
            self.i += "²".len();
            power = 2;
        } else if self.s[self.i..].starts_with("³".as_bytes()) {
            self.i += "³".len();
            power = 3;
        } else {
            let caret = self.s.get(self.i) == Some(&b'^');
            if caret {
                self.i += 1;
            }
            let start = self.i;
            if self.s.get(self.i) == Some(&b'-') && caret {
                self.i += 1;
            }
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            if self.i > start {
                let e = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                power = e.parse().map_err(|_| self.malformed("a bad exponent"))?;
            } else if caret {
                return Err(self.malformed("an exponent is missing after '^'"));
            }
        }
        let p = i8::try_from(power).map_err(|_| self.malformed("an exponent out of range"))?;
        Ok((f.powi(power), Dim::NONE.mul(d, p)))
    }
}

/// Parse a quantity of the given kind and return its value in the kind's SI unit.
///
/// ```
/// use coupling::units::{parse, Kind};
/// assert_eq!(parse("7.5 N/mm", Kind::Stiffness).unwrap(), 7500.0);
/// assert!((parse("0.15 N/(mm/s)", Kind::Damping).unwrap() - 150.0).abs() < 1e-9);
/// assert!((parse("1200 rpm", Kind::AngularSpeed).unwrap() - 40.0 * std::f64::consts::PI).abs() < 1e-9);
/// assert!((parse("1200 rpm", Kind::Frequency).unwrap() - 20.0).abs() < 1e-12);
/// assert_eq!(parse("0.7mm", Kind::Length).unwrap(), 0.0007);
/// assert!(parse("7.5 N/mm", Kind::Length).is_err());
/// ```
///
/// # Errors
/// [`UnitError`] saying what was written and what was expected.
pub fn parse(text: &str, kind: Kind) -> Result<f64, UnitError> {
    let t = text.trim();
    // Longest prefix that is a number.
    let bytes = t.as_bytes();
    let mut end = 0;
    let mut best = None;
    while end < bytes.len() {
        end += 1;
        if !t.is_char_boundary(end) {
            continue;
        }
        let head = &t[..end];
        // Do not let "1e" swallow the start of a unit such as "1 exa".
        if let Ok(v) = head.parse::<f64>()
            && !head.ends_with(['e', 'E'])
        {
            best = Some((v, end));
        }
    }
    let Some((value, end)) = best else {
        return Err(UnitError::NotANumber {
            text: text.to_string(),
            example: format!("1.5 {}", kind.si_unit()),
        });
    };
    if !value.is_finite()
        || t[..end]
            .chars()
            .any(|c| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
    {
        return Err(UnitError::NotANumber {
            text: text.to_string(),
            example: format!("1.5 {}", kind.si_unit()),
        });
    }
    let rest = t[end..].trim();
    if rest.is_empty() {
        return Ok(value);
    }
    let mut p = Parser {
        s: rest.as_bytes(),
        i: 0,
        text,
    };
    let (factor, dim) = p.product(kind)?;
    if p.i != p.s.len() {
        return Err(p.malformed("unexpected ')'"));
    }
    let want = kind.dim();
    let si = value * factor;
    use std::f64::consts::TAU;
    // Cycles per second and radians per second are interchangeable with a factor 2π.
    let freq = Dim::new(0, 0, -1, 0);
    let ang = Dim::new(0, 0, -1, 1);
    match (kind, dim) {
        (_, d) if d == want => Ok(si),
        (Kind::AngularSpeed, d) if d == freq => Ok(si * TAU),
        (Kind::Frequency, d) if d == ang => Ok(si / TAU),
        (_, d) => Err(UnitError::WrongDimension {
            text: text.to_string(),
            found: format!("quantity in {d}"),
            kind: kind_name(kind),
            examples: kind.examples().to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn the_reference_study_values() {
        assert!(close(parse("7.5 N/mm", Kind::Stiffness).unwrap(), 7500.0));
        assert!(close(parse("0.15 N/(mm/s)", Kind::Damping).unwrap(), 150.0));
        assert!(close(parse("235 mm", Kind::Length).unwrap(), 0.235));
        assert!(close(parse("0.3 kg", Kind::Mass).unwrap(), 0.3));
        assert!(close(parse("2.06e5 MPa", Kind::Pressure).unwrap(), 2.06e11));
        assert!(close(parse("206GPa", Kind::Pressure).unwrap(), 2.06e11));
        assert!(close(parse("7800 kg/m^3", Kind::Density).unwrap(), 7800.0));
        assert!(close(parse("7.8 g/cm3", Kind::Density).unwrap(), 7800.0));
        assert!(close(parse("1e-6 kg m^2", Kind::Inertia).unwrap(), 1e-6));
        assert!(close(parse("1 kg mm²", Kind::Inertia).unwrap(), 1e-6));
        assert!(close(parse("150 N s/m", Kind::Damping).unwrap(), 150.0));
        assert!(close(parse("150 N*s/m", Kind::Damping).unwrap(), 150.0));
        assert!(close(parse("1 N/mm^2", Kind::Pressure).unwrap(), 1e6));
        assert!(close(
            parse("3.6 Hz", Kind::AngularSpeed).unwrap(),
            3.6 * std::f64::consts::TAU
        ));
        assert!(close(parse("216 rpm", Kind::Frequency).unwrap(), 3.6));
        assert!(close(parse("1 %", Kind::Ratio).unwrap(), 0.01));
        assert!(close(
            parse("45 deg", Kind::Angle).unwrap(),
            std::f64::consts::FRAC_PI_4
        ));
        assert!(close(parse("-1.5e-3", Kind::Length).unwrap(), -1.5e-3));
        assert!(close(parse("10 s^-1", Kind::Frequency).unwrap(), 10.0));
    }

    #[test]
    fn bare_numbers_are_si() {
        assert_eq!(parse("7500", Kind::Stiffness).unwrap(), 7500.0);
        assert_eq!(parse(" 0.3 ", Kind::Mass).unwrap(), 0.3);
    }

    #[test]
    fn wrong_or_unknown_units_are_refused_with_a_useful_message() {
        let e = parse("7.5 N/mm", Kind::Length).unwrap_err().to_string();
        assert!(e.contains("length") && e.contains("mm"), "{e}");
        let e = parse("7.5 furlong", Kind::Length).unwrap_err().to_string();
        assert!(e.contains("furlong") && e.contains("mm"), "{e}");
        assert!(parse("abc", Kind::Length).is_err());
        assert!(parse("", Kind::Length).is_err());
        assert!(parse("1 N/(mm", Kind::Stiffness).is_err());
        assert!(parse("1 N/", Kind::Stiffness).is_err());
        assert!(parse("inf", Kind::Length).is_err());
        assert!(parse("nan mm", Kind::Length).is_err());
        assert!(parse("1 m^", Kind::Length).is_err());
    }
}
