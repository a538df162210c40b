//! Mapper overrides (`--mapper key=value`): [`apply_overrides`] sets fields of `MapperParams`
//! by their dotted paths, with aliases ([`resolve_key`]) and other spellings of enum values, or
//! a named variant, and validates the result. Used by re-evaluation of a log
//! ([`crate::replay::reevaluate`]), the idealised sweep and trace, and physics runs
//! ([`crate::scenario::Scenario::with_mapper_overrides`]).

use mapper::MapperParams;
use serde::Serialize;
use serde_json::Value;

/// A mapper override (`key=value`) that is not valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--mapper {given}: {reason}")]
pub struct OverrideError {
    /// The override as given (all of them, when the combination is what is wrong).
    pub given: String,
    /// What is wrong.
    pub reason: String,
}

fn to_json<T: Serialize>(v: &T) -> Value {
    // Serialising plain data to a Value cannot fail (no maps with non-string keys here).
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// Optional mapper parameters (`group.field`): unset, they are left out of the JSON, which is
/// why [`with_optional`] lists them, so that they can still be set.
const OPTIONAL: [(&str, &str); 1] = [("odometry", "sigma_turn_floor_exterior")];

/// `v` with every unset [`OPTIONAL`] parameter present as `null`.
fn with_optional(mut v: Value) -> Value {
    for (group, field) in OPTIONAL {
        if let Some(Value::Object(g)) = v.get_mut(group) {
            g.entry(field).or_insert(Value::Null);
        }
    }
    v
}

/// Keys [`apply_overrides`] accepts besides dotted field paths of `MapperParams`, with the field
/// they set.
const ALIASES: [(&str, &str); 8] = [
    ("r*", "r_star"),
    ("rstar", "r_star"),
    ("sigma_length", "odometry.sigma_length"),
    ("sigma_turn", "odometry.sigma_turn"),
    ("sigma_length_floor", "odometry.sigma_length_floor"),
    ("sigma_turn_floor", "odometry.sigma_turn_floor"),
    (
        "sigma_turn_floor_exterior",
        "odometry.sigma_turn_floor_exterior",
    ),
    ("nth_lap", "nth_lap.enabled"),
];

/// The mapper parameter an [`apply_overrides`] key names: its dotted field path, with aliases
/// (`r*`, `sigma_length`, …) resolved and surrounding blanks removed. `variant` stays `variant`.
#[must_use]
pub fn resolve_key(key: &str) -> &str {
    let key = key.trim();
    ALIASES
        .iter()
        .find(|(a, _)| *a == key)
        .map_or(key, |(_, k)| k)
}

/// Spellings of enum values accepted besides their serde names.
const VALUE_ALIASES: [(&str, &str); 4] = [
    ("n-minus-1", "n-minus-one"),
    ("n_minus_1", "n-minus-one"),
    ("n_minus_one", "n-minus-one"),
    ("renormalized", "renormalised"),
];

/// The variant `name` names as `variant=NAME` takes it: blanks trimmed, and the spellings of
/// [`VALUE_ALIASES`] (`renormalized`, `n_minus_1`) accepted besides [`Variant::parse`]'s, so
/// that a list of variants takes every name one variant does.
///
/// [`Variant::parse`]: crate::variant::Variant::parse
pub fn variant_named(
    name: &str,
) -> Result<crate::variant::Variant, crate::variant::UnknownVariant> {
    let value = name.trim();
    let value = VALUE_ALIASES
        .iter()
        .find(|(a, _)| *a == value)
        .map_or(value, |(_, k)| k);
    crate::variant::Variant::parse(value).map_err(|_| crate::variant::UnknownVariant {
        given: name.to_owned(),
    })
}

/// Dotted paths of every leaf of a JSON object, for error messages.
fn leaves(v: &Value, prefix: &str, out: &mut Vec<String>) {
    if let Value::Object(m) = v {
        for (k, v) in m {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if v.is_object() {
                leaves(v, &p, out);
            } else {
                out.push(p);
            }
        }
    }
}

/// `base` with `overrides` applied, each `key=value`: `key` a field of `MapperParams` (dotted for
/// nested ones: `odometry.sigma_length`, `nth_lap.enabled`; aliases `r*`, `sigma_length`, …),
/// `value` a number, `true`/`false`, or an enum name (`eta=paper|renormalised`,
/// `dof=n|n-minus-1`, `bpa=mass-conserving|printed`), or `variant=NAME` for a named
/// [`Variant`](crate::variant::Variant) (η, dof and b.p.a. reading at once). The result is validated.
pub fn apply_overrides(
    base: &MapperParams,
    overrides: &[String],
) -> Result<MapperParams, OverrideError> {
    let mut v = with_optional(to_json(base));
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for given in overrides {
        let bad = |reason: String| OverrideError {
            given: given.clone(),
            reason,
        };
        let Some((key, value)) = given.split_once('=') else {
            return Err(bad("expected key=value, e.g. beta=0.999".into()));
        };
        let key = resolve_key(key);
        // A key given twice is a slip (only the last would count): say so rather than guess.
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
            return Err(bad(format!(
                "`{key}` is already given (`{first}`); give each parameter once"
            )));
        }
        seen.push((key, given));
        let value = value.trim();
        let value = VALUE_ALIASES
            .iter()
            .find(|(a, _)| *a == value)
            .map_or(value, |(_, k)| k);
        if key == "variant" {
            // A named variant sets η, dof and the b.p.a. reading together.
            let variant = crate::variant::Variant::parse(value).map_err(|e| bad(e.to_string()))?;
            let current: MapperParams =
                serde_json::from_value(v.clone()).map_err(|e| bad(e.to_string()))?;
            v = to_json(&variant.apply(current));
            continue;
        }
        let mut slot = &mut v;
        for part in key.split('.') {
            match slot.get_mut(part) {
                Some(s) if !part.is_empty() => slot = s,
                _ => {
                    let mut keys = Vec::new();
                    leaves(&with_optional(to_json(base)), "", &mut keys);
                    keys.push("variant".into());
                    keys.sort();
                    return Err(bad(format!(
                        "no mapper parameter `{key}`; known: {}",
                        keys.join(", ")
                    )));
                }
            }
        }
        if slot.is_object() {
            return Err(bad(format!(
                "`{key}` is a group of parameters; set one of its fields (`{key}.…`)"
            )));
        }
        let parsed = serde_json::from_str::<Value>(value);
        // A number or a switch given something else says so in words (serde would say
        // `invalid type: string "abc", expected usize`); `null` clears an optional field.
        // A whole-number field (its default serialises as an integer) given a fraction or a
        // negative number says so too (serde: `invalid type: floating point 12.0`).
        let optional = OPTIONAL
            .iter()
            .any(|(g, f)| key.split_once('.') == Some((*g, *f)));
        match (&*slot, &parsed) {
            (Value::Number(now), Ok(Value::Number(n))) if !now.is_f64() && !n.is_u64() => {
                let (kind, why) = if n.is_i64() {
                    ("a whole number, 0 or more", "")
                } else if !value.contains(['.', 'e', 'E']) {
                    ("a whole number", " (out of range)")
                } else {
                    ("a whole number", "")
                };
                return Err(bad(format!("`{key}` takes {kind}, not `{value}`{why}")));
            }
            (Value::Number(now), Ok(Value::Null)) if !optional => {
                return Err(bad(format!("`{key}` takes {}, not `{value}`", number(now))));
            }
            (Value::Number(_), Ok(Value::Number(_) | Value::Null))
            | (Value::Bool(_), Ok(Value::Bool(_)))
            | (Value::Null | Value::String(_), _) => {}
            (Value::Number(now), _) => {
                let range = match &parsed {
                    Err(e) if e.to_string().contains("out of range") => " (out of range)",
                    _ => "",
                };
                return Err(bad(format!(
                    "`{key}` takes {}, not `{value}`{range}",
                    number(now)
                )));
            }
            _ => return Err(bad(format!("`{key}` takes true or false, not `{value}`"))),
        }
        *slot = match parsed {
            // A named choice (`eta`, `dof`, `bpa`) given `null`, a number or a switch is a name
            // that is not one of its choices, as serde then says (not `invalid type: null`).
            Ok(p) if !slot.is_string() || p.is_string() => p,
            _ => Value::String(value.to_owned()),
        };
    }
    let params: MapperParams = serde_json::from_value(v).map_err(|e| OverrideError {
        given: overrides.join(" "),
        reason: e.to_string(),
    })?;
    params.validate().map_err(|e| OverrideError {
        given: overrides.join(" "),
        reason: e.to_string(),
    })?;
    Ok(params)
}

