//! The subcommands, one file each; `main.rs` parses arguments and dispatches here.

pub mod bake;
pub mod batch;
pub mod device;
pub mod inspect;
pub mod live;
pub mod progress;
pub mod render;
pub mod sequence;
pub mod study;
pub mod tonemap;
pub mod viewer;
pub mod watch;

/// `text` as it may reach a terminal: control characters (an escape sequence in a file name,
/// a carriage return) written as `\x1b`, `\r`…, so a hostile path cannot move the cursor,
/// recolour or rewrite what was printed. Line breaks and tabs stay.
pub fn terminal_safe(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\n' | '\t' => out.push(c),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => out.push_str(&format!("\\x{:02x}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn control_characters_are_written_out() {
        assert_eq!(
            super::terminal_safe("a\u{1b}[2Jb\rc\u{7f}\n\td é"),
            "a\\x1b[2Jb\\rc\\x7f\n\td é"
        );
    }
}
