//! Numbers as the FMU's files write them: below the description, the layout and the
//! units, which all write numbers.

/// A number as `xs:double` writes it, shortest round-trip (`NaN`, `INF`, `-INF`).
pub fn number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.into()
    } else {
        format!("{x:?}")
    }
}
