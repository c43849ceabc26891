//! Writing the CLI's text to standard output without panicking (`println!` panics with
//! "failed printing to stdout" when the reader has gone away or the device is full).
//!
//! [`write_stdout`] writes and flushes a string on the locked standard output and classifies a
//! failure: a broken pipe (`sim list | head -1`) becomes [`SimError::StdoutClosed`], which the
//! CLI should treat as a quiet, successful exit ([`SimError::is_stdout_closed`]); any other
//! failure (`> /dev/full`) becomes [`SimError::Write`] naming "standard output", an output
//! error (exit code 1).

use std::io::Write;

use crate::SimError;

/// The name standard output has in error messages.
pub const STDOUT_NAME: &str = "standard output";

/// Maps a write error on standard output to its [`SimError`]: [`SimError::StdoutClosed`] for a
/// broken pipe, else [`SimError::Write`] with the path [`STDOUT_NAME`].
pub fn classify_stdout_error(source: std::io::Error) -> SimError {
    if source.kind() == std::io::ErrorKind::BrokenPipe {
        SimError::StdoutClosed
    } else {
        SimError::Write {
            path: STDOUT_NAME.into(),
            source,
        }
    }
}

/// Writes all of `text` to `out` and flushes it, classifying failures as standard-output
/// errors ([`classify_stdout_error`]). [`write_stdout`] is this on the locked standard output.
///
/// # Errors
/// [`SimError::StdoutClosed`] or [`SimError::Write`].
pub fn write_to(mut out: impl Write, text: &str) -> Result<(), SimError> {
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(classify_stdout_error)
}

/// Writes all of `text` to standard output (locked, then flushed).
///
/// # Errors
/// [`SimError::StdoutClosed`] when the reader has closed the pipe (exit quietly, code 0);
/// [`SimError::Write`] naming "standard output" for anything else (exit code 1).
pub fn write_stdout(text: &str) -> Result<(), SimError> {
    write_to(std::io::stdout().lock(), text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails every write with `kind`.
    struct Failing(std::io::ErrorKind);

    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::new(self.0, "simulated"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn broken_pipe_on_stdout_is_a_quiet_stdout_closed() {
        let e = write_to(Failing(std::io::ErrorKind::BrokenPipe), "x\n").unwrap_err();
        assert!(matches!(e, SimError::StdoutClosed), "{e:?}");
        assert!(e.is_stdout_closed());
        assert!(!e.is_input_error());
    }

    #[test]
    fn full_stdout_is_an_output_error_naming_standard_output() {
        let e = write_to(Failing(std::io::ErrorKind::StorageFull), "x\n").unwrap_err();
        assert!(matches!(e, SimError::Write { .. }), "{e:?}");
        assert!(!e.is_stdout_closed() && !e.is_input_error());
        assert!(e.to_string().contains("standard output"), "{e}");
    }

    #[test]
    fn full_dev_full_is_an_output_error() {
        let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
            return;
        };
        let e = write_to(full, "x\n").unwrap_err();
        assert!(
            e.to_string().starts_with("cannot write standard output"),
            "{e}"
        );
    }

    #[test]
    fn successful_write_is_ok() {
        let mut buf = Vec::new();
        write_to(&mut buf, "hello\n").expect("writes");
        assert_eq!(buf, b"hello\n");
    }
}
