//! Error and warning text made safe for a terminal or a log (docs/reliability.md §3):
//! one line, bounded in length, no control characters.
//!
//! Messages quote what the user gave (a key of a parameter file, a path, an argument),
//! and what the user gave can be anything: a 1 MB key, escape sequences that recolour or
//! clear the terminal, a number printed with hundreds of digits. [`for_terminal`] is
//! applied to every message the `qpdw` binary prints on stderr, after the message is
//! built, so no error type has to remember it.

/// Longest message printed \[characters\] (a longer one is cut, saying so).
pub const MAX_MESSAGE_CHARS: usize = 2000;
/// Longest unbroken word kept whole \[characters\]; a longer one (a key or value given
/// by the user) keeps its start and end around a count of what was left out.
pub const MAX_WORD_CHARS: usize = 200;
/// Digits beyond which a decimal number is shown in its shortest form (`1e300`, not
/// 301 digits). 21 digits hold every `u64` (at most 20), so counts and seeds stay as
/// they were.
pub const MAX_NUMBER_DIGITS: usize = 21;

/// `text` as one bounded line: control characters (and the invisible characters that
/// reorder text: bidirectional overrides, line and paragraph separators) escaped as
/// `\u{…}`, line breaks and tabs turned to spaces, decimal numbers of more than
/// [`MAX_NUMBER_DIGITS`] digits shortened, words longer than [`MAX_WORD_CHARS`]
/// elided in the middle, and the whole cut at [`MAX_MESSAGE_CHARS`].
pub fn for_terminal(text: &str) -> String {
    let escaped = escape_controls(text);
    let compact = shorten_numbers(&escaped);
    let words = elide_long_words(&compact);
    cap(&words, MAX_MESSAGE_CHARS)
}

/// Characters that would act on the terminal rather than be shown.
fn is_hidden(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{200e}' | '\u{200f}' | '\u{2028}' | '\u{2029}')
        || ('\u{202a}'..='\u{202e}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\n' | '\r' | '\t' => out.push(' '),
            c if is_hidden(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// Replaces every run of digits and points with more than [`MAX_NUMBER_DIGITS`] digits
/// that reads as a number by the shortest text that reads back as the same `f64`.
fn shorten_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut run = String::new();
    let flush = |run: &mut String, out: &mut String| {
        let digits = run.chars().filter(char::is_ascii_digit).count();
        match run.parse::<f64>() {
            Ok(x) if digits > MAX_NUMBER_DIGITS && x.is_finite() => {
                out.push_str(&format!("{x:?}"));
            }
            _ => out.push_str(run),
        }
        run.clear();
    };
    for c in text.chars() {
        if c.is_ascii_digit() || c == '.' {
            run.push(c);
        } else {
            flush(&mut run, &mut out);
            out.push(c);
        }
    }
    flush(&mut run, &mut out);
    out
}

fn elide_long_words(text: &str) -> String {
    let mut out = String::with_capacity(text.len().min(4 * MAX_MESSAGE_CHARS));
    for (i, word) in text.split(' ').enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let n = word.chars().count();
        if n > MAX_WORD_CHARS {
            let head: String = word.chars().take(60).collect();
            let tail: String = word.chars().skip(n - 20).collect();
            out.push_str(&format!("{head}…[{} characters left out]…{tail}", n - 80));
        } else {
            out.push_str(word);
        }
    }
    out
}

fn cap(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        return text.to_string();
    }
    let kept: String = text.chars().take(max).collect();
    format!("{kept}… (cut: {} more characters)", n - max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_lines_joined() {
        let m = for_terminal("unknown field `a\u{1b}[31mred\u{7}`\nnext\u{202e}");
        assert_eq!(m, "unknown field `a\\u{1b}[31mred\\u{7}` next\\u{202e}");
        assert!(!m.chars().any(is_hidden));
    }

    #[test]
    fn long_numbers_are_shortened_and_counts_kept() {
        let big = format!("`hip_mass` = 1{} is out of range", "0".repeat(300));
        assert_eq!(for_terminal(&big), "`hip_mass` = 1e300 is out of range");
        let small = format!("= 0.{}1 m", "0".repeat(30));
        assert_eq!(for_terminal(&small), "= 1e-31 m");
        let seed = "seed 18446744073709551615 and 0.1 + 0.2 = 0.30000000000000004";
        assert_eq!(for_terminal(seed), seed, "u64 and f64 texts stay");
        assert_eq!(for_terminal("v1.2.3 at 10.5"), "v1.2.3 at 10.5");
    }

    #[test]
    fn long_words_and_messages_are_bounded() {
        let key = "k".repeat(1_000_000);
        let m = for_terminal(&format!(
            "error in p.json: unknown field `{key}`, expected x"
        ));
        assert!(m.chars().count() < 300, "{}", m.len());
        assert!(m.starts_with("error in p.json: unknown field `kkk"), "{m}");
        assert!(m.contains("999923 characters left out") && m.ends_with("`, expected x"));
        let many = "word ".repeat(2000);
        let m = for_terminal(&many);
        assert!(m.chars().count() <= MAX_MESSAGE_CHARS + 40, "{}", m.len());
        assert!(m.ends_with("more characters)"), "{m}");
    }
}
