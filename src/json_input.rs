//! Reading user-written JSON (options, places, import settings) into typed structs.
//!
//! Every such struct rejects fields it does not know (`#[serde(deny_unknown_fields)]`): a
//! misspelt option (`"gravty": 9.81`) would otherwise be dropped without a word and the run
//! would use the default — a silent wrong answer. The error names the field by its path in the
//! document (`instability.acc_bia`), suggests the nearest valid name, and gives the line and
//! column when the text is the user's own.
//!
//! A document must be an object: a top-level array, whose elements serde's derived structs
//! would match to the fields by position (`[9.81]` = gravity 9.81), is refused, and so is a
//! nested struct of the options or the import options written as an array (`{"rest": [0.25,
//! 0.5]}`, `{"mapping": [0, 1, 2]}`): a nested struct refuses an array where its field says so
//! (`object::one`, `object::option`, `object::list`).

use crate::error::{Error, ErrorCode, Result};
use serde::de::DeserializeOwned;

/// Whether the line and column of an error refer to text the user wrote (a file) or to text
/// made here from a JavaScript object (whose positions would mean nothing to the user).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The user's own text: line and column are reported.
    Text,
    /// JSON made from a value (e.g. a JS object): only the field's path is reported.
    /// (made by the wasm layer)
    Value,
}

/// Parse `text` as a `T`; `what` names the document in the message ("options", "place").
/// Errors carry `code` and say which field is wrong and why.
///
/// The document must be a JSON object (`T` a struct): serde's derived structs also read an
/// array, matching its elements to the fields by position, and a top-level array (`[9.81]`)
/// or any other non-object is refused here. A nested struct given as an array
/// (`{"rest": [0.25]}`) is refused where its field says so (`#[serde(deserialize_with =
/// "crate::json_input::object::one")]`, as every nested struct of the options and the import
/// options does).
pub fn parse<T: DeserializeOwned>(
    text: &str,
    what: &str,
    code: ErrorCode,
    source: Source,
) -> Result<T> {
    // A byte-order mark (an editor's on Windows) is not part of the JSON
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // serde's derived structs also read an array, by position (`[9.81]` was gravity 9.81)
    let start = text.trim_start_matches([' ', '\t', '\r', '\n']);
    let got = match start.chars().next() {
        Some('[') => Some("an array"),
        Some('"') => Some("a string"),
        Some('-' | '0'..='9') => Some("a number"),
        Some('t' | 'f') => Some("a boolean"),
        Some('n') => Some("null"),
        _ => None, // an object, or no JSON at all: serde says what is wrong
    };
    if let Some(got) = got {
        let err = Error::new(
            code,
            format!("{what}: expected a JSON object `{{…}}`, got {got}"),
        );
        let skipped = &text[..text.len() - start.len()];
        let line = 1 + skipped.matches('\n').count();
        let column = 1 + skipped.rsplit('\n').next().map_or(0, |l| l.chars().count());
        return Err(match source {
            Source::Text => err.at_line(line).at_column(column),
            Source::Value => err,
        });
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let parsed: std::result::Result<T, _> = serde_path_to_error::deserialize(de);
    let value = parsed.map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let (line, column) = (inner.line(), inner.column());
        // serde_json appends " at line L column C"; the position is reported separately.
        let text = inner.to_string();
        let reason = text
            .rfind(" at line ")
            .map_or(text.as_str(), |i| &text[..i])
            .to_string();
        // serde_path_to_error writes "?" where the path is unknown (a syntax error).
        let at = if path.is_empty() || path == "." || path == "?" {
            what.to_string()
        } else {
            format!("{what}.{path}")
        };
        let message = match (did_you_mean(&reason), reason.split_once(", expected")) {
            (Some(name), Some((head, tail))) => {
                format!("{head} — did you mean `{name}`? (expected{tail})")
            }
            _ => reason,
        };
        let mut message = shorten_quoted(&plain_types(&message));
        if matches!(source, Source::Value) && message.contains("invalid type: null") {
            // JSON.stringify turns these into null: `{gravity: NaN}` said only "got null".
            message.push_str(" (a NaN, an Infinity or undefined in JavaScript becomes null)");
        }
        let err = Error::new(code, format!("{at}: {message}"));
        match source {
            Source::Text if line > 0 => err.at_line(line).at_column(column),
            _ => err,
        }
    })?;
    Ok(value)
}

