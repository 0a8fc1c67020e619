//! Short names of input files for labels (legends, notes), and input text clipped for error
//! lines.

use std::path::Path;

/// The file name of `path` (the whole `path` if it has none, e.g. `-`).
pub fn file_name(path: &str) -> String {
    Path::new(path).file_name().map_or(path.to_string(), |n| n.to_string_lossy().into_owned())
}

/// One label per path: its file name, or where file names collide (one folder per operating
/// point holding the same file names), the shortest trailing part of the path that tells them
/// apart (`r0.60/estimated-frf.json`; `.`, `..` and the root are not parts); paths that no
/// trailing part tells apart keep the whole path.
pub fn distinct_labels(paths: &[String]) -> Vec<String> {
    let parts: Vec<Vec<String>> = paths
        .iter()
        .map(|p| {
            Path::new(p)
                .components()
                .filter(|c| matches!(c, std::path::Component::Normal(_)))
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect()
        })
        .collect();
    let tail = |k: usize, n: usize| -> String {
        let p = &parts[k];
        if p.is_empty() { paths[k].clone() } else { p[p.len().saturating_sub(n)..].join("/") }
    };
    (0..paths.len())
        .map(|k| {
            let most = parts[k].len().max(1);
            (1..=most)
                .find(|&n| (0..paths.len()).all(|j| j == k || tail(j, n) != tail(k, n)))
                .map_or_else(|| paths[k].clone(), |n| tail(k, n))
        })
        .collect()
}

/// The most characters of input text an error line quotes.
pub const QUOTED_CHARS: usize = 48;

/// Input text for an error line: `text` itself when short, else its first [`QUOTED_CHARS`]
/// characters and how long it is (`'1.0e3xxxx…' (20971520 bytes)`), so a 20 MB field does not
/// become a 20 MB error line.
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(QUOTED_CHARS) {
        None => text.to_string(),
        Some((end, _)) => format!("{}… ({} bytes)", &text[..end], text.len()),
    }
}

/// A list of names for an error line: all of them when they are short, else those that fit
/// in [`LISTED_CHARS`] characters and how many more (each name clipped; the first always shown).
pub fn clip_list(names: &[String]) -> String {
    let mut head: Vec<String> = Vec::new();
    let mut used = 0;
    for n in names {
        let c = clip(n);
        used += c.chars().count() + 2;
        if !head.is_empty() && used > LISTED_CHARS {
            break;
        }
        head.push(c);
    }
    match names.len() - head.len() {
        0 => head.join(", "),
        more => format!("{}, … ({more} more)", head.join(", ")),
    }
}

/// The most characters a list of names takes in an error line.
pub const LISTED_CHARS: usize = 80;
