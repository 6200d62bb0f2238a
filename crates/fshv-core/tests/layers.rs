//! The crate's layers (lib.rs, "Layers, bottom up") held by a test that reads the
//! sources: a module may name (`use crate::…`, `crate::…`, `super::…` paths) only modules
//! of its own layer or below, the crate's top-level modules import each other in no
//! cycle, and neither do the modules inside one directory module (hil's server, session
//! and stats once did). The control layer matters most: firmware embeds it, so it must
//! not reach the sea, the plant or the simulator.
//!
//! What is read is code: comments (so doc links), string and char literals and
//! `#[cfg(test)]` items are left out, since tests may use any layer and are not built into
//! the library. A name the parent module re-exports (`super::Item`) counts as the
//! parent's, so only a child module named in the path (`super::server::Rate`) makes an
//! edge between siblings.
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules, bottom up; a module may import from its own layer and those
/// before it. Every module under src/ must be listed.
const LAYERS: &[&[&str]] = &[
    // scalars, heap-free errors, fields walked by name: used by everything
    &["real", "error", "fields"],
    // the vessel and servo equations, eqs. (1)–(12)
    &["model"],
    // the controllers: what firmware embeds
    &["control"],
    // waves (MODEL.md §8, §14)
    &["sea"],
    // flap limits, sensors (MODEL.md §12, §13)
    &["plant"],
    // run metrics (they count the plant's flap limits)
    &["metrics"],
    // the multi-rate scheme of MODEL.md §9
    &["sim"],
    // Monte Carlo batches of sim runs
    &["batch"],
    // the plant in the loop over UDP
    &["hil"],
];

/// Items of the crate root that modules may name by `crate::Name`, and their module.
const ROOT_ITEMS: &[(&str, &str)] = &[
    ("Error", "error"),
    ("Real", "real"),
    ("impl_fields", "fields"),
];

/// The pre-0.2 root paths: re-exported for downstream code only.
const PRE_0_2: &[&str] = &["spreading", "sensors", "flap_limits", "FlapLimits"];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// `src` with comments removed and string and char literals emptied.
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    // the `r` of a raw string starts a token, or follows the `b` that does (br"…")
    let starts_in_word = |i: usize| {
        let before = |k: usize| i >= k && ident(c[i - k]);
        before(1) && (c[i - 1] != 'b' || before(2))
    };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r' && !starts_in_word(i) && matches!(next, Some('"' | '#')) {
            // a raw string r"…", r#"…"# (or a raw identifier r#name, kept)
            let mut j = i + 1;
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            j += 1;
            while j < c.len() && !(c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#')))
            {
                j += 1;
            }
            i = j + 1 + hashes;
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // a char literal ('x', '\n', '\'', '\u{…}'); otherwise a lifetime, kept
            i += if next == Some('\\') { 3 } else { 2 };
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// `code` without its `#[cfg(test)]` items, and the child modules they declare out of line
/// (`#[cfg(test)] mod tests;`), which are test code too.
fn without_tests(code: &str) -> (String, Vec<String>) {
    const ATTR: &str = "#[cfg(test)]";
    let (mut out, mut test_mods, mut rest) = (String::new(), Vec::new(), code);
    while let Some(at) = rest.find(ATTR) {
        out.push_str(&rest[..at]);
        let b = rest.as_bytes();
        let (mut i, mut depth) = (at + ATTR.len(), 0i32);
        // the item ends at its `;` or its body's closing brace, outside () and []
        while i < b.len() {
            match b[i] {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b';' if depth == 0 => break,
                b'{' if depth == 0 => {
                    let mut braces = 0;
                    while i < b.len() {
                        braces += (b[i] == b'{') as i32 - (b[i] == b'}') as i32;
                        if braces == 0 {
                            break;
                        }
                        i += 1;
                    }
                    break;
                }
                _ => {}
            }
            i += 1;
        }
        let item = &rest[at + ATTR.len()..i.min(b.len())];
        let words: Vec<&str> = item.split_whitespace().collect();
        if let ["mod", name] | ["pub", "mod", name] = words[..] {
            test_mods.push(name.to_string());
        }
        rest = &rest[(i + 1).min(rest.len())..];
    }
    out.push_str(rest);
    (out, test_mods)
}

/// Identifiers, `::` and single punctuation characters.
fn tokens(code: &str) -> Vec<String> {
    let c: Vec<char> = code.chars().collect();
    let mut t = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i].is_alphanumeric() || c[i] == '_' || c[i] == '$' {
            let s = i;
            i += 1;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            t.push(
                c[s..i]
                    .iter()
                    .collect::<String>()
                    .replace("$crate", "crate"),
            );
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            t.push("::".into());
            i += 2;
        } else {
            if !c[i].is_whitespace() {
                t.push(c[i].to_string());
            }
            i += 1;
        }
    }
    t
}

