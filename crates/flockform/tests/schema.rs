//! The scenario JSON Schema (issue 12, point 4): generated from the types,
//! kept in docs/scenario.schema.json, and describing what users write.

use std::path::Path;

fn checked_in() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario.schema.json");
    std::fs::read_to_string(p).expect("docs/scenario.schema.json exists")
}

#[test]
fn checked_in_schema_is_the_generated_one() {
    assert!(
        checked_in() == flockform::scenario::json_schema_text(),
        "docs/scenario.schema.json is out of date: run `cargo run --release -- schema > docs/scenario.schema.json`"
    );
}

/// Resolves `{"$ref": "#/$defs/X"}` against the schema's definitions.
fn resolve<'a>(root: &'a serde_json::Value, v: &'a serde_json::Value) -> &'a serde_json::Value {
    match v.get("$ref").and_then(|r| r.as_str()) {
        Some(r) => {
            let name = r.trim_start_matches("#/$defs/");
            &root["$defs"][name]
        }
        None => v,
    }
}

#[test]
fn schema_fields_carry_units_defaults_and_ranges_and_cover_every_builtin() {
    let root: serde_json::Value = serde_json::from_str(&checked_in()).unwrap();
    let props = &root["properties"];
    let dt = props["dt"]["description"].as_str().unwrap();
    assert!(
        dt.contains("s.") && dt.contains("Default 0.05") && dt.contains("range"),
        "{dt}"
    );
    assert_eq!(props["dt"]["default"], 0.05);
    // Nested tables are described too: robot and method parameters.
    let robot = resolve(&root, &props["robot"]);
    let omega = robot["properties"]["omega_max"]["description"]
        .as_str()
        .unwrap();
    assert!(
        omega.contains("rad/s") && omega.contains("range"),
        "{omega}"
    );
    // Every key of every built-in scenario, at the top level and in
    // [world], [method] and [robot], is a property of the schema.
    for name in [
        "corridor",
        "open-field",
        "hairpin",
        "crossing",
        "tunnel",
        "u-gap",
        "swarm",
    ] {
        let (sc, _) = flockform::scenario::load(name).unwrap();
        let v: toml::Value = toml::from_str(&sc.to_toml()).unwrap();
        for (k, sub) in v.as_table().unwrap() {
            assert!(props.get(k).is_some(), "{name}: `{k}` not in the schema");
            if let (Some(t), true) = (
                sub.as_table(),
                ["world", "method", "robot"].contains(&k.as_str()),
            ) {
                let def = resolve(&root, &props[k]);
                let def = def
                    .get("anyOf")
                    .and_then(|a| a.as_array())
                    .map_or(def, |a| resolve(&root, &a[0]));
                for kk in t.keys() {
                    assert!(
                        def["properties"].get(kk).is_some(),
                        "{name}: `{k}.{kk}` not in the schema"
                    );
                }
            }
        }
    }
}