/// What a number field whose value is now `now` takes, in words: a whole-number field's default
/// serialises as an integer.
fn number(now: &serde_json::Number) -> &'static str {
    if now.is_f64() {
        "a number"
    } else {
        "a whole number"
    }
}

/// `key = value` for each leaf of `params` whose dotted path `keep` accepts, sorted by path
/// (for the one line under a table that says which settings it ran with).
#[must_use]
pub fn settings(params: &MapperParams, keep: impl Fn(&str) -> bool) -> Vec<String> {
    leaf_settings(params, |k, _| keep(k))
}

/// [`settings`], `keep` also told whether the leaf differs from `MapperParams::default()`.
fn leaf_settings(params: &MapperParams, keep: impl Fn(&str, bool) -> bool) -> Vec<String> {
    let v = to_json(params);
    let default = to_json(&MapperParams::default());
    let at = |v: &'_ Value, k: &str| k.split('.').try_fold(v, |v, p| v.get(p)).cloned();
    let mut keys = Vec::new();
    leaves(&v, "", &mut keys);
    keys.into_iter()
        .filter_map(|k| {
            let value = at(&v, &k)?;
            if !keep(&k, Some(&value) != at(&default, &k).as_ref()) {
                return None;
            }
            let shown = match value {
                Value::String(s) => s,
                other => other.to_string(),
            };
            Some(format!("{k} = {shown}"))
        })
        .collect()
}