/// The paths starting at `t[i]` (after `prefix`), a `{…}` group giving one per item.
fn paths_at(t: &[String], mut i: usize, mut prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    loop {
        match t.get(i).map(String::as_str) {
            Some("{") => {
                let mut depth = 0;
                let mut start = true;
                for j in i..t.len() {
                    match t[j].as_str() {
                        "{" => depth += 1,
                        "}" => depth -= 1,
                        "," if depth == 1 => start = true,
                        _ if start && depth == 1 => {
                            start = false;
                            paths_at(t, j, prefix.clone(), out);
                        }
                        _ => {}
                    }
                    if depth == 0 {
                        break;
                    }
                }
                return;
            }
            Some(s) if s.chars().all(|ch| ch.is_alphanumeric() || ch == '_') => {
                if s != "self" {
                    prefix.push(s.to_string());
                }
                if t.get(i + 1).map(String::as_str) != Some("::") {
                    break;
                }
                i += 2;
            }
            _ => break,
        }
    }
    out.push(prefix);
}

/// The absolute module paths named in the code of module `module` (e.g. [hil, session]).
fn named_paths(module: &[String], code: &str) -> Vec<Vec<String>> {
    let t = tokens(code);
    let mut out = Vec::new();
    for i in 0..t.len() {
        let at_start = i == 0 || t[i - 1] != "::";
        if !at_start || t.get(i + 1).map(String::as_str) != Some("::") {
            continue;
        }
        let (mut base, mut j) = match t[i].as_str() {
            "crate" => (Vec::new(), i + 2),
            "self" => (module.to_vec(), i + 2),
            "super" => (module[..module.len().saturating_sub(1)].to_vec(), i + 2),
            _ => continue,
        };
        while t.get(j).map(String::as_str) == Some("super")
            && t.get(j + 1).map(|s| &s[..]) == Some("::")
        {
            base.pop();
            j += 2;
        }
        paths_at(&t, j, base, &mut out);
    }
    out
}

/// The module of a file under src/: `a/b.rs` and `a/b/mod.rs` are [a, b].
fn module_of(rel: &str) -> Vec<String> {
    let mut m: Vec<String> = rel
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if m.last().map(String::as_str) == Some("mod") {
        m.pop();
    }
    m
}

/// A cycle of `graph`, if it has one, as the nodes along it.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|p| p == n) {
            let mut c = path[k..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if !done.insert(n.to_string()) {
            return None;
        }
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

/// Every breach of the layering in `files` (paths relative to src/, and their sources).
fn violations(files: &[(String, String)]) -> Vec<String> {
    let mut bad = Vec::new();
    let mut code = BTreeMap::new();
    let mut test_only: BTreeSet<Vec<String>> = BTreeSet::new();
    for (rel, src) in files.iter().filter(|(rel, _)| rel != "lib.rs") {
        let m = module_of(rel);
        let (c, tests) = without_tests(&code_only(src));
        test_only.extend(tests.into_iter().map(|t| [m.clone(), vec![t]].concat()));
        code.insert(rel.clone(), (m, c));
    }
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut inner: BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (rel, (m, c)) in &code {
        if test_only.iter().any(|t| m.starts_with(t)) {
            continue;
        }
        let Some(from) = layer_of(&m[0]) else {
            bad.push(format!(
                "src/{rel}: module `{}` is in no layer of LAYERS",
                m[0]
            ));
            continue;
        };
        for p in named_paths(m, c) {
            let Some(first) = p.first() else { continue };
            let target = ROOT_ITEMS
                .iter()
                .find(|(item, _)| item == first)
                .map_or(first.as_str(), |(_, module)| module);
            let Some(to) = layer_of(target) else {
                let why = if PRE_0_2.contains(&target) {
                    "a pre-0.2 path, kept for downstream code only"
                } else {
                    "in no layer of LAYERS"
                };
                bad.push(format!("src/{rel}: `crate::{}` is {why}", p.join("::")));
                continue;
            };
            if to > from {
                bad.push(format!(
                    "src/{rel}: {} (layer {from}) imports `crate::{}` from {target} (layer {to}) above it",
                    m[0],
                    p.join("::")
                ));
            }
            if target != m[0] {
                top.entry(m[0].clone())
                    .or_default()
                    .insert(target.to_string());
            }
            // siblings: m = [..parent, child, ..], p = [..parent, other, ..]
            for depth in 1..m.len() {
                let (parent, child) = (&m[..depth], &m[depth]);
                let is_module = |name: &String| {
                    let under = [parent, &[name.clone()][..]].concat();
                    code.values().any(|(n, _)| n.starts_with(&under))
                };
                if p.len() > depth
                    && p.starts_with(parent)
                    && &p[depth] != child
                    && is_module(&p[depth])
                {
                    let g = inner.entry(parent.to_vec()).or_default();
                    g.entry(child.clone()).or_default().insert(p[depth].clone());
                }
            }
        }
    }
    if let Some(c) = cycle(&top) {
        bad.push(format!(
            "the top-level modules import each other in a cycle: {}",
            c.join(" → ")
        ));
    }
    for (parent, g) in &inner {
        if let Some(c) = cycle(g) {
            bad.push(format!(
                "inside {}: a cycle {}",
                parent.join("::"),
                c.join(" → ")
            ));
        }
    }
    bad
}

fn read_sources(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            read_sources(&p, root, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.push((rel, std::fs::read_to_string(&p).unwrap()));
        }
    }
}

