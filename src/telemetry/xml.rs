//! Text made safe for XML (the JUnit report, the FMU's model description).

/// `s` with the five special characters escaped and other control characters (and so ANSI
/// escapes) dropped; a line break or tab is kept as it is in element text and written as a
/// character reference in an attribute (`in_attribute`), where a parser would fold it.
pub fn xml_escape(s: &str, in_attribute: bool) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' if in_attribute => out.push_str("&#10;"),
            '\t' if in_attribute => out.push_str("&#9;"),
            '\n' | '\t' => out.push(c),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::xml_escape;

    #[test]
    fn specials_are_escaped_and_control_characters_dropped() {
        // Rule: XML 1.0 text: &, <, >, quotes escaped; ESC and other C0 controls (not allowed in
        // XML 1.0) dropped; a line break kept in text, a reference in an attribute.
        assert_eq!(
            xml_escape("a<b & \"c\" 'd'>\x1b[31m\nx", false),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;[31m\nx"
        );
        assert_eq!(xml_escape("1\n2\t3", true), "1&#10;2&#9;3");
    }
}
