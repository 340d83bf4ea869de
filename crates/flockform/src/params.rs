//! Parameters declared once.
//!
//! [`declare_params!`] turns one list — per field its name, type, default,
//! unit, valid range (each end open or closed) and doc — into the struct
//! (serde, JSON Schema with the range as `minimum` / `exclusiveMinimum` /
//! `maximum` / `exclusiveMaximum`), its doc comments (the unit, default and
//! range written from the same values), its [`Default`], a table of
//! [`ParamInfo`] (for `flockform params` and docs/PARAMETERS.md) and the
//! range checks ([`Params::check`]). The scenario validator calls the
//! checks; only rules between fields stay hand-written.
//!
//! A field is written
//!
//! ```text
//! /// Doc lines.
//! [serde(…)]                                  // optional field attributes
//! name: Type = default => "default in words", // `=> …` optional; no `= …`: required
//!     unit "m", gt 0, le 10;                  // numbers: unit and range
//! ```
//!
//! with the lower end `ge LO` (closed, `[`) or `gt LO` (open, `(`), the upper
//! end `le HI`, `lt HI` or `inf` (unbounded), and optionally `, or V` for one
//! value admitted outside the range (e.g. 0 for "off"). Fields without
//! `unit …` (bools, enums, lists, nested tables) have no range and carry
//! their documentation in their doc lines. A nested table written `@table
//! name: OtherParams = …;` is checked with its own ranges and listed
//! after its parent ([`Params::tables`]): declaring the field is all it
//! takes for its checks and docs.

/// One problem found in a scenario file (a range check's finding, or any
/// other rule the scenario validator checks).
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Dotted key path, e.g. `world.obstacles[2].radius` (empty for the whole file).
    pub path: String,
    /// 1-based line and column of the offending value, when known.
    pub line: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

/// The valid range of a numeric parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Whether the lower end itself is excluded.
    pub lo_open: bool,
    /// Upper end (`f64::INFINITY`: unbounded).
    pub hi: f64,
    /// Whether the upper end itself is excluded.
    pub hi_open: bool,
    /// One value admitted outside the range (e.g. 0 for "off").
    pub also: Option<f64>,
    /// Whole numbers only.
    pub integer: bool,
}

impl Range {
    /// Whether `x` is valid (finite and inside, or the extra value).
    pub fn contains(&self, x: f64) -> bool {
        if self.also == Some(x) {
            return true;
        }
        x.is_finite()
            && (if self.lo_open {
                x > self.lo
            } else {
                x >= self.lo
            })
            && (if self.hi_open {
                x < self.hi
            } else {
                x <= self.hi
            })
    }

    /// The range as people write it: `(0, 10]`, `[0, 1)`, `[1, ∞)`, and
    /// whole-number ranges as `4–1024` or `1 or more`; an extra value
    /// first (`0 or [0.5, 10]`).
    pub fn text(&self) -> String {
        let body = if self.integer && !self.lo_open && !self.hi_open {
            if self.hi.is_infinite() {
                format!("{} or more", self.lo)
            } else {
                format!("{}–{}", self.lo, self.hi)
            }
        } else {
            let l = if self.lo_open { "(" } else { "[" };
            let h = if self.hi_open { ")" } else { "]" };
            let hi = if self.hi.is_infinite() {
                "∞".to_string()
            } else {
                self.hi.to_string()
            };
            format!("{l}{}, {hi}{h}", self.lo)
        };
        match self.also {
            Some(v) => format!("{v} or {body}"),
            None => body,
        }
    }
}

/// One declared parameter, as [`declare_params!`] records it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamInfo {
    /// Field name, as the file spells it.
    pub name: &'static str,
    /// Rust type as declared (`Real`, `usize`, `Option<Real>`, …).
    pub ty: &'static str,
    /// Doc lines as written (each with its leading space).
    pub doc: &'static [&'static str],
    /// Unit ("m", "s", "1/s", "1" for dimensionless); empty for fields
    /// without a range.
    pub unit: &'static str,
    /// Default, as written in the declaration or in words; "required" for
    /// a field without one.
    pub default: &'static str,
    /// Valid range of a numeric field; `None` for the others.
    pub range: Option<Range>,
}

impl ParamInfo {
    /// The doc lines joined into one paragraph.
    pub fn doc_text(&self) -> String {
        self.doc
            .iter()
            .map(|l| l.trim())
            .collect::<Vec<_>>()
            .join(" ")
            .trim()
            .to_string()
    }

