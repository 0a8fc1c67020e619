//! Unit tests of [`frfkit::error`].

#![allow(unused_imports)]

pub use frfkit::error::*;
pub(crate) use std::fmt;
pub(crate) use std::path::Path;
pub(crate) use std::sync::Arc;

mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short_and_exact() {
        assert_eq!(show_number(1e-300), "1e-300");
        assert_eq!(show_number(-2.5e17), "-2.5e17");
        assert_eq!(show_number(0.1), "0.1");
        assert_eq!(show_number(123456.75), "123456.75");
        assert_eq!(show_number(0.0), "0");
        assert_eq!(show_rounded(3.080371422617096e53, 3), "3.080e53");
        assert_eq!(show_rounded(1.14064, 3), "1.141");
        for x in [1e-300, 3.0e-5, 1e15, 1.2345678901234567e200] {
            assert_eq!(show_number(x).parse::<f64>().unwrap(), x);
        }
    }

    #[test]
    fn io_errors_keep_their_cause_and_context_keeps_everything() {
        let cause = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "pipe closed");
        let e = Error::io(Path::new("out.json"), "write", &cause).with_field("out").context("run");
        assert_eq!(e.to_string(), "run: out.json: cannot write: pipe closed");
        assert_eq!(e.io_kind(), Some(std::io::ErrorKind::BrokenPipe));
        assert_eq!(e.field(), Some("out"));
        let source = std::error::Error::source(&e).expect("a source");
        assert_eq!(source.to_string(), "pipe closed");
        assert!(std::error::Error::source(&Error::data("x")).is_none());
    }

    #[test]
    fn messages_are_one_line_whatever_they_quote() {
        // found by the fuzzer: a newline inside `--lines` or a controller expression was
        // echoed into the error line
        let e = Error::usage("'tf(1\n;1' is not a number\r\u{1b}[31m").context("a\nb.json");
        assert_eq!(e.to_string(), "a\\nb.json: 'tf(1\\n;1' is not a number\\r\\u{1b}[31m");
        assert!(!e.to_string().contains(['\n', '\r', '\u{1b}']));
        assert_eq!(Error::data("plain – ünicode ok").to_string(), "plain – ünicode ok");
    }
}
