//! The commands' standard output, written through one handle: a closed pipe (`isph run ... |
//! head -c 0`) ends the printing quietly, not the command. The work goes on (every output file
//! is still written) and the exit code is the work's, 0 when it succeeds, as `ripgrep` does.

use crate::error::{Error, Result};
use std::fmt::Display;
use std::io::{ErrorKind, Write};

/// Lines to standard output (or any writer, for tests).
pub struct Console {
    out: Box<dyn Write>,
    closed: bool,
}

impl Console {
    /// The process's standard output.
    pub fn stdout() -> Self {
        Self::new(std::io::stdout().lock())
    }

    /// Lines to `out`.
    pub fn new(out: impl Write + 'static) -> Self {
        Self {
            out: Box::new(out),
            closed: false,
        }
    }

    /// Writes `text` and a newline. A reader that went away (broken pipe) drops this line and
    /// every later one without an error; any other failure is an error naming standard output.
    pub fn line(&mut self, text: impl Display) -> Result<()> {
        if self.closed {
            return Ok(());
        }
        match writeln!(self.out, "{text}").and_then(|()| self.out.flush()) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            Err(e) => Err(Error::Io {
                path: "standard output".into(),
                source: e,
            }),
        }
    }

    /// True once the reader has gone away.
    pub fn is_closed(&self) -> bool {
        self.closed
    }
}

/// A line to standard error (warnings, the final error): a closed standard error is ignored
/// rather than a panic, as `eprintln!` would.
pub fn warn_line(text: impl Display) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// A number on the console, written by `format`; a missing one, or one that is not finite, is
/// `n/a` (an empty field in CSV files, `null` in JSON).
pub fn number(x: Option<f64>, format: impl Fn(f64) -> String) -> String {
    match x {
        Some(v) if v.is_finite() => format(v),
        _ => "n/a".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer whose reader has gone away.
    struct Closed;

    impl Write for Closed {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A writer that fails otherwise (a full disk).
    struct Full;

    impl Write for Full {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("no space left on device"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_broken_pipe_ends_the_printing_quietly_and_other_failures_are_errors() {
        let mut c = Console::new(Closed);
        assert!(c.line("one").is_ok() && c.is_closed());
        assert!(c.line("two").is_ok());
        let err = Console::new(Full).line("one").unwrap_err();
        assert!(err.to_string().contains("standard output"), "{err}");
    }
}
