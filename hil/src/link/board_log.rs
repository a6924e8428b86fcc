//! A board's log lines on the host: the agent's text lines as they come,
//! and a board image's raw defmt frames decoded with the defmt table of the
//! image's ELF (`defmt_decoder`).
//!
//! What it must not know: the link's lockstep, where the lines go.
//!
//! Invariants: every frame gives a line, never a panic; a frame that does
//! not decode (no table, another image's table, damaged bytes) gives a
//! placeholder that says its length and how to decode it.

use std::path::Path;

use defmt_decoder::Table;
use emergent_firmware::wire::LogLevel;

use crate::signals::{BoardLog, BoardLogLevel};

/// The defmt table of the ELF at `path`, or why there is none.
pub fn load_table(path: &Path) -> Result<Table, String> {
    let elf = std::fs::read(path).map_err(|e| format!("cannot read the ELF: {e}"))?;
    match Table::parse(&elf) {
        Ok(Some(table)) => Ok(table),
        Ok(None) => Err("the ELF has no defmt table (no .defmt section)".into()),
        Err(e) => Err(format!("no defmt table in the ELF: {e}")),
    }
}

/// A text line the agent sent.
pub fn text_line(level: LogLevel, text: &str) -> BoardLog {
    BoardLog {
        level: match level {
            LogLevel::Error => BoardLogLevel::Error,
            LogLevel::Warn => BoardLogLevel::Warn,
            LogLevel::Info => BoardLogLevel::Info,
            LogLevel::Debug => BoardLogLevel::Debug,
        },
        text: text.into(),
    }
}

/// The line of one raw defmt frame, decoded with `table`.
pub fn defmt_line(table: Option<&Table>, frame: &[u8]) -> BoardLog {
    let Some(table) = table else {
        return placeholder(
            frame,
            "no defmt table: pass the board image's ELF (--defmt-elf)",
        );
    };
    match table.decode(frame) {
        Ok((decoded, used)) if used == frame.len() => BoardLog {
            level: match decoded.level() {
                Some(defmt_parser::Level::Error) => BoardLogLevel::Error,
                Some(defmt_parser::Level::Warn) => BoardLogLevel::Warn,
                // `println!` has no level: a line for people, as `info!`.
                Some(defmt_parser::Level::Info) | None => BoardLogLevel::Info,
                Some(defmt_parser::Level::Debug) => BoardLogLevel::Debug,
                Some(defmt_parser::Level::Trace) => BoardLogLevel::Trace,
            },
            text: decoded.display_message().to_string(),
        },
        Ok((_, used)) => placeholder(
            frame,
            &format!(
                "{} bytes left over: is the defmt ELF the board's image?",
                frame.len() - used
            ),
        ),
        Err(e) => placeholder(frame, &format!("{e}: is the defmt ELF the board's image?")),
    }
}

fn placeholder(frame: &[u8], why: &str) -> BoardLog {
    BoardLog {
        level: BoardLogLevel::Warn,
        text: format!("[undecoded defmt frame of {} bytes; {why}]", frame.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of one `info!` line, as `Table::parse` would build it from
    /// an ELF (the table is plain data: its serde form is its layout).
    fn table() -> Table {
        serde_json::from_value(serde_json::json!({
            "timestamp": null,
            "entries": { "0": {
                "string": { "tag": "Info", "string": "board agent up: protocol {=u16}" },
                "raw_symbol": "",
            } },
            "bitflags": {},
            "encoding": "Raw",
        }))
        .expect("a table of one entry")
    }

    #[test]
    fn a_frame_decodes_to_its_level_and_message() {
        let line = defmt_line(Some(&table()), &[0, 0, 2, 0]);
        assert_eq!(line.level, BoardLogLevel::Info);
        assert_eq!(line.text, "board agent up: protocol 2");
    }

    #[test]
    fn short_unknown_or_long_frames_and_a_missing_table_give_placeholders() {
        let table = table();
        for (frame, says) in [
            (&[][..], "unexpected end"),
            (&[0][..], "unexpected end"),
            (&[0, 0, 2][..], "unexpected end"),
            (&[9, 0, 2, 0][..], "malformed"),
            (&[0, 0, 2, 0, 7][..], "1 bytes left over"),
        ] {
            let line = defmt_line(Some(&table), frame);
            assert_eq!(line.level, BoardLogLevel::Warn, "{frame:?}");
            assert!(
                line.text
                    .starts_with(&format!("[undecoded defmt frame of {} bytes;", frame.len())),
                "{frame:?}: {}",
                line.text
            );
            assert!(line.text.contains(says), "{frame:?}: {}", line.text);
        }
        let line = defmt_line(None, &[0, 0, 2, 0]);
        assert_eq!(
            line.text,
            "[undecoded defmt frame of 4 bytes; no defmt table: pass the board image's ELF (--defmt-elf)]"
        );
    }

    #[test]
    fn a_file_that_is_no_elf_has_no_table() {
        let path = std::env::temp_dir().join(format!("not-an-elf-{}", std::process::id()));
        std::fs::write(&path, b"not an ELF").expect("a temp file");
        assert!(load_table(&path).is_err());
        let _ = std::fs::remove_file(&path);
        assert!(
            load_table(&path)
                .expect_err("gone")
                .starts_with("cannot read")
        );
    }
}
