//! JSON-LD context documents: SOSA observations in Ambit's `@context`
//! ([`AMBIT_CONTEXT_IRI`]), checked and held as a [`ContextDocument`].
//!
//! A document is one JSON object with `"@context"` naming Ambit's context (the IRI, an
//! array holding it, or an inline context that maps `sosa` to the SOSA namespace), a
//! type of `Observation` (`type` or `@type`; `sosa:Observation` and the full IRI also
//! do), and the SOSA core of an observation: `madeBySensor`, `observedProperty`,
//! `hasResult` or `hasSimpleResult`, and `resultTime` as an `xsd:dateTime`.

use super::context_document::{AMBIT_CONTEXT_IRI, CONTEXT_CAPACITY, ContextDocument};
use serde_json::{Map, Value};

/// The SOSA namespace.
pub const SOSA: &str = "http://www.w3.org/ns/sosa/";

/// Why a context document was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContextDocError {
    /// Not JSON, at `line:column`.
    #[error("{line}:{column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// More bytes than a [`ContextDocument`] holds.
    #[error(
        "document is {0} bytes, a ContextEvent holds at most 4096: split it or send typed messages"
    )]
    TooLarge(usize),
    /// A key missing or wrong.
    #[error("{key}: {problem}")]
    Invalid {
        /// The offending key.
        key: &'static str,
        /// What is wrong and what to send.
        problem: String,
    },
}

impl ContextDocError {
    /// A short reason for error counters.
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Syntax { .. } => "syntax",
            Self::TooLarge(_) => "oversize",
            Self::Invalid { .. } => "invalid_context",
        }
    }
}

fn invalid(key: &'static str, problem: impl Into<String>) -> ContextDocError {
    ContextDocError::Invalid {
        key,
        problem: problem.into(),
    }
}

/// Whether a parsed JSON object looks like a context document (has `@context`), so an
/// ingress can tell it from a Kinect frame.
pub fn is_context_document(v: &Map<String, Value>) -> bool {
    v.contains_key("@context")
}

/// Checks `text` and writes it, unchanged, into `out` (`stamp_ns` left for the caller).
pub fn to_context_document(text: &str, out: &mut ContextDocument) -> Result<(), ContextDocError> {
    if text.len() > CONTEXT_CAPACITY {
        return Err(ContextDocError::TooLarge(text.len()));
    }
    let v: Value = serde_json::from_str(text).map_err(|e| ContextDocError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e
            .to_string()
            .rsplit_once(" at line ")
            .map_or_else(|| e.to_string(), |(m, _)| m.to_string()),
    })?;
    let Value::Object(doc) = v else {
        return Err(invalid("(document)", "a JSON-LD document is a JSON object"));
    };
    check_document(&doc)?;
    if out.set(text) {
        Ok(())
    } else {
        Err(ContextDocError::TooLarge(text.len()))
    }
}

/// Checks an already parsed document (see the module docs for the rules).
pub fn check_document(doc: &Map<String, Value>) -> Result<(), ContextDocError> {
    let ctx_ok = |c: &Value| match c {
        Value::String(s) => s == AMBIT_CONTEXT_IRI,
        Value::Object(m) => m.get("sosa").and_then(Value::as_str) == Some(SOSA),
        _ => false,
    };
    match doc.get("@context") {
        None => {
            return Err(invalid(
                "@context",
                format!("missing: add \"@context\": \"{AMBIT_CONTEXT_IRI}\""),
            ));
        }
        Some(Value::Array(a)) if a.iter().any(ctx_ok) => {}
        Some(c) if ctx_ok(c) => {}
        Some(_) => {
            return Err(invalid(
                "@context",
                format!(
                    "does not use Ambit's context: use \"{AMBIT_CONTEXT_IRI}\" (or map \"sosa\" to \"{SOSA}\")"
                ),
            ));
        }
    }
    let is_obs = |t: &Value| {
        matches!(t.as_str(), Some("Observation" | "sosa:Observation"))
            || t.as_str() == Some("http://www.w3.org/ns/sosa/Observation")
    };
    let ty = doc.get("type").or_else(|| doc.get("@type"));
    match ty {
        Some(Value::Array(a)) if a.iter().any(is_obs) => {}
        Some(t) if is_obs(t) => {}
        Some(t) => {
            return Err(invalid(
                "type",
                format!("is {t}: a context document is a \"Observation\" (sosa:Observation)"),
            ));
        }
        None => return Err(invalid("type", "missing: add \"type\": \"Observation\"")),
    }
    for key in ["madeBySensor", "observedProperty"] {
        match doc.get(key) {
            Some(Value::String(s)) if !s.is_empty() => {}
            Some(Value::Object(o))
                if o.get("id")
                    .or_else(|| o.get("@id"))
                    .is_some_and(Value::is_string) => {}
            Some(other) => {
                return Err(invalid(
                    key,
                    format!("is {other}: give an IRI string or an object with an \"id\""),
                ));
            }
            None => {
                return Err(invalid(
                    key,
                    "missing: every sosa:Observation names it (an IRI string)",
                ));
            }
        }
    }
    match (doc.get("hasResult"), doc.get("hasSimpleResult")) {
        (Some(Value::Null), _) | (_, Some(Value::Null)) => {
            return Err(invalid("hasResult", "is null: send the observed value"));
        }
        (None, None) => {
            return Err(invalid(
                "hasResult",
                "missing: give hasResult or hasSimpleResult",
            ));
        }
        _ => {}
    }
    match doc.get("resultTime") {
        Some(Value::String(t)) if is_xsd_date_time(t) => Ok(()),
        Some(t) => Err(invalid(
            "resultTime",
            format!("is {t}: send an xsd:dateTime such as \"2026-01-01T12:00:00.5Z\""),
        )),
        None => Err(invalid(
            "resultTime",
            "missing: when the result was produced, an xsd:dateTime",
        )),
    }
}

