//! A small JSON Schema checker for tests: the keywords the embedded schemas use (`type`,
//! `properties`, `required`, `additionalProperties: false`, `items`, `minItems`, `maxItems`,
//! `minimum`, `maximum`, `enum`, `const`, `oneOf`). The full, independent check is
//! tools/mcap-check (Python `jsonschema`).
#![allow(dead_code)]

use serde_json::Value;

/// Check `v` against `schema`; `Err` names the JSON path and the rule broken.
pub fn check(schema: &Value, v: &Value) -> Result<(), String> {
    walk(schema, v, "$")
}

fn walk(s: &Value, v: &Value, at: &str) -> Result<(), String> {
    let fail = |why: String| Err(format!("{at}: {why}"));
    if let Some(t) = s.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            "number" => v.is_number(),
            "integer" => v.is_i64() || v.is_u64(),
            other => return fail(format!("checker does not know type {other}")),
        };
        if !ok {
            return fail(format!("expected {t}, got {v}"));
        }
    }
    if let Some(c) = s.get("const") {
        if c != v {
            return fail(format!("expected const {c}, got {v}"));
        }
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        if !e.contains(v) {
            return fail(format!("{v} not in enum {e:?}"));
        }
    }
    if let Some(alts) = s.get("oneOf").and_then(Value::as_array) {
        let n = alts.iter().filter(|a| walk(a, v, at).is_ok()).count();
        if n != 1 {
            return fail(format!("{v} matches {n} of oneOf, expected exactly 1"));
        }
    }
    if let Some(x) = v.as_f64() {
        if let Some(min) = s.get("minimum").and_then(Value::as_f64) {
            if x < min {
                return fail(format!("{x} < minimum {min}"));
            }
        }
        if let Some(max) = s.get("maximum").and_then(Value::as_f64) {
            if x > max {
                return fail(format!("{x} > maximum {max}"));
            }
        }
    }
    if let (Some(obj), Some(props)) = (
        v.as_object(),
        s.get("properties").and_then(Value::as_object),
    ) {
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap_or_default();
            if !obj.contains_key(r) {
                return fail(format!("missing required property `{r}`"));
            }
        }
        for (k, val) in obj {
            match props.get(k) {
                Some(ps) => walk(ps, val, &format!("{at}.{k}"))?,
                None if s.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    return fail(format!("unexpected property `{k}`"));
                }
                None => {}
            }
        }
    }
    if let Some(arr) = v.as_array() {
        if let Some(min) = s.get("minItems").and_then(Value::as_u64) {
            if (arr.len() as u64) < min {
                return fail(format!("{} items < minItems {min}", arr.len()));
            }
        }
        if let Some(max) = s.get("maxItems").and_then(Value::as_u64) {
            if arr.len() as u64 > max {
                return fail(format!("{} items > maxItems {max}", arr.len()));
            }
        }
        if let Some(items) = s.get("items") {
            for (i, x) in arr.iter().enumerate() {
                walk(items, x, &format!("{at}[{i}]"))?;
            }
        }
    }
    Ok(())
}