/// `#[serde(deserialize_with)]` helpers for a field whose value is a struct: they read it
/// from an object only. serde's derived structs also read an array, matching its elements to
/// the fields by position (`{"rest": [0.25, 0.5]}` set `window_s` and `min_duration_s`).
pub(crate) mod object {
    use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
    use std::marker::PhantomData;

    /// A `T` read from a map (an object) and nothing else.
    pub(crate) struct Object<T>(pub T);

    impl<'de, T: Deserialize<'de>> Deserialize<'de> for Object<T> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V<T>(PhantomData<T>);
            impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
                type Value = Object<T>;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("an object `{…}`")
                }
                fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Object<T>, A::Error> {
                    T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(Object)
                }
            }
            d.deserialize_map(V(PhantomData))
        }
    }

    /// A struct field.
    pub(crate) fn one<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<T, D::Error> {
        Object::deserialize(d).map(|o| o.0)
    }

    /// An optional struct field (null: `None`).
    pub(crate) fn option<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        Option::<Object<T>>::deserialize(d).map(|o| o.map(|o| o.0))
    }

    /// A list of structs.
    pub(crate) fn list<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Vec<T>, D::Error> {
        Vec::<Object<T>>::deserialize(d).map(|v| v.into_iter().map(|o| o.0).collect())
    }
}

/// serde quotes a misplaced string whole (`invalid type: string "…"`): a calibration's text
/// given where an object goes made a message of several kilobytes. Quoted runs longer than 60
/// characters keep their first 40.
fn shorten_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(400));
    let mut parts = message.split('"');
    if let Some(first) = parts.next() {
        out.push_str(first);
    }
    for (i, part) in parts.enumerate() {
        out.push('"');
        let quoted = i % 2 == 0; // between an opening and a closing quote
        if quoted && part.chars().count() > 60 {
            out.extend(part.chars().take(40));
            out.push('…');
        } else {
            out.push_str(part);
        }
    }
    out
}

/// serde names Rust types ("expected f64"); the user wrote JSON.
fn plain_types(message: &str) -> String {
    [
        ("expected f64", "expected a number"),
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected a boolean", "expected true or false"),
        // serde's names of JSON's types
        ("invalid type: sequence", "invalid type: an array"),
        ("invalid type: map", "invalid type: an object"),
    ]
    .iter()
    .fold(message.to_string(), |m, (a, b)| m.replace(a, b))
}

/// The message for a field `key` of `what` that is not one of `allowed` (for objects read
/// field by field rather than through serde), in the same words as [`parse`]'s.
/// (used by the wasm layer)
pub fn unknown_field(what: &str, key: &str, allowed: &[&str]) -> String {
    let list = allowed
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    match nearest(key, allowed) {
        Some(name) => format!(
            "{what}.{key}: unknown field `{key}` — did you mean `{name}`? (expected one of {list})"
        ),
        None => format!("{what}.{key}: unknown field `{key}`, expected one of {list}"),
    }
}

/// For serde's "unknown field `x`, expected one of `a`, `b`", the nearest expected name.
fn did_you_mean(reason: &str) -> Option<String> {
    let rest = reason.strip_prefix("unknown field `")?;
    let (unknown, expected) = rest.split_once('`')?;
    let names: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    nearest(unknown, &names)
}

/// The name in `names` nearest to `unknown` (edit distance at most a third of its length, and
/// at least 1 allowed, ignoring case), else one that is `unknown` with a unit suffix
/// (`x_deg`); `None` otherwise.
fn nearest(unknown: &str, names: &[&str]) -> Option<String> {
    let limit = (unknown.chars().count() / 3).max(1);
    let unknown = unknown.to_lowercase();
    let near = names
        .iter()
        .map(|n| (edit_distance(&unknown, &n.to_lowercase()), n))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n.to_string());
    // a name without its unit suffix (`inclination` for `inclination_deg`)
    near.or_else(|| {
        names
            .iter()
            .find(|n| n.to_lowercase().starts_with(&format!("{unknown}_")))
            .map(|n| n.to_string())
    })
}