#[test]
fn every_module_imports_only_its_layer_and_those_below_without_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    read_sources(&src, &src, &mut files);
    assert!(
        files.len() > 30,
        "read {} files under {}",
        files.len(),
        src.display()
    );
    let bad = violations(&files);
    assert!(
        bad.is_empty(),
        "the layers are breached:\n{}",
        bad.join("\n")
    );
}

fn check(files: &[(&str, &str)]) -> Vec<String> {
    let files: Vec<_> = files
        .iter()
        .map(|(p, s)| (p.to_string(), s.to_string()))
        .collect();
    violations(&files)
}

#[test]
fn the_check_refuses_an_import_from_above_however_it_is_written() {
    for (path, src, names) in [
        ("control/mod.rs", "use crate::sea::Spectrum;", "sea"),
        (
            "control/rise.rs",
            "fn f() -> crate::sim::Simulator { todo!() }",
            "sim",
        ),
        (
            "model.rs",
            "use crate::{real::Real, control::{Gains, StepFast}};",
            "control",
        ),
        (
            "error.rs",
            "use crate::{self as c, model::{self}};",
            "model",
        ),
        ("sea/field.rs", "use super::super::sim::Simulator;", "sim"),
        ("fields.rs", "impl $crate::model::Vessel {}", "model"),
        ("control/dob.rs", "use crate::FlapLimits;", "pre-0.2"),
        ("sim/mod.rs", "use crate::sensors::Sensors;", "pre-0.2"),
        ("sim/mod.rs", "use crate::nowhere::Thing;", "nowhere"),
        ("foo.rs", "", "`foo` is in no layer"),
    ] {
        let bad = check(&[(path, src)]);
        assert!(!bad.is_empty(), "{path}: {src}: passed");
        assert!(
            bad.iter().all(|b| b.contains(names)),
            "{path}: {src}: {bad:?}"
        );
    }
}

#[test]
fn the_check_ignores_comments_literals_and_tests() {
    let src = r##"
        // crate::sim
        /// [`Log`](crate::sim::Log) /* crate::batch */
        const S: &str = "crate::sim::Simulator";
        const R: &str = r#"crate::hil"#;
        const C: char = '"'; fn f<'a>(x: &'a str) {}
        use crate::model::Vessel;
        #[cfg(test)]
        fn oracle(x: [f64; 2]) -> crate::sim::Simulator { todo!() }
        #[cfg(test)]
        mod tests { use crate::sim::Simulator; fn g() { let _ = "}"; } }
        #[cfg(test)]
        mod more;
        pub(super) fn h() -> crate::error::Result<()> { Ok(()) }
    "##;
    assert_eq!(check(&[("control/mod.rs", src)]), Vec::<String>::new());
    let test_module = ("control/more.rs", "use crate::sim::Simulator;");
    assert_eq!(
        check(&[("control/mod.rs", src), test_module]),
        Vec::<String>::new()
    );
}

#[test]
fn the_check_refuses_cycles_between_siblings_and_top_level_modules() {
    let hil = check(&[
        ("hil/server.rs", "pub use super::session::PlantLoop;"),
        ("hil/session.rs", "use super::stats::Record;"),
        ("hil/stats.rs", "use crate::hil::server::Rate;"),
    ]);
    assert_eq!(hil.len(), 1, "{hil:?}");
    assert!(hil[0].contains("inside hil"), "{hil:?}");
    // names the parent re-exports, or its own items, are the parent's: no edge
    let parent = check(&[
        ("hil/mod.rs", "mod server; mod session; fn buffer() {}"),
        ("hil/server.rs", "use super::session::PlantLoop;"),
        ("hil/session.rs", "use super::buffer;"),
    ]);
    assert_eq!(parent, Vec::<String>::new());
    let top = check(&[
        ("real.rs", "use crate::error::Error;"),
        ("error.rs", "use crate::Real;"),
    ]);
    assert_eq!(top.len(), 1, "{top:?}");
    assert!(top[0].contains("top-level"), "{top:?}");
}
