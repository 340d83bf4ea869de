//! Every scenario parameter documented from its declaration: plain text,
//! Markdown (docs/PARAMETERS.md) and the JSON Schema.

use super::*;
use crate::params::ParamInfo;

/// Every table of scenario parameters with the path prefix of its fields
/// (`[]` for entries of a list), in the order of a scenario file. The
/// declarations ([`crate::declare_params!`]) are the one source of the
/// checks, `flockform params`, docs/PARAMETERS.md and the JSON Schema.
pub fn param_tables() -> Vec<(String, &'static [ParamInfo])> {
    let mut out: Vec<(String, &'static [ParamInfo])> = [
        ("", Scenario::PARAMS),
        ("world.", WorldFields::PARAMS),
        ("world.obstacles[].", ObstacleFields::PARAMS),
        ("start.", PoseSpec::PARAMS),
        ("goal.", GoalSpec::PARAMS),
        ("formation.", FormationSpec::PARAMS),
        ("jitter.", JitterSpec::PARAMS),
        ("robot.", crate::robot::RobotParams::PARAMS),
        ("planner.", crate::planner::PlannerParams::PARAMS),
    ]
    .into_iter()
    .map(|(p, t)| (p.to_string(), t))
    .collect();
    // `[method]` and, from their declarations, every method's tables.
    MethodSpec::tables("method.", &mut out);
    out.push(("guidance.".into(), crate::guidance::GuidanceParams::PARAMS));
    out.push(("groups[].".into(), GroupSpec::PARAMS));
    out
}

/// The TOML table a prefix names (`method.mdrrf.` → `[method.mdrrf]`,
/// `` → the top level).
fn table_title(prefix: &str) -> String {
    let t = prefix.trim_end_matches('.');
    if t.is_empty() {
        "top level".into()
    } else if let Some(list) = t.strip_suffix("[]") {
        format!("[[{list}]]")
    } else {
        format!("[{t}]")
    }
}

/// Every scenario parameter as plain text (`flockform params`): per
/// table, each field with its kind, unit, default, valid range and doc.
pub fn parameters_text() -> String {
    let mut out = String::new();
    for (prefix, table) in param_tables() {
        out.push_str(&format!("{}\n", table_title(&prefix)));
        for p in table {
            let mut line = format!("  {:<22} {}", p.name, p.kind());
            if let Some(r) = &p.range {
                line.push_str(&format!(", {}, range {}", p.unit, r.text()));
            }
            line.push_str(&format!(", default {}", p.default_shown()));
            out.push_str(&line);
            out.push('\n');
            out.push_str(&format!("      {}\n", p.doc_text()));
        }
        out.push('\n');
    }
    out
}

/// docs/PARAMETERS.md: every scenario parameter and the measures'
/// settings ([`crate::metrics::MetricsParams`]) in Markdown tables, from
/// the declarations.
pub fn parameters_markdown() -> String {
    fn cell(s: &str) -> String {
        s.replace('|', "\\|")
    }
    fn section(out: &mut String, title: &str, table: &[ParamInfo]) {
        out.push_str(&format!("## {title}\n\n"));
        out.push_str("| key | kind | unit | default | valid range | meaning |\n");
        out.push_str("|---|---|---|---|---|---|\n");
        for p in table {
            let range = p.range.map_or("—".to_string(), |r| r.text());
            let unit = if p.unit.is_empty() { "—" } else { p.unit };
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                p.name,
                p.kind(),
                cell(unit),
                cell(&p.default_shown()),
                cell(&range),
                cell(&p.doc_text())
            ));
        }
        out.push('\n');
    }
    let mut out = String::from(
        "# Scenario parameters\n\n\
         Generated from the parameter declarations (`crate::params`): the same \
         declarations give the validator's range checks, `flockform params` and the \
         JSON Schema (docs/scenario.schema.json). Do not edit by hand: run \
         `cargo run --release -- params --markdown > docs/PARAMETERS.md` \
         (a test checks that this file is current).\n\n\
         Ranges: `[a, b]` includes both ends, `(a, b]` excludes a, `[a, b)` excludes b; \
         `4–1024` is a range of whole numbers; `0 or [0.5, 10]` admits 0 besides the range. \
         Unit `1` is dimensionless. Rules between fields (sensing zone larger than \
         the body, agent speed at least the formation speed, one step within the \
         sensing reach, the formation fitting its start, start and goal connected) \
         are checked too; `flockform validate` reports them.\n\n",
    );
    for (prefix, table) in param_tables() {
        section(&mut out, &table_title(&prefix), table);
    }
    section(
        &mut out,
        "Measures (library setting `metrics::MetricsParams`; not in scenario files)",
        crate::metrics::MetricsParams::PARAMS,
    );
    out
}

/// The JSON Schema (draft 2020-12) of scenario files, generated from the
/// scenario types: every field with its doc comment (unit, default and
/// valid range) as its description. Editors use it for completion and to
/// check a file as it is typed; `flockform validate` remains the full check
/// (cross-field rules, geometry, routes). Printed by `flockform schema`
/// and kept in `docs/scenario.schema.json`.
pub fn json_schema_text() -> String {
    let mut schema = schemars::schema_for!(Scenario).to_value();
    polish(&mut schema);
    let mut text = serde_json::to_string_pretty(&schema).unwrap_or_default();
    text.push('\n');
    text
}

