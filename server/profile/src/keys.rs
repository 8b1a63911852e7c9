//! A profile key is declared once: [`section!`] writes a section's struct (strict serde,
//! every key required unless the section says otherwise) and its per-key [`Rule`]s from
//! one list, so the checks cannot drift from the fields. What spans several keys (a
//! minimum below its maximum, a rate below the loop's) is written beside the section,
//! after its keys are checked one by one.

use super::Problem;

/// What one key must hold. A rule on an array applies to every element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Anything of the key's type: a switch, a name checked by its own rule, a section
    /// whose keys carry their own rules.
    Any,
    /// A finite number.
    Finite,
    /// A finite number above zero.
    Positive,
    /// A finite number, zero or above.
    NonNegative,
    /// A finite number, at least this.
    AtLeast(f64),
    /// A finite number within these bounds, both included.
    Within(f64, f64),
}

impl Rule {
    /// Checks `v` at `path`; whether it held.
    pub(crate) fn check(self, path: &str, v: f64, p: &mut Checker) -> bool {
        match self {
            Rule::Any => true,
            Rule::Finite => p.finite(path, v),
            Rule::Positive => p.positive(path, v),
            Rule::NonNegative => p.non_negative(path, v),
            Rule::AtLeast(min) => p.at_least(path, v, min),
            Rule::Within(lo, hi) => p.range(path, v, lo, hi),
        }
    }
}

/// A value whose keys are checked against their rules: a number, an array or option of
/// checked values, or a section from [`section!`] (which applies each of its keys' own
/// rules and ignores the one it is given).
pub(crate) trait Keys {
    fn check_keys(&self, path: &str, rule: Rule, p: &mut Checker);
}

impl Keys for f64 {
    fn check_keys(&self, path: &str, rule: Rule, p: &mut Checker) {
        rule.check(path, *self, p);
    }
}

impl<T: Keys, const N: usize> Keys for [T; N] {
    fn check_keys(&self, path: &str, rule: Rule, p: &mut Checker) {
        for (i, x) in self.iter().enumerate() {
            x.check_keys(&format!("{path}[{i}]"), rule, p);
        }
    }
}

impl<T: Keys> Keys for Option<T> {
    fn check_keys(&self, path: &str, rule: Rule, p: &mut Checker) {
        if let Some(x) = self {
            x.check_keys(path, rule, p);
        }
    }
}

/// Switches and names: their own rules are written beside their section.
impl Keys for bool {
    fn check_keys(&self, _: &str, rule: Rule, _: &mut Checker) {
        debug_assert_eq!(rule, Rule::Any, "a switch has no numeric rule");
    }
}

impl Keys for String {
    fn check_keys(&self, _: &str, rule: Rule, _: &mut Checker) {
        debug_assert_eq!(rule, Rule::Any, "a name has no numeric rule");
    }
}

/// `prefix.key`, or `key` at the top.
pub(crate) fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Declares a profile section: the struct with its serde derives, and each key's rule
/// after `=>`. `RULES` lists them by key name, for a caller that checks a key's value
/// outside a profile (the live gains of `PUT /gains`).
macro_rules! section {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $(
                $(#[$field_attr:meta])*
                pub $field:ident : $ty:ty => $rule:ident $(($($arg:expr),*))?
            ),* $(,)?
        }
    ) => {
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        $(#[$attr])*
        pub struct $name {
            $( $(#[$field_attr])* pub $field: $ty, )*
        }

        impl $name {
            /// Each key's rule, by key name.
            #[allow(dead_code, reason = "read where a key is checked outside a profile")]
            pub const RULES: &'static [(&'static str, $crate::keys::Rule)] =
                &[$((stringify!($field), $crate::keys::Rule::$rule $(($($arg),*))?)),*];
        }

        impl $crate::keys::Keys for $name {
            fn check_keys(
                &self,
                path: &str,
                _: $crate::keys::Rule,
                p: &mut $crate::keys::Checker,
            ) {
                $(
                    $crate::keys::Keys::check_keys(
                        &self.$field,
                        &$crate::keys::join(path, stringify!($field)),
                        $crate::keys::Rule::$rule $(($($arg),*))?,
                        p,
                    );
                )*
            }
        }
    };
}
pub(crate) use section;

/// The rule of key `key` in `rules` (a section's `RULES`).
///
/// # Panics
/// When the section has no such key: a caller's typo, caught by its first test.
pub(crate) fn rule_of(rules: &[(&str, Rule)], key: &str) -> Rule {
    rules
        .iter()
        .find(|(k, _)| *k == key)
        .map(|(_, r)| *r)
        .unwrap_or_else(|| panic!("no key {key} in this section"))
}

