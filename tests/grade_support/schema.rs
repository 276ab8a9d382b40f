//! A validator for the subset of JSON Schema (2020-12) that `gradescope/results.schema.json`
//! uses: `type` (a name or a list), `enum`, `required`, `properties`, `additionalProperties:
//! false`, `items`, `minimum`, `minLength` and local `$ref`s (`#/$defs/NAME`). A keyword outside
//! this subset is an error, so the schema cannot silently say more than is checked.

use serde_json::Value;
use std::path::PathBuf;

const KNOWN: [&str; 14] = [
    "$schema",
    "$id",
    "$defs",
    "$ref",
    "title",
    "description",
    "type",
    "enum",
    "required",
    "properties",
    "additionalProperties",
    "items",
    "minimum",
    "minLength",
];

/// The schema of Gradescope's results.json, from the repository.
pub fn results_schema() -> Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("gradescope/results.schema.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn type_ok(t: &str, v: &Value) -> bool {
    match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        other => panic!("schema: unknown type {other}"),
    }
}

/// Every way `v` breaks `schema` (with `root` for `$ref`s), as "path: problem".
pub fn errors(root: &Value, schema: &Value, v: &Value, at: &str, out: &mut Vec<String>) {
    let s = schema.as_object().expect("a schema is an object");
    for k in s.keys() {
        assert!(
            KNOWN.contains(&k.as_str()),
            "schema keyword outside the subset: {k}"
        );
    }
    if let Some(r) = s.get("$ref") {
        let name = r
            .as_str()
            .and_then(|r| r.strip_prefix("#/$defs/"))
            .expect("only local $defs refs");
        errors(root, &root["$defs"][name], v, at, out);
    }
    if let Some(t) = s.get("type") {
        let ok = match t {
            Value::String(t) => type_ok(t, v),
            Value::Array(ts) => ts.iter().any(|t| type_ok(t.as_str().unwrap(), v)),
            _ => panic!("schema: bad type"),
        };
        if !ok {
            out.push(format!("{at}: {v} is not of type {t}"));
            return;
        }
    }
    if let Some(e) = s.get("enum")
        && !e.as_array().unwrap().contains(v)
    {
        out.push(format!("{at}: {v} is not one of {e}"));
    }
    if let (Some(m), Some(x)) = (s.get("minimum"), v.as_f64())
        && x < m.as_f64().unwrap()
    {
        out.push(format!("{at}: {x} < minimum {m}"));
    }
    if let (Some(m), Some(x)) = (s.get("minLength"), v.as_str())
        && (x.chars().count() as u64) < m.as_u64().unwrap()
    {
        out.push(format!("{at}: \"{x}\" shorter than {m}"));
    }
    if let Some(obj) = v.as_object() {
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap();
            if !obj.contains_key(r) {
                out.push(format!("{at}: missing required {r}"));
            }
        }
        let props = s.get("properties").and_then(Value::as_object);
        for (k, x) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(ps) => errors(root, ps, x, &format!("{at}.{k}"), out),
                None if s.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    out.push(format!("{at}: {k} is not a documented field"))
                }
                None => {}
            }
        }
    }
    if let (Some(items), Some(arr)) = (s.get("items"), v.as_array()) {
        for (i, x) in arr.iter().enumerate() {
            errors(root, items, x, &format!("{at}[{i}]"), out);
        }
    }
}

/// Panics unless `r` is a valid results.json: the schema, and what the schema cannot say (a
/// test's score within its maximum, its status "passed" exactly when it has every point, the
/// total the sum of the tests).
pub fn validate_results(r: &Value, who: &str) {
    let schema = results_schema();
    let mut out = Vec::new();
    errors(&schema, &schema, r, "$", &mut out);
    assert!(
        out.is_empty(),
        "{who}: results.json breaks the schema:\n{}\n{r:#}",
        out.join("\n")
    );
    let mut sum = 0.0;
    for t in r["tests"].as_array().unwrap() {
        let (s, m) = (
            t["score"].as_f64().unwrap(),
            t["max_score"].as_f64().unwrap(),
        );
        assert!(s <= m, "{who}: score {s} of {m}");
        assert_eq!(
            t["status"] == "passed",
            s >= m,
            "{who}: status vs score in {t}"
        );
        sum += s;
    }
    assert_eq!(r["score"].as_f64().unwrap(), sum, "{who}: total");
}

#[test]
fn the_validator_rejects_what_the_schema_forbids() {
    let ok = serde_json::json!({"score": 1.0, "output": "", "tests": [
        {"name": "a", "score": 1.0, "max_score": 1.0, "status": "passed", "output": "",
         "visibility": "visible"}]});
    validate_results(&ok, "ok");
    let schema = results_schema();
    for (bad, why) in [
        (
            serde_json::json!({"score": 1, "output": "", "tests": [], "max_score": 3}),
            "documented",
        ),
        (
            serde_json::json!({"score": "1", "output": "", "tests": []}),
            "type",
        ),
        (serde_json::json!({"output": "", "tests": []}), "required"),
        (
            serde_json::json!({"score": 0, "output": "", "tests": [{"name": "a", "score": 0,
            "max_score": 1, "status": "error", "output": "", "visibility": "visible"}]}),
            "one of",
        ),
        (
            serde_json::json!({"score": 0, "output": "", "tests": [{"name": "a", "score": 0,
            "max_score": 1, "status": "failed", "output": "", "visibility": "secret"}]}),
            "one of",
        ),
        (
            serde_json::json!({"score": 0, "output": "", "tests": [],
            "leaderboard": [{"name": "x", "value": 1, "order": "up"}]}),
            "one of",
        ),
    ] {
        let mut out = Vec::new();
        errors(&schema, &schema, &bad, "$", &mut out);
        assert!(out.iter().any(|e| e.contains(why)), "{bad}: {out:?}");
    }
}