/// What schemars makes, made better for editors (which report the first
/// failing keyword: a `oneOf` or `anyOf` that fails hides which key was
/// wrong):
///
/// - an optional table (`anyOf` the table and `null`; TOML has no null)
///   is the table itself;
/// - a choice of strings (`oneOf` of `const`s) is one `enum`, its
///   variants' descriptions joined into the field's;
/// - an obstacle is an object whose `kind` selects its fields by
///   `if`/`then`, so a misspelt key is named for the kind written, and its
///   numbers carry the ranges of their declarations (`ObstacleFields`);
/// - `method.name` is an `enum` of the registry's names;
/// - descriptions are plain text: no rustdoc links, lines joined.
fn polish(schema: &mut serde_json::Value) {
    use serde_json::{Value, json};
    walk(schema, &mut |v| {
        let Some(obj) = v.as_object_mut() else {
            return;
        };
        if let Some(Value::Array(alts)) = obj.get("anyOf")
            && alts.len() == 2
            && alts[1] == json!({"type": "null"})
        {
            let table = alts[0].clone();
            obj.remove("anyOf");
            if let Value::Object(t) = table {
                obj.extend(t);
            }
        }
        let strings: Option<Vec<(String, String)>> = match obj.get("oneOf") {
            Some(Value::Array(alts)) => alts
                .iter()
                .map(|a| {
                    let c = a.get("const")?.as_str()?.to_string();
                    let d = a.get("description").and_then(Value::as_str);
                    Some((c, d.unwrap_or_default().to_string()))
                })
                .collect(),
            _ => None,
        };
        if let Some(strings) = strings {
            obj.remove("oneOf");
            obj.insert("type".into(), json!("string"));
            obj.insert(
                "enum".into(),
                strings.iter().map(|(c, _)| json!(c)).collect(),
            );
            let doc: Vec<String> = strings
                .iter()
                .map(|(c, d)| format!("\"{c}\": {}", d.trim_end_matches('.')))
                .collect();
            let head = obj.get("description").and_then(Value::as_str);
            let text = match head {
                Some(h) => format!("{h} {}.", doc.join("; ")),
                None => format!("{}.", doc.join("; ")),
            };
            obj.insert("description".into(), json!(text));
        }
    });
    if let Some(obstacle) = schema.pointer_mut("/$defs/ObstacleSpec") {
        obstacle_by_kind(obstacle);
    }
    if let Some(name) = schema.pointer_mut("/$defs/MethodSpec/properties/name") {
        name["enum"] = json!(crate::methods::method_names());
    }
    walk(schema, &mut |v| {
        if let Some(Value::String(d)) = v.get_mut("description") {
            *d = plain_text(d);
        }
    });
}

/// Calls `f` on `v` and every value inside it, outermost first.
fn walk(v: &mut serde_json::Value, f: &mut dyn FnMut(&mut serde_json::Value)) {
    f(v);
    match v {
        serde_json::Value::Object(m) => m.values_mut().for_each(|x| walk(x, f)),
        serde_json::Value::Array(a) => a.iter_mut().for_each(|x| walk(x, f)),
        _ => {}
    }
}

/// The obstacle's `oneOf` of tagged variants as `if kind = K then
/// (K's fields)`, each number with its declared range.
fn obstacle_by_kind(obstacle: &mut serde_json::Value) {
    use serde_json::{Value, json};
    let Some(Value::Array(variants)) = obstacle.get("oneOf").cloned() else {
        return;
    };
    let mut kinds = Vec::new();
    let mut rules = Vec::new();
    for mut v in variants {
        let Some(kind) = v.pointer("/properties/kind/const").cloned() else {
            continue;
        };
        let min_points = match kind.as_str() {
            Some("polygon") => 3,
            _ => 2,
        };
        if let Some(Value::Object(props)) = v.get_mut("properties") {
            for (key, field) in props.iter_mut() {
                if key == "points" {
                    field["minItems"] = json!(min_points);
                }
                if let Some(p) = ObstacleFields::PARAMS.iter().find(|p| p.name == key)
                    && let Some(range) = &p.range
                {
                    let mut s = schemars::Schema::try_from(field.clone()).unwrap_or_default();
                    crate::params::schema_range(&mut s, range);
                    *field = s.to_value();
                    let doc = format!(
                        "{} Unit: {}. Default {}; range {}.",
                        p.doc_text(),
                        p.unit,
                        p.default_shown(),
                        range.text()
                    );
                    field["description"] = json!(doc);
                }
            }
        }
        let description = v.get("description").cloned();
        if let Some(o) = v.as_object_mut() {
            o.remove("description");
        }
        rules.push(json!({
            "if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]},
            "then": v,
        }));
        let mut k = json!({"const": kind});
        if let Some(d) = description {
            k["description"] = d;
        }
        kinds.push(k);
    }
    let names: Vec<Value> = kinds.iter().map(|k| k["const"].clone()).collect();
    let doc: Vec<String> = kinds
        .iter()
        .map(|k| {
            format!(
                "{}: {}",
                k["const"],
                k["description"].as_str().unwrap_or_default()
            )
        })
        .collect();
    let head = obstacle["description"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    *obstacle = json!({
        "description": format!("{head} {}", doc.join(" ")),
        "type": "object",
        "properties": {"kind": {"type": "string", "enum": names}},
        "required": ["kind"],
        "allOf": rules,
    });
}

/// A doc comment as plain text: rustdoc links `[`x`]` as `x`, single line
/// breaks as spaces (paragraphs kept).
fn plain_text(doc: &str) -> String {
    let mut s = doc.replace("[`", "`").replace("`]", "`");
    s = s
        .split("\n\n")
        .map(|para| {
            para.split('\n')
                .map(str::trim)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n\n");
    s
}