/// Collects problems, each with its key path.
#[derive(Default)]
pub(crate) struct Checker {
    pub(crate) problems: Vec<Problem>,
}

impl Checker {
    pub(crate) fn push(&mut self, path: &str, message: String) {
        self.problems.push(Problem {
            path: path.to_string(),
            message,
        });
    }
    pub(crate) fn finite(&mut self, path: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.push(path, format!("must be a finite number, is {v}"));
            false
        }
    }
    pub(crate) fn positive(&mut self, path: &str, v: f64) -> bool {
        let ok = self.finite(path, v) && v > 0.0;
        if v.is_finite() && !ok {
            self.push(path, format!("must be positive, is {v}"));
        }
        ok
    }
    pub(crate) fn non_negative(&mut self, path: &str, v: f64) -> bool {
        let ok = self.finite(path, v) && v >= 0.0;
        if v.is_finite() && !ok {
            self.push(path, format!("must not be negative, is {v}"));
        }
        ok
    }
    pub(crate) fn at_least(&mut self, path: &str, v: f64, min: f64) -> bool {
        let ok = self.finite(path, v) && v >= min;
        if v.is_finite() && !ok {
            self.push(path, format!("must be at least {min}, is {v}"));
        }
        ok
    }
    pub(crate) fn range(&mut self, path: &str, v: f64, lo: f64, hi: f64) -> bool {
        let ok = self.finite(path, v) && (lo..=hi).contains(&v);
        if v.is_finite() && !ok {
            self.push(path, format!("must lie within [{lo}, {hi}], is {v}"));
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    section! {
        /// A section of every kind of key.
        pub struct Example {
            pub rate_hz: f64 => Positive,
            pub offsets_mm: [[f64; 2]; 2] => Finite,
            pub spread_deg: f64 => Within(0.1, 119.9),
            pub name: String => Any,
            #[serde(default)]
            pub gust: Option<Inner> => Any,
        }
    }

    section! {
        /// A nested section.
        pub struct Inner {
            pub peak_m_s: f64 => NonNegative,
        }
    }

    fn paths(e: &Example) -> Vec<String> {
        let mut p = Checker::default();
        e.check_keys("top", Rule::Any, &mut p);
        p.problems.into_iter().map(|x| x.path).collect()
    }

    #[test]
    fn every_key_is_checked_by_its_rule_and_named_by_its_path() {
        let good = Example {
            rate_hz: 1.0,
            offsets_mm: [[0.0; 2]; 2],
            spread_deg: 60.0,
            name: "x".into(),
            gust: Some(Inner { peak_m_s: 0.0 }),
        };
        assert!(paths(&good).is_empty());
        let bad = Example {
            rate_hz: 0.0,
            offsets_mm: [[0.0, f64::NAN], [f64::INFINITY, 0.0]],
            spread_deg: 120.0,
            name: "x".into(),
            gust: Some(Inner { peak_m_s: -1.0 }),
        };
        assert_eq!(
            paths(&bad),
            [
                "top.rate_hz",
                "top.offsets_mm[0][1]",
                "top.offsets_mm[1][0]",
                "top.spread_deg",
                "top.gust.peak_m_s"
            ]
        );
        assert_eq!(
            rule_of(Example::RULES, "spread_deg"),
            Rule::Within(0.1, 119.9)
        );
    }

    #[test]
    fn a_bad_number_is_one_problem_whatever_is_wrong_with_it() {
        for (rule, v, message) in [
            (Rule::Positive, 0.0, "must be positive, is 0"),
            (Rule::Positive, f64::NAN, "must be a finite number, is NaN"),
            (Rule::NonNegative, -1.0, "must not be negative, is -1"),
            (Rule::AtLeast(1.0), 0.5, "must be at least 1, is 0.5"),
            (Rule::Within(0.0, 1.0), 2.0, "must lie within [0, 1], is 2"),
            (
                Rule::Finite,
                f64::NEG_INFINITY,
                "must be a finite number, is -inf",
            ),
        ] {
            let mut p = Checker::default();
            assert!(!rule.check("k", v, &mut p));
            let messages: Vec<String> = p.problems.iter().map(|x| x.message.clone()).collect();
            assert_eq!(messages, [message], "{rule:?} on {v}");
        }
        let mut p = Checker::default();
        assert!(Rule::Within(0.0, 1.0).check("k", 1.0, &mut p) && p.problems.is_empty());
    }
}
