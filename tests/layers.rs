//! The layer rule of the library, read from its sources (docs/ARCHITECTURE.md):
//! model → kinematics → robot → trajectory/resolver → config/IO → plan → plot/view →
//! CLI/Python. A core module (the first four layers) imports only core modules of its own
//! layer or below, the core modules import each other without a circle, and no core
//! module (outside its tests) holds a TOML key.

use crate::util::rust_files;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The core modules in the order of docs/ARCHITECTURE.md: (layer, position in its row).
/// A module may import a module of a lower layer, or of its own layer listed before it.
/// Layers: 0 helpers, 1 model, 2 kinematics, 3 robot, 4 trajectory, collision geometry
/// (its obstacles move along trajectories) and resolver.
const CORE: &[(&str, (u8, u8))] = &[
    ("fastmath", (0, 0)),
    ("isa", (0, 1)),
    ("vec2", (0, 2)),
    ("hugepages", (0, 3)),
    ("error/kinematics", (0, 4)),
    ("joints", (1, 0)),
    ("pose", (1, 1)),
    ("arm", (1, 2)),
    ("fk", (2, 0)),
    ("jacobian", (2, 1)),
    ("ik", (2, 2)),
    ("singularity", (2, 3)),
    ("chain", (2, 4)),
    ("robot", (3, 0)),
    ("trajectory", (4, 0)),
    ("collision", (4, 1)),
    ("joint_trajectory", (4, 2)),
    ("time_optimal", (4, 3)),
    ("resolver", (4, 4)),
];

/// The crate root's re-exports (`crate::Joints`) and the module each comes from.
const ROOT_NAMES: &[(&str, &str)] = &[
    ("Arm", "arm"),
    ("Geometry", "arm"),
    ("JointLimit", "joints"),
    ("Error", "error"),
    ("Result", "error"),
    ("KinematicsError", "error/kinematics"),
    ("Branch", "ik"),
    ("Sign", "ik"),
    ("wrap_to_pi", "joints"),
    ("Joints", "joints"),
    ("Pose", "pose"),
    ("Rpy", "pose"),
];

/// The first segment of a config table: a string literal of a core module holding
/// `<table>.<key>` or `[<table>]` names a TOML key.
const TABLES: &[&str] = &[
    "robot",
    "trajectory",
    "candidates",
    "weights",
    "dp",
    "qp",
    "constraints",
    "velocity",
    "online",
    "resolver",
    "output",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The module node of a file: its top-level module (`resolver/dp/kernel.rs` →
/// `resolver`), or `error/<sub>` under `error/`.
fn node_of_file(rel: &Path) -> String {
    let parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    match parts.as_slice() {
        [e, sub, ..] if e == "error" && sub != "mod" => format!("error/{sub}"),
        [first, ..] => first.clone(),
        [] => unreachable!(),
    }
}

/// The module node an import path (the segments after `crate::`) points at.
fn node_of_import(segments: &[&str]) -> String {
    match segments {
        ["error", sub, ..] if sub.chars().next().is_some_and(|c| c.is_lowercase()) => {
            format!("error/{sub}")
        }
        [first, ..] if first.chars().next().is_some_and(|c| c.is_lowercase()) => {
            match ROOT_NAMES.iter().find(|(n, _)| n == first) {
                Some((_, m)) => m.to_string(),
                None => first.to_string(),
            }
        }
        [first, ..] => match ROOT_NAMES.iter().find(|(n, _)| n == first) {
            Some((_, m)) => m.to_string(),
            None => panic!("crate::{first}: a root name this test does not know; add it"),
        },
        [] => unreachable!(),
    }
}

/// `text` without comments and without `#[cfg(test)]` / `#[cfg(all(test, ..))]` items
/// (a test module or function, to the end of its braces). String literals are kept.
fn code_outside_tests(text: &str) -> String {
    let mut code = String::new();
    for line in text.lines() {
        // Cut a `//` comment that is not inside a string literal.
        let mut in_str = false;
        let mut prev = ' ';
        let mut cut = line.len();
        for (i, c) in line.char_indices() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            }
            if !in_str && c == '/' && prev == '/' {
                cut = i - 1;
                break;
            }
            prev = c;
        }
        code.push_str(&line[..cut]);
        code.push('\n');
    }
    let mut out = String::new();
    let mut rest = code.as_str();
    while let Some(at) = ["#[cfg(test)]", "#[cfg(all(test"]
        .iter()
        .filter_map(|m| rest.find(m))
        .min()
    {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        // The item ends at `;` (a `mod tests;` declaration) or at its closing brace.
        let open = after.find('{');
        let semi = after.find(';');
        match (open, semi) {
            (_, Some(s)) if open.is_none_or(|o| s < o) => rest = &after[s + 1..],
            (Some(o), _) => {
                let mut depth = 0usize;
                let mut end = after.len();
                for (i, c) in after[o..].char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = o + i + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                rest = &after[end..];
            }
            _ => rest = "",
        }
    }
    out.push_str(rest);
    out
}

/// The `crate::` paths of `code`, grouped imports (`crate::{a, b::C}`) split.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().last();
        rest = &rest[at + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // `mycrate::`, `$crate::`
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let item = item.trim();
                if !item.is_empty() {
                    out.push(item.to_string());
                }
            }
        } else {
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            out.push(rest[..end].to_string());
        }
    }
    out
}

