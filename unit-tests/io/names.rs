//! Unit tests of [`frfkit::io::names`].

#![allow(unused_imports)]

pub use frfkit::io::names::*;
pub(crate) use std::path::Path;

mod tests {
    use super::*;

    #[test]
    fn colliding_file_names_get_their_folders() {
        let p = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(distinct_labels(&p(&["a/x.json", "b/y.json"])), ["x.json", "y.json"]);
        assert_eq!(
            distinct_labels(&p(&["runs/r0.60/g.json", "runs/r2.10/g.json", "h.json"])),
            ["r0.60/g.json", "r2.10/g.json", "h.json"]
        );
        assert_eq!(distinct_labels(&p(&["a/c/g.json", "b/c/g.json"])), ["a/c/g.json", "b/c/g.json"]);
        assert_eq!(file_name("dir/f.json"), "f.json");
        assert_eq!(file_name("-"), "-");
    }
}
