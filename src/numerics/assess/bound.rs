//! A bound on one number, the first violation of an assessment, and the number formatting the
//! verdicts use.

use serde::{Deserialize, Serialize};

/// A bound on one number: any of `le` (x ≤ le), `ge` (x ≥ ge) and `within` (lo ≤ x ≤ hi, both
/// ends inclusive), in the number's own unit; all the parts given must hold. A NaN never holds;
/// a bound with no part set holds for every other value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// Upper bound, inclusive: the value must be ≤ this.
    #[serde(default)]
    pub le: Option<f64>,
    /// Lower bound, inclusive: the value must be ≥ this.
    #[serde(default)]
    pub ge: Option<f64>,
    /// Closed interval `[lo, hi]` the value must lie in (never holds when lo > hi).
    #[serde(default)]
    pub within: Option<[f64; 2]>,
}

impl Bound {
    /// Whether `x` satisfies every part of the bound that is set. A NaN `x` never holds (nor
    /// does any `x` against a NaN limit); a bound with nothing set holds for every non-NaN `x`.
    pub fn holds(&self, x: f64) -> bool {
        !x.is_nan()
            && self.le.is_none_or(|le| x <= le)
            && self.ge.is_none_or(|ge| x >= ge)
            && self.within.is_none_or(|[lo, hi]| lo <= x && x <= hi)
    }

    /// The bound in words for a message: its parts in the order le, ge, within joined by
    /// " and ", e.g. `"<= 0.15"`, `">= 2"`, `"in [0.1, 0.2]"`, `"<= 0.15 and >= 0.01"`, the
    /// numbers written by [`fmt_num`]; `"any value"` when nothing is set.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(le) = self.le {
            parts.push(format!("<= {}", fmt_num(le)));
        }
        if let Some(ge) = self.ge {
            parts.push(format!(">= {}", fmt_num(ge)));
        }
        if let Some([lo, hi]) = self.within {
            parts.push(format!("in [{}, {}]", fmt_num(lo), fmt_num(hi)));
        }
        if parts.is_empty() {
            "any value".to_string()
        } else {
            parts.join(" and ")
        }
    }

    /// Whether no part (le, ge, within) is set, so that the bound holds for any non-NaN value.
    pub fn is_empty(&self) -> bool {
        self.le.is_none() && self.ge.is_none() && self.within.is_none()
    }

    /// How far `x` is from satisfying the bound: the largest amount by which one of its parts
    /// is missed (0 when it holds, +∞ for a NaN `x` or a NaN limit).
    pub(super) fn distance(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::INFINITY;
        }
        let mut d: f64 = 0.0;
        if let Some(le) = self.le {
            d = d.max(if le.is_nan() { f64::INFINITY } else { x - le });
        }
        if let Some(ge) = self.ge {
            d = d.max(if ge.is_nan() { f64::INFINITY } else { ge - x });
        }
        if let Some([lo, hi]) = self.within {
            if lo.is_nan() || hi.is_nan() {
                d = f64::INFINITY;
            } else {
                // For lo > hi (an empty interval) this is ≥ (lo − hi)/2 > 0.
                d = d.max(lo - x).max(x - hi);
            }
        }
        d
    }
}

/// `x` for a message: rounded to 6 significant digits with trailing zeros (and a bare decimal
/// point) dropped, in fixed notation (`0.15`, `2`, `-1234.57`) except in scientific notation
/// (`1.5e-5`, `2.5e7`) when the rounded |x| is below 1e-4 or at least 1e6; `0` for ±0,
/// `NaN`, `inf` and `-inf` for the non-finite values.
pub fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    // The rounding to 6 significant digits, read off its exponent.
    let sci = format!("{x:.5e}");
    let (mantissa, exp) = sci.split_once('e').expect("{:e} writes an exponent");
    let exp: i32 = exp.parse().expect("{:e} writes an integer exponent");
    if !(-4..6).contains(&exp) {
        format!("{}e{exp}", trim_zeros(mantissa))
    } else {
        let decimals = (5 - exp).max(0) as usize;
        trim_zeros(&format!("{x:.decimals$}")).to_string()
    }
}

/// A decimal number without the trailing zeros of its fraction (nor a bare trailing point).
pub(super) fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The first violation of a temporal assessment, if any: the sample that breaks it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// Time of the sample, s (on the signal's own clock).
    #[serde(deserialize_with = "nan_if_null")]
    pub t_s: f64,
    /// The signal's value there, in its own unit (NaN when there was no sample to judge).
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
}