/// Levenshtein distance (insertions, deletions, substitutions), on characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quoted_strings_are_cut_and_null_from_javascript_is_explained() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct G {
            gravity: f64,
        }
        let long = "x".repeat(5000);
        let text = format!(r#"{{"gravity": "{long}"}}"#);
        let e = parse::<G>(&text, "options", ErrorCode::InvalidOptions, Source::Text).unwrap_err();
        assert!(e.message.len() < 200, "{}", e.message);
        assert!(
            e.message.contains(&format!("\"{}…\"", "x".repeat(40))),
            "{}",
            e.message
        );
        // from JavaScript, {gravity: NaN} arrives as null
        let e = parse::<G>(
            r#"{"gravity": null}"#,
            "options",
            ErrorCode::InvalidOptions,
            Source::Value,
        )
        .unwrap_err();
        assert!(
            e.message
                .contains("NaN, an Infinity or undefined in JavaScript becomes null"),
            "{}",
            e.message
        );
        // a file's null is just null
        let e = parse::<G>(
            r#"{"gravity": null}"#,
            "options",
            ErrorCode::InvalidOptions,
            Source::Text,
        )
        .unwrap_err();
        assert!(!e.message.contains("JavaScript"), "{}", e.message);
    }
    use crate::options::CalibrationOptions;

    fn options_err(text: &str) -> Error {
        parse::<CalibrationOptions>(text, "options", ErrorCode::InvalidOptions, Source::Text)
            .unwrap_err()
    }

    #[test]
    fn a_misspelt_option_is_an_error_that_names_it_and_the_nearest_valid_name() {
        let e = options_err("{\n  \"gravty\": 9.81\n}");
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert!(
            e.message
                .starts_with("options.gravty: unknown field `gravty`"),
            "{}",
            e.message
        );
        assert!(
            e.message.starts_with(
                "options.gravty: unknown field `gravty` — did you mean `gravity`? \
                 (expected one of `gravity`, `noise`"
            ),
            "{}",
            e.message
        );
        assert_eq!(e.line, Some(2));

        // nested: the path says where
        let e = options_err(r#"{"instability": {"acc_bia": 0.001}}"#);
        assert!(
            e.message
                .starts_with("options.instability.acc_bia: unknown field"),
            "{}",
            e.message
        );
        assert!(
            e.message.contains("did you mean `acc_bias`?"),
            "{}",
            e.message
        );
        let e = options_err(r#"{"earth_field": {"magnitude_ut": 49.8, "inclination": 68}}"#);
        assert!(
            e.message.contains("did you mean `inclination_deg`?"),
            "{}",
            e.message
        );
        let e = options_err(r#"{"prior_sigma": {"g_g": 0.001}}"#);
        assert!(e.message.contains("did you mean `G_g`?"), "{}", e.message);
        let e = options_err(r#"{"loop_closures": [{"t_a": 1, "t_b": 2, "sigma": 0.1}]}"#);
        assert!(
            e.message
                .starts_with("options.loop_closures[0].sigma: unknown field"),
            "{}",
            e.message
        );

        // nothing near: no suggestion, the valid names are listed by serde
        let e = options_err(r#"{"colour": "red"}"#);
        assert!(!e.message.contains("did you mean"), "{}", e.message);
        assert!(e.message.contains("expected one of"), "{}", e.message);

        // a wrong type names the field too
        let e = options_err(r#"{"gravity": "9.81"}"#);
        assert_eq!(
            e.message,
            "options.gravity: invalid type: string \"9.81\", expected a number"
        );

        // a syntax error has no path: the position says where
        let e = options_err("{\"gravity\": 9.8,}");
        assert!(
            e.message.starts_with("options: trailing comma"),
            "{}",
            e.message
        );
        assert_eq!((e.line, e.column), (Some(1), Some(17)));
    }

    #[test]
    fn a_document_that_is_not_an_object_is_refused() {
        // `[9.81]` was read by position: gravity 9.81
        let e = options_err("[9.81]");
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert_eq!(
            e.message,
            "options: expected a JSON object `{…}`, got an array"
        );
        assert_eq!((e.line, e.column), (Some(1), Some(1)));
        let e = options_err("\u{feff}\n  [9.81, {}]");
        assert_eq!((e.line, e.column), (Some(2), Some(3)));
        for (text, got) in [
            ("\"x\"", "a string"),
            ("9.81", "a number"),
            ("-1", "a number"),
            ("true", "a boolean"),
            ("null", "null"),
        ] {
            assert_eq!(
                options_err(text).message,
                format!("options: expected a JSON object `{{…}}`, got {got}"),
                "{text}"
            );
        }
        // from a value: no position
        let e = parse::<CalibrationOptions>(
            "[9.81]",
            "options",
            ErrorCode::InvalidOptions,
            Source::Value,
        )
        .unwrap_err();
        assert_eq!((e.line, e.column), (None, None));
        assert!(e.message.contains("got an array"), "{}", e.message);
        // and through from_json
        let e = CalibrationOptions::from_json("[9.81]").unwrap_err();
        assert!(e.message.contains("got an array"), "{}", e.message);
        // an object, an empty document and text that is no JSON are as before
        assert!(parse::<CalibrationOptions>(
            " {} ",
            "options",
            ErrorCode::InvalidOptions,
            Source::Text
        )
        .is_ok());
        assert!(
            options_err("").message.starts_with("options: EOF"),
            "{}",
            options_err("").message
        );
        assert!(!options_err("gravity").message.contains("JSON object"));
    }

    #[test]
    fn a_nested_struct_given_as_an_array_is_refused() {
        // `{"rest": [1.0]}` set rest.window_s by position
        for (text, at) in [
            (r#"{"rest": [1.0]}"#, "options.rest"),
            (r#"{"noise": [0.02]}"#, "options.noise"),
            (r#"{"instability": [1e-4]}"#, "options.instability"),
            (r#"{"glrt": [2.0]}"#, "options.glrt"),
            (r#"{"prior_sigma": [0.1]}"#, "options.prior_sigma"),
            (r#"{"estimate": [false]}"#, "options.estimate"),
            (r#"{"earth_field": [49.0, 65.0]}"#, "options.earth_field"),
            (
                r#"{"loop_closures": [[1.0, 9.0]]}"#,
                "options.loop_closures[0]",
            ),
        ] {
            let e = options_err(text);
            assert_eq!(
                e.message,
                format!("{at}: invalid type: an array, expected an object `{{…}}`"),
                "{text}"
            );
            assert_eq!(e.line, Some(1), "{text}");
        }
        // objects, null and the defaults read as before
        let o: CalibrationOptions = parse(
            r#"{"rest": {"window_s": 1.0}, "earth_field": null, "loop_closures": [{"t_a": 1, "t_b": 9}]}"#,
            "options",
            ErrorCode::InvalidOptions,
            Source::Text,
        )
        .unwrap();
        assert_eq!(o.rest.window_s, 1.0);
        assert_eq!((o.earth_field, o.loop_closures.len()), (None, 1));
        let e = options_err(r#"{"earth_field": {"magnitude_ut": 49}}"#);
        assert!(
            e.message
                .starts_with("options.earth_field: missing field `inclination_deg`"),
            "{}",
            e.message
        );
    }

    #[test]
    fn json_made_from_a_value_reports_the_path_but_no_position() {
        let e = parse::<CalibrationOptions>(
            r#"{"rest":{"min_duration":1}}"#,
            "options",
            ErrorCode::InvalidOptions,
            Source::Value,
        )
        .unwrap_err();
        assert!(
            e.message
                .starts_with("options.rest.min_duration: unknown field"),
            "{}",
            e.message
        );
        assert!(
            e.message.contains("did you mean `min_duration_s`?"),
            "{}",
            e.message
        );
        assert_eq!((e.line, e.column), (None, None));
    }

    #[test]
    fn every_default_field_is_accepted_back() {
        let text = serde_json::to_string(&CalibrationOptions::default()).unwrap();
        let back: CalibrationOptions =
            parse(&text, "options", ErrorCode::InvalidOptions, Source::Text).unwrap();
        assert_eq!(back, CalibrationOptions::default());
        // a file saved with a byte-order mark reads the same (serde_json refuses the mark)
        let back: CalibrationOptions = parse(
            &format!("\u{feff}{text}"),
            "options",
            ErrorCode::InvalidOptions,
            Source::Text,
        )
        .unwrap();
        assert_eq!(back, CalibrationOptions::default());
        // and its positions count from the first character after it
        let e = options_err("\u{feff}{\"gravity\": 9.8,}");
        assert_eq!((e.line, e.column), (Some(1), Some(17)));
    }

    #[test]
    fn a_field_read_by_name_gets_the_same_message() {
        let allowed = ["seed", "duration", "rate"];
        assert_eq!(
            unknown_field("simulate options", "duration_s", &allowed),
            "simulate options.duration_s: unknown field `duration_s` — did you mean `duration`? \
             (expected one of `seed`, `duration`, `rate`)"
        );
        assert_eq!(
            unknown_field("units", "colour", &allowed),
            "units.colour: unknown field `colour`, expected one of `seed`, `duration`, `rate`"
        );
    }

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("gravty", "gravity"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
    }
}