/// `YYYY-MM-DDThh:mm:ss[.f+](Z|(+|-)hh:mm)?`, the xsd:dateTime lexical form, with the
/// fields' ranges checked (not the days of each month).
pub fn is_xsd_date_time(s: &str) -> bool {
    let b = s.as_bytes();
    let digits = |r: core::ops::Range<usize>| {
        b.get(r.clone())
            .is_some_and(|d| d.iter().all(u8::is_ascii_digit))
    };
    let num = |r: core::ops::Range<usize>| s[r].parse::<u32>().unwrap_or(99);
    if b.len() < 19
        || !digits(0..4)
        || b[4] != b'-'
        || !digits(5..7)
        || b[7] != b'-'
        || !digits(8..10)
        || b[10] != b'T'
    {
        return false;
    }
    if !digits(11..13) || b[13] != b':' || !digits(14..16) || b[16] != b':' || !digits(17..19) {
        return false;
    }
    if !(1..=12).contains(&num(5..7))
        || !(1..=31).contains(&num(8..10))
        || num(11..13) > 23
        || num(14..16) > 59
        || num(17..19) > 59
    {
        return false;
    }
    let mut i = 19;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let start = i;
        while b.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        if i == start {
            return false;
        }
    }
    match &s[i..] {
        "" | "Z" => true,
        tz => {
            tz.len() == 6
                && matches!(tz.as_bytes()[0], b'+' | b'-')
                && digits(i + 1..i + 3)
                && b[i + 3] == b':'
                && digits(i + 4..i + 6)
                && num(i + 1..i + 3) <= 14
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn observation() -> String {
        format!(
            r#"{{"@context":"{AMBIT_CONTEXT_IRI}","id":"urn:obs:1","type":"Observation","madeBySensor":"urn:ambit:kinect-1","observedProperty":"ambit:gesture","hasSimpleResult":"beckon","resultTime":"2026-12-14T11:30:00.25Z"}}"#
        )
    }

    #[test]
    fn accepts_a_sosa_observation() {
        let mut e = ContextDocument::default();
        to_context_document(&observation(), &mut e).unwrap();
        assert_eq!(e.as_str(), observation());
    }

    #[test]
    fn refuses_with_the_key_named() {
        let mut e = ContextDocument::default();
        let cases = [
            (
                observation().replace(AMBIT_CONTEXT_IRI, "https://schema.org"),
                "@context: does not use Ambit's context",
            ),
            (
                observation().replace(r#""type":"Observation""#, r#""type":"Sensor""#),
                "type: is \"Sensor\"",
            ),
            (
                observation().replace(r#""madeBySensor":"urn:ambit:kinect-1","#, ""),
                "madeBySensor: missing",
            ),
            (
                observation().replace(
                    r#""observedProperty":"ambit:gesture""#,
                    r#""observedProperty":3"#,
                ),
                "observedProperty: is 3",
            ),
            (
                observation().replace(r#""hasSimpleResult":"beckon""#, r#""hasResult":null"#),
                "hasResult: is null",
            ),
            (
                observation().replace("2026-12-14T11:30:00.25Z", "yesterday"),
                "resultTime: is \"yesterday\"",
            ),
            (
                "[1,2]".to_string(),
                "(document): a JSON-LD document is a JSON object",
            ),
            (r#"{"type":"Observation"}"#.to_string(), "@context: missing"),
        ];
        for (doc, want) in cases {
            let err = to_context_document(&doc, &mut e).unwrap_err().to_string();
            assert!(err.starts_with(want), "{doc}\n  -> {err}\n  wanted {want}");
        }
        let err = to_context_document("{\"@context\":", &mut e).unwrap_err();
        assert_eq!(
            (err.reason(), err.to_string().starts_with("1:12: EOF")),
            ("syntax", true),
            "{err}"
        );
        let big = format!(r#"{{"pad":"{}"}}"#, "x".repeat(5000));
        assert_eq!(
            to_context_document(&big, &mut e).unwrap_err().reason(),
            "oversize"
        );
    }

    #[test]
    fn xsd_date_time_forms() {
        for ok in [
            "2026-01-01T00:00:00",
            "2026-01-01T00:00:00Z",
            "2026-12-31T23:59:59.123456+05:30",
            "1999-02-28T12:00:00-08:00",
        ] {
            assert!(is_xsd_date_time(ok), "{ok}");
        }
        for bad in [
            "2026-01-01",
            "2026-13-01T00:00:00Z",
            "2026-01-01T24:00:00Z",
            "2026-01-01T00:00:00.Z",
            "2026-01-01T00:00:00+5:30",
            "2026-01-01 00:00:00Z",
        ] {
            assert!(!is_xsd_date_time(bad), "{bad}");
        }
    }
}