/// A number that JSON wrote as null (serde_json writes NaN so) read back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn fmt_num_six_significant_digits() {
        // Rule: up to 6 significant digits, no trailing zeros, scientific below 1e-4 and from
        // 1e6 on (after the rounding), the non-finite values and zero by name.
        let cases = [
            (0.15, "0.15"),
            (2.0, "2"),
            (-2.0, "-2"),
            (1234.5678, "1234.57"),
            (123456.4, "123456"),
            (1.0 / 3.0, "0.333333"),
            (-0.001, "-0.001"),
            (0.0001, "0.0001"),
            (0.00012345678, "0.000123457"),
            (1.5e-5, "1.5e-5"),
            (-2.5e7, "-2.5e7"),
            (999999.7, "1e6"),
            (1e6, "1e6"),
            (0.0, "0"),
            (-0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (x, s) in cases {
            assert_eq!(fmt_num(x), s, "{x:e}");
        }
    }

    #[test]
    fn bound_holds_all_parts_inclusively() {
        // Rule: le and ge are inclusive, within is closed, all parts given must hold, NaN never
        // holds, an empty bound holds for any non-NaN value, an inverted interval never holds.
        assert!(le(0.15).holds(0.15) && le(0.15).holds(-3.0) && !le(0.15).holds(0.1501));
        let ge = Bound {
            ge: Some(2.0),
            ..Bound::default()
        };
        assert!(ge.holds(2.0) && !ge.holds(1.99));
        let w = Bound {
            within: Some([0.1, 0.2]),
            ..Bound::default()
        };
        assert!(w.holds(0.1) && w.holds(0.2) && w.holds(0.15) && !w.holds(0.21));
        let both = Bound {
            le: Some(0.15),
            ge: Some(0.01),
            within: None,
        };
        assert!(both.holds(0.01) && both.holds(0.15) && !both.holds(0.0) && !both.holds(0.2));
        for b in [le(1.0), ge, w, both, Bound::default()] {
            assert!(!b.holds(f64::NAN));
        }
        assert!(Bound::default().holds(1e300) && Bound::default().holds(-7.0));
        assert!(!Bound {
            within: Some([1.0, 0.0]),
            ..Bound::default()
        }
        .holds(0.5));
        assert!(!le(f64::NAN).holds(0.0));
    }

    #[test]
    fn bound_describes_itself_and_knows_empty() {
        // Rule: the parts in the order le, ge, within joined by " and ", numbers by fmt_num.
        assert_eq!(le(0.15).describe(), "<= 0.15");
        assert_eq!(
            Bound {
                ge: Some(2.0),
                ..Bound::default()
            }
            .describe(),
            ">= 2"
        );
        let w = Bound {
            within: Some([0.1, 0.2]),
            ..Bound::default()
        };
        assert_eq!(w.describe(), "in [0.1, 0.2]");
        let both = Bound {
            le: Some(0.15),
            ge: Some(0.01),
            within: None,
        };
        assert_eq!(both.describe(), "<= 0.15 and >= 0.01");
        assert_eq!(Bound::default().describe(), "any value");
        assert!(Bound::default().is_empty() && !le(1.0).is_empty() && !w.is_empty());
    }

    #[test]
    fn bound_reads_from_json_and_refuses_unknown_keys() {
        // Rule: every part is optional, an unknown key is refused (deny_unknown_fields).
        let b: Bound = serde_json::from_str(r#"{"le": 0.15, "within": [0, 1]}"#).unwrap();
        assert_eq!(
            b,
            Bound {
                le: Some(0.15),
                ge: None,
                within: Some([0.0, 1.0])
            }
        );
        let e: Bound = serde_json::from_str("{}").unwrap();
        assert!(e.is_empty());
        assert!(serde_json::from_str::<Bound>(r#"{"lt": 1}"#).is_err());
    }

    #[test]
    fn bound_distance_is_the_largest_miss() {
        // Rule (private helper): 0 when the bound holds, else the largest amount a part is
        // missed by; an inverted interval is never at distance 0.
        let both = Bound {
            le: Some(1.0),
            ge: Some(0.0),
            within: None,
        };
        assert_eq!(both.distance(0.5), 0.0);
        assert!(close(both.distance(1.25), 0.25, 1e-15));
        assert!(close(both.distance(-0.5), 0.5, 1e-15));
        assert!(
            Bound {
                within: Some([1.0, 0.0]),
                ..Bound::default()
            }
            .distance(0.5)
                > 0.0
        );
        assert_eq!(both.distance(f64::NAN), f64::INFINITY);
    }
}