/// [`settings`] of the fields a scenario's `mapper` section (with any overrides) gives, by their
/// top-level names `fields` ([`crate::scenario::Scenario::mapper_fields`]): a top-level value
/// always, a field of a group (`nth_lap.window`) where it differs from the default, since a
/// group is named whole; but every field of `odometry`, which, given, replaces the error model
/// derived from the noise, not the library's default (a field equal to that default would
/// otherwise read as still derived).
#[must_use]
pub fn given_settings(params: &MapperParams, fields: &[String]) -> Vec<String> {
    leaf_settings(params, |k, differs| {
        let (top, rest) = k.split_once('.').unwrap_or((k, ""));
        fields.iter().any(|f| f == top) && (rest.is_empty() || top == "odometry" || differs)
    })
}

/// `overrides` (`key=value`, each as [`apply_overrides`] took it to make `params`) in one
/// spelling and one order, for a folder named after the settings: one name per set of settings,
/// never one name for two. Each is `KEY=VALUE`, sorted by KEY: the key's alias resolved (`r*`
/// → `r_star`), the value the one `params` holds, so a number is spelt as its parsed value's
/// shortest round-trip form (`0.9990` → `0.999`, `9.99e-1` → `0.999`; a float's `.0` left out:
/// `2.0` → `2`), an enum by its name (`n_minus_1` → `n-minus-one`); `variant=NAME` keeps the
/// variant's name; a key that is no parameter, its value as given. Keys are distinct ([`apply_overrides`] refuses one given twice), and a
/// setting a later `variant` replaced shows the value the run used, so the order given does
/// not matter. An override without `=` (refused by [`apply_overrides`]) is left out.
#[must_use]
pub fn folder_settings(params: &MapperParams, overrides: &[String]) -> Vec<String> {
    let v = with_optional(to_json(params));
    let mut parts: Vec<(String, String)> = overrides
        .iter()
        .filter_map(|given| {
            let (key, value) = given.split_once('=')?;
            let key = resolve_key(key);
            let value = if key == "variant" {
                let value = value.trim();
                let value = VALUE_ALIASES
                    .iter()
                    .find(|(a, _)| *a == value)
                    .map_or(value, |(_, k)| k);
                crate::variant::Variant::parse(value)
                    .map_or_else(|_| value.to_owned(), |v| v.name().to_owned())
            } else {
                match key.split('.').try_fold(&v, |v, p| v.get(p)) {
                    Some(Value::String(s)) => s.clone(),
                    // serde_json writes a float in its shortest round-trip form, `2.0` for 2.
                    Some(Value::Number(n)) => {
                        let text = n.to_string();
                        match text.strip_suffix(".0") {
                            Some(whole) if n.is_f64() => whole.to_owned(),
                            _ => text,
                        }
                    }
                    Some(other) => other.to_string(),
                    // Not a parameter (refused by apply_overrides): as given.
                    None => value.trim().to_owned(),
                }
            };
            Some((key.to_owned(), value))
        })
        .collect();
    parts.sort();
    parts.into_iter().map(|(k, v)| format!("{k}={v}")).collect()
}

/// [`settings`] of the leaves that differ from the defaults (`MapperParams::default()`), all
/// but those `skip` names (dotted paths, or a group's name for all of its fields).
#[must_use]
pub fn non_default_settings(params: &MapperParams, skip: &[&str]) -> Vec<String> {
    leaf_settings(params, |k, differs| {
        let skipped = skip
            .iter()
            .any(|s| k == *s || k.strip_prefix(s).is_some_and(|r| r.starts_with('.')));
        differs && !skipped
    })
}
