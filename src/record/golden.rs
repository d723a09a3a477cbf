//! Golden-file regression of reports: every difference, with tolerances by unit.
//!
//! Units come from key names: a number under a key ending in `_deg` (or an array under
//! one) is an angle compared to [`ANGLE_TOL_DEG`], `_mm` a length compared to
//! [`LENGTH_TOL_MM`]; in an object with a `name` string (a check item), `value` and
//! `limit` take the unit of the name's suffix. Other numbers must agree to
//! [`OTHER_REL_TOL`] relative. Strings, booleans, nulls, array lengths and key sets must
//! match exactly.

use serde_json::Value;

/// Angle tolerance (deg).
pub const ANGLE_TOL_DEG: f64 = 1e-4;
/// Length tolerance (mm).
pub const LENGTH_TOL_MM: f64 = 1e-6;
/// Relative tolerance of other numbers.
pub const OTHER_REL_TOL: f64 = 1e-9;

/// One difference between a golden report and a new one.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// JSON path, e.g. `locks[1].margin_mm`.
    pub path: String,
    /// The golden value.
    pub expected: String,
    /// The new value.
    pub actual: String,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: expected {}, got {}",
            self.path, self.expected, self.actual
        )
    }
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

/// Lists every difference between `expected` and `actual`.
pub fn compare(expected: &Value, actual: &Value) -> Vec<Difference> {
    let mut out = Vec::new();
    walk(expected, actual, "", None, &mut out);
    out
}

fn show(v: Option<&Value>) -> String {
    v.map_or("(missing)".to_string(), |v| v.to_string())
}

fn walk(e: &Value, a: &Value, path: &str, tol: Option<f64>, out: &mut Vec<Difference>) {
    let diff = |out: &mut Vec<Difference>| {
        out.push(Difference {
            path: if path.is_empty() {
                "(root)".into()
            } else {
                path.into()
            },
            expected: show(Some(e)),
            actual: show(Some(a)),
        })
    };
    match (e, a) {
        (Value::Object(me), Value::Object(ma)) => {
            let unit_of_name = me.get("name").and_then(Value::as_str).and_then(tol_for);
            let mut keys: Vec<&String> = me.keys().chain(ma.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (me.get(k), ma.get(k)) {
                    (Some(x), Some(y)) => {
                        let t = tol_for(k)
                            .or(if k == "value" || k == "limit" {
                                unit_of_name
                            } else {
                                None
                            })
                            .or(tol);
                        walk(x, y, &p, t, out)
                    }
                    (x, y) => out.push(Difference {
                        path: p,
                        expected: show(x),
                        actual: show(y),
                    }),
                }
            }
        }
        (Value::Array(xe), Value::Array(xa)) => {
            if xe.len() != xa.len() {
                out.push(Difference {
                    path: format!("{path} (length)"),
                    expected: xe.len().to_string(),
                    actual: xa.len().to_string(),
                });
            }
            for (i, (x, y)) in xe.iter().zip(xa).enumerate() {
                walk(x, y, &format!("{path}[{i}]"), tol, out);
            }
        }
        (Value::Number(ne), Value::Number(na)) => {
            let (x, y) = (
                ne.as_f64().unwrap_or(f64::NAN),
                na.as_f64().unwrap_or(f64::NAN),
            );
            let ok = match tol {
                Some(t) => (x - y).abs() <= t,
                None => (x - y).abs() <= OTHER_REL_TOL * x.abs().max(y.abs()).max(1e-300) || x == y,
            };
            if !ok {
                diff(out);
            }
        }
        _ if e == a => {}
        _ => diff(out),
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
        assert_eq!(d[0].path, "checks[0].value");
    }

    #[test]
    fn missing_keys_and_lengths_are_differences() {
        let a = json!({"locks": [1, 2], "valid": true});
        let b = json!({"locks": [1], "extra": 3, "valid": false});
        let d = compare(&a, &b);
        let paths: Vec<&str> = d.iter().map(|d| d.path.as_str()).collect();
        assert_eq!(paths, ["extra", "locks (length)", "valid"]);
    }
}