    /// What kind of value the field takes, in the user's words.
    pub fn kind(&self) -> &'static str {
        let t = self
            .ty
            .strip_prefix("Option<")
            .and_then(|t| t.strip_suffix('>'))
            .unwrap_or(self.ty);
        match t {
            "Real" | "f64" => "number",
            "usize" | "u32" | "u64" | "i64" => "whole number",
            "bool" => "true or false",
            "String" => "string",
            "[f64; 2]" | "[Real; 2]" => "point [x, y]",
            t if t.starts_with('[') => "array of numbers",
            t if t.starts_with("Vec<[") => "array of [x, y]",
            t if t.starts_with("Vec<") => "array of tables",
            t if t.ends_with("Params") || t.ends_with("Spec") => "table",
            _ => "name",
        }
    }

    /// The default as people read it: `"scenario"` for `"scenario".into()`,
    /// `none` for `None`, the serialized name of an enum value, "its
    /// table's defaults" for a nested table.
    pub fn default_shown(&self) -> String {
        let d = self.default;
        if d.ends_with("::default()") {
            "its table's defaults".into()
        } else if d == "Vec::new()" {
            "none ([])".into()
        } else if d == "String::new()" {
            "\"\"".into()
        } else if d == "None" {
            "none".into()
        } else if let Some(s) = d.strip_suffix(".into()") {
            s.into()
        } else if let Some((_, v)) = d.rsplit_once("::")
            && self.kind() == "name"
        {
            format!("\"{}\"", v.to_lowercase())
        } else {
            d.into()
        }
    }
}

