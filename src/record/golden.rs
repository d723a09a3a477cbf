//! Golden-file regression of reports: every difference, keyed by name, with tolerances
//! and deltas by unit, the likely cause first.
//!
//! Units come from key names: a number under a key ending in `_deg` (or an array under
//! one) is an angle compared to [`ANGLE_TOL_DEG`], `_mm` a length compared to
//! [`LENGTH_TOL_MM`]; in an object with a `name` string (a check item), `value` and
//! `limit` take the unit of the name's suffix. Other numbers must agree to
//! [`OTHER_REL_TOL`] relative. Strings, booleans, nulls, array lengths and key sets must
//! match exactly.
//!
//! Arrays of objects that name themselves are matched by name, not by index: a check by
//! its `name` (`checks[margin_at_middle_mm]`), a lock by its `target`
//! (`locks[middle]`), a switch by `from→to at t`. Free text is not compared: the
//! profile's name (`profile`) and any `description`. Differences in the geometry the
//! check was made with (shift, swing, middle, dead band, friction, tolerances) come
//! first, as the likely cause of the rest.

use serde_json::Value;

/// Angle tolerance (deg).
pub const ANGLE_TOL_DEG: f64 = 1e-4;
/// Length tolerance (mm).
pub const LENGTH_TOL_MM: f64 = 1e-6;
/// Relative tolerance of other numbers.
pub const OTHER_REL_TOL: f64 = 1e-9;

/// Keys of free text, never compared.
pub const NOT_COMPARED: [&str; 2] = ["profile", "description"];

/// Top-level keys of the geometry a report was made with: a difference there is the
/// likely cause of the others, so it is listed first.
pub const CAUSE_KEYS: [&str; 9] = [
    "shift_deg",
    "swing_deg",
    "middle_deg",
    "dead_band_deg",
    "friction",
    "min_margin_mm",
    "angle_tol_deg",
    "min_facet_width_mm",
    "vertices",
];

/// One difference between a golden report and a new one.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// JSON path with named elements, e.g. `locks[middle].margin_mm`.
    pub path: String,
    /// The golden value.
    pub expected: String,
    /// The new value.
    pub actual: String,
    /// new − golden, for two numbers.
    pub delta: Option<f64>,
    /// The unit of the numbers, from the key name (`deg`, `mm`, …), if any.
    pub unit: Option<&'static str>,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} → {}", self.path, self.expected, self.actual)?;
        if let Some(d) = self.delta {
            write!(f, " (Δ {}", signed(d))?;
            if let Some(u) = self.unit {
                write!(f, " {u}")?;
            }
            write!(f, ")")?;
        }
        Ok(())
    }
}

/// A number as shown in a difference: rounded to 10 significant digits (`9`, not
/// `9.000000000000002`), short form.
fn shown(x: f64) -> String {
    let r: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    crate::scene::json::short_number(r)
}

/// A delta with its sign, as [`shown`].
fn signed(d: f64) -> String {
    let t = shown(d);
    if d > 0.0 { format!("+{t}") } else { t }
}

/// The unit a key's suffix names.
fn unit_of(key: &str) -> Option<&'static str> {
    [
        ("_deg", "deg"),
        ("_mm", "mm"),
        ("_s", "s"),
        ("_mpa", "MPa"),
        ("_n", "N"),
        ("_nm", "N·m"),
    ]
    .into_iter()
    .find(|(suffix, _)| key.ends_with(suffix))
    .map(|(_, u)| u)
}

fn tol_for(key: &str) -> Option<f64> {
    if key.ends_with("_deg") {
        Some(ANGLE_TOL_DEG)
    } else if key.ends_with("_mm") {
        Some(LENGTH_TOL_MM)
    } else {
        None
    }
}

