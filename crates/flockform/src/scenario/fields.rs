//! Setting any scenario field by its dotted path (`planner.t_h`,
//! `world.obstacles[2].radius`): what sweeps' axes and `--set` use.

use super::locate::{Seg, parse_path};
use super::*;
use std::path::Path;

impl Scenario {
    /// The scenario with each `(path, value)` set, in order, then parsed and
    /// checked again like a file ([`parse_at`]): an unknown key, a value of
    /// the wrong type or out of range is a [`ScenarioError::Invalid`] naming
    /// `LABEL (with PATH = VALUE)`. Paths are dotted keys with `[i]` for an
    /// array element (`groups[1].agents`); missing tables are created, an
    /// array index must exist. A relative `[world] map` is read relative to
    /// `base`. No fields: the scenario unchanged.
    pub fn set_fields(
        &self,
        fields: &[(String, toml::Value)],
        label: &str,
        base: Option<&Path>,
    ) -> Result<Scenario, ScenarioError> {
        if fields.is_empty() {
            return Ok(self.clone());
        }
        let what = fields
            .iter()
            .map(|(p, v)| format!("{p} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        let label = format!("{label} (with {what})");
        let invalid = |path: &str, message: String, hint: &str| ScenarioError::Invalid {
            file: label.clone(),
            problems: vec![Problem {
                path: path.into(),
                line: None,
                message,
                hint: hint.into(),
            }],
        };
        let mut doc = match toml::Value::try_from(self) {
            Ok(toml::Value::Table(t)) => t,
            _ => return Err(invalid("", "cannot be written as TOML".into(), "")),
        };
        for (path, value) in fields {
            set_path(&mut doc, path, value.clone())
                .map_err(|m| invalid(path, m, "see `flockform params` for every field"))?;
        }
        let text = toml::to_string(&doc)
            .map_err(|e| invalid("", format!("cannot be written as TOML: {e}"), ""))?;
        parse_at(&text, &label, base)
    }
}

/// Sets `path` in `doc` to `value`, creating missing tables.
fn set_path(doc: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let segs = parse_path(path);
    let Some((last, init)) = segs.split_last() else {
        return Err("is not a field path".into());
    };
    let mut here = Here::Table(doc);
    for seg in init {
        here = here.child(seg)?;
    }
    here.set(last, value)
}

/// Where a path walk stands: in a table or an array.
enum Here<'a> {
    Table(&'a mut toml::Table),
    Array(&'a mut Vec<toml::Value>),
}

impl<'a> Here<'a> {
    fn child(self, seg: &Seg) -> Result<Here<'a>, String> {
        let v = match (self, seg) {
            (Here::Table(t), Seg::Key(k)) => t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Here::Array(a), Seg::Index(i)) => {
                let n = a.len();
                a.get_mut(*i)
                    .ok_or_else(|| format!("index [{i}] is past the end ({n} elements)"))?
            }
            (Here::Table(_), Seg::Index(i)) => {
                return Err(format!("there is no array here to index with [{i}]"));
            }
            (Here::Array(_), Seg::Key(k)) => return Err(format!("`{k}` is a key of an array")),
        };
        match v {
            toml::Value::Table(t) => Ok(Here::Table(t)),
            toml::Value::Array(a) => Ok(Here::Array(a)),
            other => Err(format!("goes inside `{other}`, which is not a table")),
        }
    }

    fn set(self, seg: &Seg, value: toml::Value) -> Result<(), String> {
        match (self, seg) {
            (Here::Table(t), Seg::Key(k)) => {
                t.insert(k.clone(), value);
                Ok(())
            }
            (Here::Array(a), Seg::Index(i)) => {
                let n = a.len();
                *a.get_mut(*i)
                    .ok_or_else(|| format!("index [{i}] is past the end ({n} elements)"))? = value;
                Ok(())
            }
            (Here::Table(_), Seg::Index(i)) => {
                Err(format!("there is no array here to index with [{i}]"))
            }
            (Here::Array(_), Seg::Key(k)) => Err(format!("`{k}` is a key of an array")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tunnel() -> Scenario {
        load("tunnel").unwrap().0
    }

    #[test]
    fn a_dotted_field_is_set_and_the_rest_kept() {
        let sc = tunnel();
        let set = sc
            .set_fields(
                &[("planner.t_h".into(), toml::Value::Float(2.5))],
                "t",
                None,
            )
            .unwrap();
        assert_eq!(set.planner.t_h, 2.5);
        assert_ne!(sc.planner.t_h, 2.5);
        let mut back = set.clone();
        back.planner.t_h = sc.planner.t_h;
        assert_eq!(back, sc);
    }

    #[test]
    fn an_unknown_field_or_a_bad_value_is_refused_naming_it() {
        let sc = tunnel();
        let e = sc
            .set_fields(
                &[("planner.t_hh".into(), toml::Value::Float(2.0))],
                "t",
                None,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("t_hh"), "{e}");
        let e = sc
            .set_fields(
                &[("planner.t_h".into(), toml::Value::String("x".into()))],
                "t",
                None,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("planner.t_h = \"x\""), "{e}");
        let e = sc
            .set_fields(
                &[("groups[3].agents".into(), toml::Value::Integer(2))],
                "t",
                None,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("no array here to index with [3]"), "{e}");
        let crossing = load("crossing").unwrap().0;
        let set = |path: &str, n: i64| {
            crossing.set_fields(&[(path.into(), toml::Value::Integer(n))], "t", None)
        };
        let e = set("groups[7].agents", 2).unwrap_err().to_string();
        assert!(e.contains("past the end"), "{e}");
        assert_eq!(
            set("groups[1].agents", 3).unwrap().groups[1].agents,
            Some(3)
        );
    }
}
