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
    let schema = schemars::schema_for!(Scenario);
    let mut text = serde_json::to_string_pretty(&schema).unwrap_or_default();
    text.push('\n');
    text
}