/// A struct declared with [`declare_params!`].
pub trait Params {
    /// Every field, in declaration order.
    const PARAMS: &'static [ParamInfo];
    /// Checks every numeric field against its declared range, and every
    /// nested table marked `@table` with its own checks; each problem has
    /// path `prefix` + field name (+ `[k]` for an array element; nested
    /// tables add `field.`).
    fn check(&self, prefix: &str, out: &mut Vec<Problem>);
    /// This table (under `prefix`) and, depth first, every nested table
    /// marked `@table`, each under `prefix` + `field.`: the list
    /// `flockform params` and docs/PARAMETERS.md are written from.
    fn tables(prefix: &str, out: &mut Vec<(String, &'static [ParamInfo])>);
}

/// The declared field `name` of `table`.
///
/// # Panics
/// When `table` has no such field (a programming error, caught by tests).
pub fn param(table: &'static [ParamInfo], name: &str) -> &'static ParamInfo {
    table
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no parameter `{name}`"))
}

/// Numeric values a field holds (one, none for `None`, or an array's).
pub trait Numbers {
    /// Whole numbers only.
    const INTEGER: bool;
    /// Calls `f` with (array index, value) for every number held.
    fn each(&self, f: &mut dyn FnMut(Option<usize>, f64));
}

macro_rules! numbers_scalar {
    ($($t:ty: $int:expr),*) => {$(
        impl Numbers for $t {
            const INTEGER: bool = $int;
            fn each(&self, f: &mut dyn FnMut(Option<usize>, f64)) {
                f(None, *self as f64)
            }
        }
    )*};
}
numbers_scalar!(f64: false, usize: true, u32: true, u64: true, i64: true);

impl<T: Numbers> Numbers for Option<T> {
    const INTEGER: bool = T::INTEGER;
    fn each(&self, f: &mut dyn FnMut(Option<usize>, f64)) {
        if let Some(v) = self {
            v.each(f)
        }
    }
}

impl<T: Numbers, const N: usize> Numbers for [T; N] {
    const INTEGER: bool = T::INTEGER;
    fn each(&self, f: &mut dyn FnMut(Option<usize>, f64)) {
        for (k, v) in self.iter().enumerate() {
            v.each(&mut |_, x| f(Some(k), x));
        }
    }
}

/// Checks one value at `path` against `range`: a problem when it is not
/// finite or outside (message "X is out of range", the range in the hint).
pub fn check_value(path: String, x: f64, range: &Range, out: &mut Vec<Problem>) -> bool {
    if range.contains(x) {
        return true;
    }
    let (message, hint) = if !x.is_finite() {
        (
            format!("must be a finite number, got {x}"),
            format!(
                "write a plain number such as 1.0 (valid range is {})",
                range.text()
            ),
        )
    } else {
        (
            format!("{x} is out of range"),
            format!("valid range is {}", range.text()),
        )
    };
    out.push(Problem {
        path,
        line: None,
        message,
        hint,
    });
    false
}

/// Checks every number of `v` (field `name` under `prefix`) against `range`.
pub fn check_field<T: Numbers + ?Sized>(
    prefix: &str,
    name: &str,
    v: &T,
    range: &Range,
    out: &mut Vec<Problem>,
) {
    v.each(&mut |k, x| {
        let path = match k {
            Some(k) => format!("{prefix}{name}[{k}]"),
            None => format!("{prefix}{name}"),
        };
        check_value(path, x, range, out);
    });
}

/// A schemars transform putting a [`Range`] into a field's schema
/// ([`schema_range`]).
pub struct SchemaRange(pub Range);

impl schemars::transform::Transform for SchemaRange {
    fn transform(&mut self, schema: &mut schemars::Schema) {
        schema_range(schema, &self.0)
    }
}

/// Puts `range` into a field's JSON Schema: `minimum` or
/// `exclusiveMinimum`, `maximum` or `exclusiveMaximum` (on the items of an
/// array); a range with an extra value becomes `anyOf` the value and the
/// range.
pub fn schema_range(schema: &mut schemars::Schema, range: &Range) {
    use serde_json::{Map, Value, json};
    let mut bounds = Map::new();
    let (lo_key, hi_key) = (
        if range.lo_open {
            "exclusiveMinimum"
        } else {
            "minimum"
        },
        if range.hi_open {
            "exclusiveMaximum"
        } else {
            "maximum"
        },
    );
    let num = |x: f64| {
        if range.integer || x.fract() == 0.0 && x.abs() < 1e15 {
            json!(x as i64)
        } else {
            json!(x)
        }
    };
    if range.lo.is_finite() {
        bounds.insert(lo_key.into(), num(range.lo));
    }
    if range.hi.is_finite() {
        bounds.insert(hi_key.into(), num(range.hi));
    }
    let target = match schema.get("type") {
        Some(Value::String(t)) if t == "array" => "items",
        _ => "",
    };
    let Some(obj) = schema.as_object_mut() else {
        return;
    };
    let obj = if target.is_empty() {
        obj
    } else {
        match obj.get_mut(target).and_then(Value::as_object_mut) {
            Some(o) => o,
            None => return,
        }
    };
    obj.remove("minimum");
    obj.remove("maximum");
    match range.also {
        Some(v) => {
            obj.insert(
                "anyOf".into(),
                json!([{ "const": num(v) }, Value::Object(bounds)]),
            );
        }
        None => obj.extend(bounds),
    }
}

/// The text of a lower end in a doc comment: `[0` or `(0`.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_lo_text {
    (ge $lo:expr) => {
        concat!("[", stringify!($lo))
    };
    (gt $lo:expr) => {
        concat!("(", stringify!($lo))
    };
}

/// The text of an upper end in a doc comment: `10]`, `1)` or `∞)`.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_hi_text {
    (le $hi:expr) => {
        concat!(stringify!($hi), "]")
    };
    (lt $hi:expr) => {
        concat!(stringify!($hi), ")")
    };
    (inf) => {
        "∞)"
    };
}

/// A [`Range`] value from the declared ends.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_range {
    ($ty:ty; $lok:ident $lo:expr, $hik:ident $($hi:expr)? ; $($also:expr)?) => {
        $crate::params::Range {
            lo: $lo as f64,
            lo_open: $crate::__param_open!($lok),
            hi: $crate::__param_hi!($hik $($hi)?),
            hi_open: $crate::__param_open!($hik),
            also: $crate::__param_also!($($also)?),
            integer: <$ty as $crate::params::Numbers>::INTEGER,
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_open {
    (ge) => {
        false
    };
    (le) => {
        false
    };
    (gt) => {
        true
    };
    (lt) => {
        true
    };
    (inf) => {
        true
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_hi {
    (inf) => {
        f64::INFINITY
    };
    ($k:ident $hi:expr) => {
        $hi as f64
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_also {
    () => {
        None
    };
    ($v:expr) => {
        Some($v as f64)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_default {
    () => {
        Default::default()
    };
    ($d:expr) => {
        $d
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_default_text {
    () => {
        "required"
    };
    ($d:expr) => {
        stringify!($d)
    };
    ($d:expr => $t:literal) => {
        $t
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_also_text {
    () => {
        ""
    };
    ($v:expr) => {
        concat!(stringify!($v), " or ")
    };
}

/// The generated doc line of a field: unit, default and range (empty for
/// a field without a range).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_doc {
    ([$($d:tt)*]) => {
        ""
    };
    ([$($d:tt)*] $unit:literal, $lok:ident $lo:expr, $hik:ident $($hi:expr)? $(, or $also:expr)?) => {
        concat!(
            "\nUnit: ", $unit,
            ". Default ", $crate::__param_default_text!($($d)*),
            "; range ", $crate::__param_also_text!($($also)?),
            $crate::__param_lo_text!($lok $lo), ", ", $crate::__param_hi_text!($hik $($hi)?), "."
        )
    };
}

/// Declares a parameter struct from one list; see the [module
/// documentation](crate::params) for the field syntax. Emits the struct
/// (deriving `Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema`
/// plus the attributes given, e.g. `#[serde(deny_unknown_fields, default)]`),
/// [`Default`] from the declared defaults, and [`Params`](crate::params::Params).
#[macro_export]
macro_rules! declare_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $d:literal])*
                $(@ $table:ident)?
                $([$fmeta:meta])*
                $field:ident : $ty:ty
                    $(= $def:expr $(=> $dtext:literal)?)?
                    $(, unit $unit:literal, $lok:ident $lo:expr, $hik:ident $($hi:expr)? $(, or $also:expr)?)?
                ;
            )*
        }
    ) => {
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
        $(#[$meta])*
        pub struct $name {
            $(
                $(#[doc = $d])*
                #[doc = $crate::__param_doc!(
                    [$($def $(=> $dtext)?)?] $($unit, $lok $lo, $hik $($hi)? $(, or $also)?)?
                )]
                $(
                    #[schemars(transform = $crate::params::SchemaRange($name::$field))]
                    #[cfg_attr(any(), doc = $unit)]
                )?
                $(#[$fmeta])*
                pub $field: $ty,
            )*
        }

        #[allow(non_upper_case_globals)]
        impl $name {
            $(
                $(
                    #[doc(hidden)]
                    const $field: $crate::params::Range = {
                        let _ = $unit;
                        $crate::__param_range!($ty; $lok $lo, $hik $($hi)?; $($also)?)
                    };
                )?
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $crate::__param_default!($($def)?),)* }
            }
        }

        impl $crate::params::Params for $name {
            const PARAMS: &'static [$crate::params::ParamInfo] = &[
                $(
                    $crate::params::ParamInfo {
                        name: stringify!($field),
                        ty: stringify!($ty),
                        doc: &[$($d),*],
                        unit: concat!("" $(, $unit)?),
                        default: $crate::__param_default_text!($($def $(=> $dtext)?)?),
                        range: {
                            #[allow(unused_mut, unused_assignments)]
                            let mut r: Option<$crate::params::Range> = None;
                            $( let _ = $unit; r = Some($name::$field); )?
                            r
                        },
                    },
                )*
            ];

            #[allow(unused_variables)]
            fn check(&self, prefix: &str, out: &mut Vec<$crate::params::Problem>) {
                $(
                    $(
                        let _ = $unit;
                        $crate::params::check_field(
                            prefix,
                            stringify!($field),
                            &self.$field,
                            &$name::$field,
                            out,
                        );
                    )?
                    $(
                        let _ = stringify!($table);
                        $crate::params::Params::check(
                            &self.$field,
                            &format!("{prefix}{}.", stringify!($field)),
                            out,
                        );
                    )?
                )*
            }

            #[allow(unused_variables)]
            fn tables(prefix: &str, out: &mut Vec<(String, &'static [$crate::params::ParamInfo])>) {
                out.push((prefix.to_string(), Self::PARAMS));
                $(
                    $(
                        let _ = stringify!($table);
                        <$ty as $crate::params::Params>::tables(
                            &format!("{prefix}{}.", stringify!($field)),
                            out,
                        );
                    )?
                )*
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::declare_params! {
        /// A test table.
        #[serde(deny_unknown_fields, default)]
        pub struct Demo {
            /// A gain.
            k: f64 = 1.0, unit "1/s", gt 0, le 10;
            /// A fraction below one.
            c: f64 = 0.5, unit "1", ge 0, lt 1;
            /// A count.
            n: usize = 4, unit "count", ge 4, le 1024;
            /// Off or a multiple.
            cap: f64 = 1.0, unit "1", ge 0.5, le 10, or 0;
            /// Optional and unbounded.
            o: Option<f64> = None => "none", unit "m", gt 0, inf;
            /// Weights.
            w: [f64; 2] = [1.0, 2.0], unit "1", ge 0, le 100;
            /// A switch.
            on: bool = true;
        }
    }

    crate::declare_params! {
        /// A table holding another.
        #[serde(deny_unknown_fields, default)]
        pub struct Outer {
            /// A length.
            x: f64 = 1.0, unit "m", gt 0, le 10;
            /// A nested table, checked and listed through its declaration.
            @table inner: Demo = Demo::default();
            /// A nested table not marked: neither checked nor listed.
            plain: Demo = Demo::default();
        }
    }

    #[test]
    fn nested_tables_marked_table_are_checked_and_listed_under_their_field() {
        let mut o = Outer {
            x: 0.0,
            ..Outer::default()
        };
        o.inner.k = 11.0;
        o.plain.k = 11.0;
        let mut out = Vec::new();
        o.check("t.", &mut out);
        let paths: Vec<&str> = out.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(paths, ["t.x", "t.inner.k"]);
        let mut tables = Vec::new();
        Outer::tables("t.", &mut tables);
        let names: Vec<(&str, usize)> = tables.iter().map(|(p, t)| (p.as_str(), t.len())).collect();
        assert_eq!(names, [("t.", 3), ("t.inner.", 7)]);
    }

    fn problems(d: &Demo) -> Vec<String> {
        let mut out = Vec::new();
        d.check("t.", &mut out);
        out.iter()
            .map(|p| format!("{}: {} ({})", p.path, p.message, p.hint))
            .collect()
    }

    #[test]
    fn the_declared_ranges_are_checked_with_their_open_and_closed_ends() {
        assert!(problems(&Demo::default()).is_empty());
        let bad = Demo {
            k: 0.0,
            c: 1.0,
            n: 3,
            cap: 0.2,
            o: Some(-1.0),
            w: [1.0, f64::NAN],
            on: false,
        };
        let p = problems(&bad);
        assert_eq!(
            p,
            [
                "t.k: 0 is out of range (valid range is (0, 10])",
                "t.c: 1 is out of range (valid range is [0, 1))",
                "t.n: 3 is out of range (valid range is 4–1024)",
                "t.cap: 0.2 is out of range (valid range is 0 or [0.5, 10])",
                "t.o: -1 is out of range (valid range is (0, ∞))",
                "t.w[1]: must be a finite number, got NaN (write a plain number such as 1.0 (valid range is [0, 100]))",
            ]
        );
        let edge = Demo {
            k: 10.0,
            c: 0.0,
            n: 1024,
            cap: 0.0,
            o: Some(1e300),
            ..Demo::default()
        };
        assert!(problems(&edge).is_empty(), "{:?}", problems(&edge));
    }

    #[test]
    fn the_table_and_the_schema_carry_the_declaration() {
        let t = Demo::PARAMS;
        assert_eq!(t.len(), 7);
        assert_eq!(t[0].name, "k");
        assert_eq!(t[0].unit, "1/s");
        assert_eq!(t[0].default, "1.0");
        assert_eq!(t[4].default, "none");
        assert_eq!(t[6].range, None);
        assert_eq!(t[6].unit, "");
        assert_eq!(t[2].range.map(|r| r.integer), Some(true));
        let s = serde_json::to_value(schemars::schema_for!(Demo)).unwrap();
        let p = &s["properties"];
        assert_eq!(p["k"]["exclusiveMinimum"], 0);
        assert_eq!(p["k"]["maximum"], 10);
        assert_eq!(p["c"]["minimum"], 0);
        assert_eq!(p["c"]["exclusiveMaximum"], 1);
        assert_eq!(p["w"]["items"]["maximum"], 100);
        assert!(p["o"].get("maximum").is_none());
        assert_eq!(p["cap"]["anyOf"][0]["const"], 0);
        let desc = p["c"]["description"].as_str().unwrap();
        assert!(
            desc.contains("Unit: 1. Default 0.5; range [0, 1)."),
            "{desc}"
        );
    }
}
