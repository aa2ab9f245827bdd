//! No source file of the library and binary (`src/`) nor of the Python crate
//! (`python/src/`) is over [`MAX_LINES`] non-test lines (issue 20, "Size and shape").
//!
//! Non-test lines: every line of the file except the lines of its test modules. A test
//! module is an attribute line `#[cfg(test)]` or `#[cfg(all(test, …))]` at the start of a
//! line, directly followed by a line `mod NAME {` at the start of a line; its lines run
//! from the attribute to the next line that is exactly `}` (rustfmt puts the module's
//! closing brace alone at column 0, and nothing inside the module at column 0). A test
//! module in its own file (`#[cfg(test)] mod tests;`) is a file of its own: files named
//! `tests.rs` are not counted. Doc comments, blank lines and everything else count.

use crate::util::rust_files;
use std::path::Path;

/// The most non-test lines a file may have.
const MAX_LINES: usize = 600;

/// Whether `line` opens a test module's attribute (see the module docs).
fn is_test_cfg(line: &str) -> bool {
    line == "#[cfg(test)]" || (line.starts_with("#[cfg(all(test,") && line.ends_with(")]"))
}

/// The non-test lines of `text` (module docs).
fn non_test_lines(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let mut count = 0;
    let mut i = 0;
    while i < lines.len() {
        let opens_module = is_test_cfg(lines[i].trim_end())
            && lines
                .get(i + 1)
                .is_some_and(|l| l.starts_with("mod ") && l.trim_end().ends_with('{'));
        if opens_module {
            i += 2;
            while i < lines.len() && lines[i] != "}" {
                i += 1;
            }
            i += 1; // the closing brace
            continue;
        }
        count += 1;
        i += 1;
    }
    count
}

/// The files under `dir` (relative to the crate) over [`MAX_LINES`] non-test lines, with
/// their counts; at least `min_files` files must be there (the walk found the tree).
fn files_over_the_limit(dir: &str, min_files: usize) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    assert!(
        files.len() >= min_files,
        "only {} files under {dir}/",
        files.len()
    );
    files
        .iter()
        .filter(|p| p.file_name().is_some_and(|n| n != "tests.rs"))
        .filter_map(|p| {
            let n = non_test_lines(&std::fs::read_to_string(p).unwrap());
            (n > MAX_LINES).then(|| format!("{}: {n}", p.strip_prefix(&root).unwrap().display()))
        })
        .collect()
}

#[test]
fn no_source_file_is_over_600_non_test_lines() {
    let over = files_over_the_limit("src", 50);
    assert!(
        over.is_empty(),
        "files of src/ over {MAX_LINES} non-test lines: {over:?}"
    );
}

#[test]
fn no_python_crate_file_is_over_600_non_test_lines() {
    let over = files_over_the_limit("python/src", 8);
    assert!(
        over.is_empty(),
        "files of python/src/ over {MAX_LINES} non-test lines: {over:?}"
    );
}

#[test]
fn test_modules_are_not_counted_and_everything_else_is() {
    let text = "//! Doc.\n\nfn a() {}\n#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n    }\n}\n\nfn b() {}\n#[cfg(all(test, feature = \"config\"))]\nmod more {\n}\n#[cfg(test)]\nmod tests;\n#[cfg(test)]\nfn helper() {}\n";
    // Counted: the doc, the blank line, fn a, the blank line, fn b, the one-line module
    // declaration with its attribute (2), and the test-only function with its attribute (2).
    assert_eq!(non_test_lines(text), 9);
    // Indented attributes are inside some item: counted.
    assert_eq!(non_test_lines("    #[cfg(test)]\n    mod x {\n    }\n"), 3);
    assert_eq!(non_test_lines(&"x\n".repeat(601)), 601);
}