/// How numbers are compared and which keys are skipped.
#[derive(Debug, Clone, Copy)]
struct Rules<'a> {
    /// Relative tolerance of numbers without a unit tolerance.
    rel: f64,
    /// Absolute tolerance of every number, replacing the unit tolerances (`vvl diff`).
    abs: Option<f64>,
    /// Keys skipped wherever they are.
    skip: &'a [&'a str],
}

/// Lists every difference between `expected` and `actual`, the likely cause first.
pub fn compare(expected: &Value, actual: &Value) -> Vec<Difference> {
    let rules = Rules {
        rel: OTHER_REL_TOL,
        abs: None,
        skip: &NOT_COMPARED,
    };
    ordered(expected, actual, &rules)
}

/// [`compare`] with one tolerance for every number — equal when `|a − b| ≤ abs + rel ·
/// max(|a|, |b|)` — and `skip` keys left out besides the free text (`vvl diff`).
pub fn compare_within(
    expected: &Value,
    actual: &Value,
    rel: f64,
    abs: f64,
    skip: &[&str],
) -> Vec<Difference> {
    let all: Vec<&str> = NOT_COMPARED.iter().chain(skip).copied().collect();
    let rules = Rules {
        rel,
        abs: Some(abs),
        skip: &all,
    };
    ordered(expected, actual, &rules)
}

fn ordered(expected: &Value, actual: &Value, rules: &Rules) -> Vec<Difference> {
    let mut out = Vec::new();
    walk(expected, actual, "", None, None, rules, &mut out);
    // Stable: causes first, then in path order as walked.
    out.sort_by_key(|d| {
        let top = d.path.split(['.', '[', ' ']).next().unwrap_or("");
        !CAUSE_KEYS.contains(&top)
    });
    out
}

fn show(v: Option<&Value>) -> String {
    v.map_or("(missing)".to_string(), |v| v.to_string())
}

/// The name an array element goes by, if it has one.
fn element_name(v: &Value) -> Option<String> {
    let o = v.as_object()?;
    if let Some(n) = o.get("name").and_then(Value::as_str) {
        return Some(n.to_string());
    }
    if let Some(t) = o.get("target").and_then(Value::as_str) {
        return Some(t.to_string());
    }
    match (o.get("from"), o.get("to"), o.get("t_command_s")) {
        (Some(Value::String(f)), Some(Value::String(t)), Some(c)) => {
            Some(format!("{f}→{t} at {c} s"))
        }
        _ => None,
    }
}

/// Names for every element of both arrays, if all have one and none repeats.
fn names(xs: &[Value]) -> Option<Vec<String>> {
    let n: Option<Vec<String>> = xs.iter().map(element_name).collect();
    let n = n?;
    let mut sorted = n.clone();
    sorted.sort();
    sorted.dedup();
    (sorted.len() == n.len()).then_some(n)
}

