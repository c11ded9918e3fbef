//! The ingress's optional shared token (security): when one is configured, a
//! client must present it in its WebSocket handshake, either as an
//! `Authorization: Bearer <token>` header or, for browsers (whose WebSocket API cannot
//! set headers), as a `token=<token>` query parameter of the URL
//! (`ws://127.0.0.1:9870/?token=...`).
//!
//! A client without it, or with a wrong one, is answered with a close frame of code
//! 1008 (policy violation) and a reason saying which ([`TokenCheck::close_reason`]); the
//! ingress counts it under `rejected_by_reason.unauthorized` and reads nothing from it,
//! so none of its data can reach the bus.

use tungstenite::handshake::server::Request;

/// What a handshake presented, against the configured token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TokenCheck {
    /// No token configured, or the right one presented.
    Allowed,
    /// A token is configured and none was presented.
    Missing,
    /// A token was presented and it is not the configured one.
    Wrong,
}

impl TokenCheck {
    /// The close frame's reason (at most 123 bytes, RFC 6455 section 5.5).
    pub fn close_reason(self) -> &'static str {
        match self {
            TokenCheck::Allowed => "",
            TokenCheck::Missing => {
                "unauthorized: no ingress token; send 'Authorization: Bearer <token>' or ?token=<token>"
            }
            TokenCheck::Wrong => "unauthorized: wrong ingress token",
        }
    }
}

/// The token a handshake request presents: the `Authorization: Bearer` header first,
/// else the URL's `token` query parameter (taken verbatim: tokens are meant to be
/// URL-safe, e.g. hex or base64url).
pub fn presented_token(request: &Request) -> Option<String> {
    let header = request
        .headers()
        .get("authorization")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| {
            let (scheme, token) = v.trim().split_once(' ')?;
            scheme
                .eq_ignore_ascii_case("bearer")
                .then(|| token.trim().to_string())
        });
    header.or_else(|| {
        request
            .uri()
            .query()?
            .split('&')
            .find_map(|kv| kv.strip_prefix("token="))
            .map(str::to_string)
    })
}

/// Checks `presented` against `configured` (`None`: no token required). The comparison
/// takes the same time wherever the first differing byte is, so the token cannot be
/// guessed byte by byte from response times.
pub fn check_token(configured: Option<&str>, presented: Option<&str>) -> TokenCheck {
    let Some(want) = configured else {
        return TokenCheck::Allowed;
    };
    let Some(got) = presented else {
        return TokenCheck::Missing;
    };
    let (a, b) = (want.as_bytes(), got.as_bytes());
    let diff = a
        .iter()
        .zip(b)
        .fold(u8::from(a.len() != b.len()), |d, (x, y)| d | (x ^ y));
    if diff == 0 {
        TokenCheck::Allowed
    } else {
        TokenCheck::Wrong
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(uri: &str, auth: Option<&str>) -> Request {
        let mut b = Request::builder().uri(uri);
        if let Some(a) = auth {
            b = b.header("Authorization", a);
        }
        b.body(()).unwrap()
    }

    #[test]
    fn token_from_header_or_query() {
        assert_eq!(
            presented_token(&request("/", Some("Bearer s3cr3t"))).as_deref(),
            Some("s3cr3t")
        );
        assert_eq!(
            presented_token(&request("/", Some("bearer  s3cr3t "))).as_deref(),
            Some("s3cr3t")
        );
        assert_eq!(
            presented_token(&request("/?a=1&token=abc", None)).as_deref(),
            Some("abc")
        );
        // The header wins over the query.
        assert_eq!(
            presented_token(&request("/?token=q", Some("Bearer h"))).as_deref(),
            Some("h")
        );
        assert_eq!(presented_token(&request("/", Some("Basic dXNlcg=="))), None);
        assert_eq!(presented_token(&request("/?tokens=x", None)), None);
    }

    #[test]
    fn check() {
        assert_eq!(check_token(None, None), TokenCheck::Allowed);
        assert_eq!(check_token(None, Some("x")), TokenCheck::Allowed);
        assert_eq!(check_token(Some("abc"), Some("abc")), TokenCheck::Allowed);
        assert_eq!(check_token(Some("abc"), None), TokenCheck::Missing);
        assert_eq!(check_token(Some("abc"), Some("abd")), TokenCheck::Wrong);
        assert_eq!(check_token(Some("abc"), Some("ab")), TokenCheck::Wrong);
        assert_eq!(check_token(Some("abc"), Some("abcd")), TokenCheck::Wrong);
        assert_eq!(check_token(Some("abc"), Some("")), TokenCheck::Wrong);
        for c in [TokenCheck::Missing, TokenCheck::Wrong] {
            assert!(c.close_reason().len() <= 123 && c.close_reason().starts_with("unauthorized"));
        }
    }
}
