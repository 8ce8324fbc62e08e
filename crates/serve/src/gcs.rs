//! GCS 2.0 framing and values as PIPython speaks them (GCS.md): the error codes, number
//! formatting (`%.12g`), number parsing, and multi-line answers.
//!
//! An answer is complete when it ends in `\n` not preceded by a space: every inner line of
//! a multi-line answer ends in `" \n"`, the last in a bare `"\n"`. Never `\r`.

use std::fmt::Write as _;

/// GCS error codes the virtual controller sets (C-867 numbering, GCS.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i32)]
pub enum GcsError {
    /// 1: parameter syntax error (missing, odd or non-numeric arguments, over-long line).
    ParamSyntax = 1,
    /// 2: unknown command.
    UnknownCommand = 2,
    /// 5: axis not referenced, or servo off, where the command needs both.
    Unreferenced = 5,
    /// 7: target position out of the travel limits (nothing moved).
    OutOfLimits = 7,
    /// 10: motion stopped by command (`STP`, `HLT`, 0x18).
    Stopped = 10,
    /// 15: invalid axis identifier.
    InvalidAxis = 15,
    /// 17: parameter value out of range (or a read-only parameter).
    OutOfRange = 17,
    /// 54: unknown parameter id.
    UnknownParameter = 54,
}

impl GcsError {
    /// The code `ERR?` answers.
    pub fn code(self) -> i32 {
        self as i32
    }
}

/// Formats `x` like C's `%.12g`: 12 significant digits, trailing zeros dropped, exponent
/// form below 1e-4 and from 1e12 on (`5`, `0.1`, `1e-05`, `-2.5e+12`).
pub fn fmt_g(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    const P: i32 = 12;
    // The exponent after rounding to P significant digits.
    let sci = format!("{:.*e}", (P - 1) as usize, x);
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` has an exponent");
    let exp: i32 = exp.parse().expect("integer exponent");
    if exp < -4 || exp >= P {
        let m = strip_zeros(mantissa);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", exp.abs())
    } else {
        let decimals = (P - 1 - exp).max(0) as usize;
        strip_zeros(&format!("{x:.decimals$}")).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Parses a GCS number (`5`, `-0.1`, `1e-05`, `+2E3`); `None` for anything else,
/// including `inf` and `nan`.
pub fn parse_number(s: &str) -> Option<f64> {
    let ok = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'));
    if !ok {
        return None;
    }
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Parses an integer written in decimal or as `0x…` hex (parameter ids, table numbers).
pub fn parse_int(s: &str) -> Option<u64> {
    if let Some(hex) = s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        u64::from_str_radix(hex, 16).ok()
    } else {
        s.parse::<u64>().ok()
    }
}

/// A multi-line answer: every line but the last ends in `" \n"`, the last in `"\n"`; no
/// lines give the empty answer `"\n"`.
pub fn lines(lines: &[String]) -> Vec<u8> {
    let mut out = String::new();
    for (i, line) in lines.iter().enumerate() {
        out.push_str(line);
        out.push_str(if i + 1 == lines.len() { "\n" } else { " \n" });
    }
    if out.is_empty() {
        out.push('\n');
    }
    out.into_bytes()
}

/// The empty answer of a failed query (`"\n"`): the client moves straight on to `ERR?`.
pub fn empty() -> Vec<u8> {
    b"\n".to_vec()
}

/// One command line split into its command word and arguments (whitespace separated).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CommandLine {
    /// The command word in upper case (`MOV`, `POS?`, `*IDN?`).
    pub name: String,
    /// The arguments as sent.
    pub args: Vec<String>,
}

impl CommandLine {
    /// Splits `line` (without its `\n`); `None` for a blank line.
    pub fn parse(line: &str) -> Option<Self> {
        let mut words = line.split_ascii_whitespace();
        let name = words.next()?.to_ascii_uppercase();
        Some(Self {
            name,
            args: words.map(str::to_string).collect(),
        })
    }

    /// Whether the command is a query (its word ends in `?`): a failed query still answers.
    pub fn is_query(&self) -> bool {
        self.name.ends_with('?')
    }
}

/// `axis=value` lines for an answer.
pub fn axis_lines<'a>(items: impl IntoIterator<Item = (&'a str, String)>) -> Vec<String> {
    items
        .into_iter()
        .map(|(axis, value)| {
            let mut line = String::with_capacity(axis.len() + 1 + value.len());
            let _ = write!(line, "{axis}={value}");
            line
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_format_like_percent_12g() {
        for (x, s) in [
            (5.0, "5"),
            (0.1, "0.1"),
            (1e-5, "1e-05"),
            (5e-5, "5e-05"),
            (-12.5, "-12.5"),
            (0.0001, "0.0001"),
            (123456789012.0, "123456789012"),
            (1234567890123.0, "1.23456789012e+12"),
            (1.0 / 3.0, "0.333333333333"),
            (2.0 / 3.0 * 1e-7, "6.66666666667e-08"),
            (999999999999.5, "1e+12"),
            (-0.025, "-0.025"),
        ] {
            assert_eq!(fmt_g(x), s, "{x:e}");
        }
    }

    #[test]
    fn numbers_parse_with_exponents_and_refuse_words() {
        assert_eq!(parse_number("1e-05"), Some(1e-5));
        assert_eq!(parse_number("+2E3"), Some(2000.0));
        assert_eq!(parse_number("-0.5"), Some(-0.5));
        for bad in ["", "inf", "nan", "1,5", "0x10", "abc", "1e999"] {
            assert_eq!(parse_number(bad), None, "{bad}");
        }
        assert_eq!(parse_int("234881536"), Some(0x0E00_0200));
        assert_eq!(parse_int("0xE000200"), Some(0x0E00_0200));
        assert_eq!(parse_int("-1"), None);
    }

    #[test]
    fn multi_line_answers_end_inner_lines_in_space_newline() {
        assert_eq!(lines(&["1".into(), "2".into()]), b"1 \n2\n");
        assert_eq!(lines(&["a=1".into()]), b"a=1\n");
        assert_eq!(lines(&[]), b"\n");
    }

    #[test]
    fn command_lines_split_on_whitespace() {
        let c = CommandLine::parse("mov 1  0.5\t2 1e-3").unwrap();
        assert_eq!(c.name, "MOV");
        assert_eq!(c.args, ["1", "0.5", "2", "1e-3"]);
        assert!(!c.is_query());
        assert!(CommandLine::parse("POS?").unwrap().is_query());
        assert_eq!(CommandLine::parse("   "), None);
    }
}