fn walk(
    e: &Value,
    a: &Value,
    path: &str,
    tol: Option<f64>,
    unit: Option<&'static str>,
    rules: &Rules,
    out: &mut Vec<Difference>,
) {
    let here = || {
        if path.is_empty() {
            "(root)".to_string()
        } else {
            path.to_string()
        }
    };
    match (e, a) {
        (Value::Object(me), Value::Object(ma)) => {
            let unit_of_name = me.get("name").and_then(Value::as_str);
            let mut keys: Vec<&String> = me.keys().chain(ma.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                if rules.skip.contains(&k.as_str()) {
                    continue;
                }
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (me.get(k), ma.get(k)) {
                    (Some(x), Some(y)) => {
                        let by_name = k == "value" || k == "limit";
                        let t = tol_for(k)
                            .or(if by_name {
                                unit_of_name.and_then(tol_for)
                            } else {
                                None
                            })
                            .or(tol);
                        let u = unit_of(k)
                            .or(if by_name {
                                unit_of_name.and_then(unit_of)
                            } else {
                                None
                            })
                            .or(unit);
                        walk(x, y, &p, t, u, rules, out)
                    }
                    (x, y) => out.push(Difference {
                        path: p,
                        expected: show(x),
                        actual: show(y),
                        delta: None,
                        unit: None,
                    }),
                }
            }
        }
        (Value::Array(xe), Value::Array(xa)) => match (names(xe), names(xa)) {
            (Some(ne), Some(na)) => {
                for (n, x) in ne.iter().zip(xe) {
                    match na.iter().position(|m| m == n) {
                        Some(j) => walk(x, &xa[j], &format!("{path}[{n}]"), tol, unit, rules, out),
                        None => out.push(Difference {
                            path: format!("{path}[{n}]"),
                            expected: "present".into(),
                            actual: "(missing)".into(),
                            delta: None,
                            unit: None,
                        }),
                    }
                }
                for n in na.iter().filter(|n| !ne.contains(n)) {
                    out.push(Difference {
                        path: format!("{path}[{n}]"),
                        expected: "(missing)".into(),
                        actual: "present".into(),
                        delta: None,
                        unit: None,
                    });
                }
            }
            _ => {
                if xe.len() != xa.len() {
                    out.push(Difference {
                        path: format!("{path} (length)"),
                        expected: xe.len().to_string(),
                        actual: xa.len().to_string(),
                        delta: None,
                        unit: None,
                    });
                }
                for (i, (x, y)) in xe.iter().zip(xa).enumerate() {
                    walk(x, y, &format!("{path}[{i}]"), tol, unit, rules, out);
                }
            }
        },
        (Value::Number(ne), Value::Number(na)) => {
            let (x, y) = (
                ne.as_f64().unwrap_or(f64::NAN),
                na.as_f64().unwrap_or(f64::NAN),
            );
            let scale = x.abs().max(y.abs());
            let ok = x == y
                || match (rules.abs, tol) {
                    (Some(abs), _) => (x - y).abs() <= abs + rules.rel * scale,
                    (None, Some(t)) => (x - y).abs() <= t,
                    (None, None) => (x - y).abs() <= rules.rel * scale.max(1e-300),
                };
            if !ok {
                out.push(Difference {
                    path: here(),
                    expected: shown(x),
                    actual: shown(y),
                    delta: Some(y - x),
                    unit,
                });
            }
        }
        _ if e == a => {}
        _ => out.push(Difference {
            path: here(),
            expected: show(Some(e)),
            actual: show(Some(a)),
            delta: None,
            unit: None,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn tolerances_follow_units() {
        let a = json!({"theta_deg": 1.0, "h_mm": 2.0, "checks": [{"name": "x_deg", "value": 1.0, "limit": 0.5}]});
        let b = json!({"theta_deg": 1.00005, "h_mm": 2.0000005, "checks": [{"name": "x_deg", "value": 1.00005, "limit": 0.5}]});
        assert!(compare(&a, &b).is_empty());
        let c = json!({"theta_deg": 1.0002, "h_mm": 2.00001, "checks": [{"name": "x_deg", "value": 1.0002, "limit": 0.5}]});
        let d = compare(&a, &c);
        assert_eq!(d.len(), 3, "{d:?}");
        assert_eq!(d[0].path, "checks[x_deg].value");
        assert_eq!(d[0].unit, Some("deg"));
        assert_eq!(
            d[0].to_string(),
            "checks[x_deg].value: 1 → 1.0002 (Δ +2e-4 deg)"
        );
    }

    #[test]
    fn missing_keys_and_lengths_are_differences() {
        let a = json!({"locks": [1, 2], "valid": true, "profile": "a", "shift_deg": 90.0});
        let b =
            json!({"locks": [1], "extra": 3, "valid": false, "profile": "b", "shift_deg": 91.0});
        let d = compare(&a, &b);
        let paths: Vec<&str> = d.iter().map(|d| d.path.as_str()).collect();
        // The geometry first; the profile's name is not compared.
        assert_eq!(paths, ["shift_deg", "extra", "locks (length)", "valid"]);
    }
}