/// The string literals of `code` (plain `"…"`, escapes kept).
fn string_literals(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    let mut prev = ' ';
    for c in code.chars() {
        match (&mut cur, c) {
            (None, '"') if prev != '\'' => cur = Some(String::new()),
            (Some(s), '"') if prev != '\\' => {
                out.push(std::mem::take(s));
                cur = None;
            }
            (Some(s), c) => s.push(c),
            (None, _) => {}
        }
        prev = if prev == '\\' && c == '\\' { ' ' } else { c };
    }
    out
}

/// The TOML keys a string literal names (`robot.limits`, `[candidates]`).
fn toml_keys(s: &str) -> Vec<String> {
    let mut found = Vec::new();
    for t in TABLES {
        for (i, _) in s.match_indices(t) {
            let before = s[..i].chars().last();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let after = &s[i + t.len()..];
            let key = after
                .strip_prefix('.')
                .is_some_and(|a| a.chars().next().is_some_and(|c| c.is_ascii_lowercase()));
            let header = before == Some('[') && after.starts_with(']');
            if key || header {
                found.push(format!("{t}{}", &after[..after.len().min(24)]));
            }
        }
    }
    found
}

/// Per core node, the nodes it imports (outside tests), and the violations found.
fn scan() -> (BTreeMap<String, BTreeSet<String>>, Vec<String>) {
    let rank: BTreeMap<&str, (u8, u8)> = CORE.iter().copied().collect();
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut bad = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(src()).unwrap();
        let node = node_of_file(rel);
        let Some(&r) = rank.get(node.as_str()) else {
            continue;
        };
        // A file of tests (`mod tests;` under `#[cfg(test)]`) is not library code.
        if rel.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let code = code_outside_tests(&std::fs::read_to_string(f).unwrap());
        for p in crate_paths(&code) {
            let segments: Vec<&str> = p.split("::").filter(|s| !s.is_empty()).collect();
            if segments.is_empty() || segments[0] == "self" {
                continue;
            }
            let to = node_of_import(&segments);
            if to == node {
                continue;
            }
            match rank.get(to.as_str()) {
                None => bad.push(format!(
                    "{}: imports crate::{p}, which is above the core",
                    rel.display()
                )),
                Some(&rt) if rt > r => bad.push(format!(
                    "{}: imports crate::{p}: {to} {rt:?} is not before {node} {r:?} (layer, position)",
                    rel.display()
                )),
                Some(_) => {
                    graph.entry(node.clone()).or_default().insert(to);
                }
            }
        }
        for s in string_literals(&code) {
            for k in toml_keys(&s) {
                bad.push(format!("{}: TOML key `{k}` in \"{s}\"", rel.display()));
            }
        }
    }
    (graph, bad)
}

/// A circle of `graph`, if it has one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(n) {
            Some(2) => return None,
            Some(1) => {
                let from = stack.iter().position(|s| s == n).unwrap_or(0);
                let mut c = stack[from..].to_vec();
                c.push(n.to_string());
                return Some(c);
            }
            _ => {}
        }
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, graph, state, stack) {
                return Some(c);
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if let Some(c) = visit(n, graph, &mut state, &mut Vec::new()) {
            return Some(c);
        }
    }
    None
}

#[test]
fn core_modules_import_only_their_layer_or_below_and_hold_no_toml_key() {
    let (_, bad) = scan();
    assert!(
        bad.is_empty(),
        "{} violations:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn core_modules_import_each_other_without_a_circle() {
    let (graph, _) = scan();
    // The scan saw the core (a renamed directory would make this test vacuous).
    for n in ["ik", "robot", "resolver", "trajectory"] {
        assert!(graph.contains_key(n), "{n} imports nothing? {graph:?}");
    }
    assert_eq!(find_cycle(&graph), None, "{graph:?}");
}

/// The checker itself: each rule fires on a sample that breaks it.
#[test]
fn the_checker_sees_each_kind_of_violation() {
    let code = code_outside_tests(
        "use crate::config::Plan; // crate::plot in a comment\n\
         fn f() { let k = \"robot.limits[0]\"; let t = \"[candidates]\"; }\n\
         #[cfg(test)]\nmod tests { use crate::cli; }\n",
    );
    assert_eq!(crate_paths(&code), ["config::Plan"]);
    let keys: Vec<String> = string_literals(&code)
        .iter()
        .flat_map(|s| toml_keys(s))
        .collect();
    assert_eq!(keys.len(), 2, "{keys:?}");
    assert!(toml_keys("QpSettings::max_joint_speed[0] and trajectory.csv").len() == 1);
    assert_eq!(
        crate_paths("use crate::{arm::Arm, Joints};"),
        ["arm::Arm", "Joints"]
    );
    assert_eq!(node_of_import(&["Joints"]), "joints");
    assert_eq!(
        node_of_import(&["error", "kinematics", "X"]),
        "error/kinematics"
    );
    assert_eq!(node_of_import(&["error", "Error"]), "error");
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    assert_eq!(find_cycle(&g), None);
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(
        find_cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}
