//! The `rig` command's standard output, which ends quietly when its reader
//! goes away.
//!
//! Why not `println!`: it panics ("failed printing to stdout: Broken
//! pipe") when the reader has closed the pipe, as `rig run … | head -1`
//! does. Rust ignores SIGPIPE, so the write fails instead of killing the
//! process; here that failure ends the output, and the command finishes
//! with its own exit code.
//!
//! Invariant: writing a line never panics and never fails the command.

use std::io::Write;

/// Standard output, line by line, until the reader is gone.
#[derive(Debug, Default)]
pub struct Stdout {
    /// The reader has gone (or stdout failed): nothing more is written.
    closed: bool,
}

impl Stdout {
    /// Standard output, open.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one line, flushed, so a reader sees it as it happens.
    pub fn line(&mut self, line: std::fmt::Arguments<'_>) {
        self.write(|out| writeln!(out, "{line}"));
    }

    /// Writes `text` as it is.
    pub fn text(&mut self, text: &str) {
        self.write(|out| out.write_all(text.as_bytes()));
    }

    fn write(&mut self, what: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) {
        if self.closed {
            return;
        }
        let mut out = std::io::stdout().lock();
        if let Err(e) = what(&mut out).and_then(|()| out.flush()) {
            self.closed = true;
            // A closed pipe is the reader's choice; anything else is worth
            // a word on stderr.
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                let _ = writeln!(
                    std::io::stderr(),
                    "warning: stdout failed ({e}); the rest of the output is dropped"
                );
            }
        }
    }
}
