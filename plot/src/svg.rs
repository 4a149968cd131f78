//! Writing SVG text: escaping for XML and compact numbers.

/// `s` with the five XML special characters escaped, usable both as
/// element text and inside a double- or single-quoted attribute. Control
/// characters other than tab and newline (not allowed in XML 1.0) are
/// dropped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' => out.push(c),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

/// A pixel coordinate or length with at most two decimals and no trailing
/// zeros (`12`, `3.5`, `-0.25`); non-finite values become `0`.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Approximate width in pixels of `text` set at `size_px` in a sans-serif
/// face (DejaVu Sans/Helvetica averages), for layout.
pub fn text_width(text: &str, size_px: f64) -> f64 {
    text.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' => 0.3,
            'f' | 't' | 'r' | ' ' | '(' | ')' | '[' | ']' | '-' => 0.4,
            'm' | 'w' | 'M' | 'W' => 0.9,
            c if c.is_uppercase() => 0.7,
            _ => 0.6,
        })
        .sum::<f64>()
        * size_px
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_escapes_xml() {
        assert_eq!(escape("a < b & \"c\" > 'd'"), "a &lt; b &amp; &quot;c&quot; &gt; &apos;d&apos;");
        assert_eq!(escape("θ₁ (rad)\u{7}"), "θ₁ (rad)");
    }

    #[test]
    fn plot_numbers_are_compact() {
        assert_eq!(num(12.0), "12");
        assert_eq!(num(3.5), "3.5");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(1.005e3), "1005");
        assert_eq!(num(f64::NAN), "0");
    }
}
