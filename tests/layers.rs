//! The import rule of `src/`: every `crate::`, `super::` and `self::` path (and `use child::…`
//! of a `mod child;`) resolved to the file it names; none may point up `ridesweep::LAYERS`, and
//! no files may import each other in a cycle. Unit tests (the items under `#[cfg(test)]`) may
//! reach anywhere. Also the sizes of the rooms: no source file over 800 lines, no function over 100.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 100;

/// One source file: its module path (`["road", "stream"]`; `[]` for lib.rs and main.rs) and its
/// code without the items under `#[cfg(test)]`, those and comments blanked so byte offsets
/// still give line numbers.
struct Source {
    path: PathBuf,
    module: Vec<String>,
    code: String,
}

fn sources(src: &Path) -> Vec<Source> {
    let mut files = Vec::new();
    collect(src, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut module: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
            if module.last().is_some_and(|m| m == "mod")
                || (module.len() == 1 && ["lib", "main"].contains(&module[0].as_str()))
            {
                module.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let code = without_test_items(&code_only(&text));
            Source { path, module, code }
        })
        .collect()
}

/// `code` with each item under `#[cfg(test)]` blanked (to its `;`, or its braces' close),
/// newlines kept: what follows such an item is checked like the rest of the file.
fn without_test_items(code: &str) -> String {
    let mut out = code.as_bytes().to_vec();
    let attribute = "#[cfg(test)]";
    for (k, _) in code.match_indices(attribute) {
        let rest = &code.as_bytes()[k + attribute.len()..];
        let end = match rest.iter().position(|&b| b == b';' || b == b'{') {
            Some(p) if rest[p] == b';' => k + attribute.len() + p + 1,
            Some(p) => matching_brace(code.as_bytes(), k + attribute.len() + p).map_or(code.len(), |c| c + 1),
            None => code.len(),
        };
        for c in &mut out[k..end] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    }
    String::from_utf8(out).expect("blanking ASCII keeps UTF-8")
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a Rust file with comments, string contents and char literals blanked to spaces
/// (newlines kept, so byte offsets still give line numbers): paths and braces in them are not code.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut k = 0;
    while k < b.len() {
        let ident_before = k > 0 && is_ident(b[k - 1] as char);
        if b[k..].starts_with(b"//") {
            let end = text[k..].find('\n').map_or(b.len(), |e| e + k);
            blank(&mut out, k, end);
            k = end;
        } else if b[k..].starts_with(b"/*") {
            let end = text[k..].find("*/").map_or(b.len(), |e| e + k + 2);
            blank(&mut out, k, end);
            k = end;
        } else if !ident_before
            && (b[k..].starts_with(b"r#") || b[k..].starts_with(b"r\"") || b[k..].starts_with(b"br"))
        {
            let open = k + if b[k] == b'b' { 2 } else { 1 };
            let hashes = b[open..].iter().take_while(|&&c| c == b'#').count();
            if b.get(open + hashes) != Some(&b'"') {
                k += 1;
                continue;
            }
            let closing = format!("\"{}", "#".repeat(hashes));
            let body = open + hashes + 1;
            let end = text[body..].find(&closing).map_or(b.len(), |e| e + body);
            blank(&mut out, body, end);
            k = end + closing.len();
        } else if b[k] == b'"' {
            let mut e = k + 1;
            while e < b.len() && b[e] != b'"' {
                e += if b[e] == b'\\' { 2 } else { 1 };
            }
            blank(&mut out, k + 1, e.min(b.len()));
            k = e + 1;
        } else if b[k] == b'\'' && (!ident_before || (b[k - 1] == b'b' && !(k > 1 && is_ident(b[k - 2] as char)))) {
            let len = if b.get(k + 1) == Some(&b'\\') {
                b[k + 2..].iter().position(|&c| c == b'\'').map(|p| p + 2)
            } else {
                let width = text[k + 1..].chars().next().map_or(0, char::len_utf8);
                (width > 0 && b.get(k + 1 + width) == Some(&b'\'')).then_some(width)
            };
            match len {
                Some(n) => {
                    blank(&mut out, k + 1, k + 1 + n);
                    k += n + 2;
                }
                None => k += 1,
            }
        } else {
            k += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path that starts at byte `at` (just after `crate::` or a relative root), groups
/// `{a::b, c::{d, e}}` expanded into full paths.
fn paths_at(code: &str, at: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let bytes = code.as_bytes();
    let mut i = at;
    let mut path = prefix;
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        if i < bytes.len() && bytes[i] == b'{' {
            let close = matching_brace(bytes, i).expect("a use group's braces close");
            for item in split_top_level(&code[i + 1..close]) {
                let offset = i + 1 + item.0;
                paths_at(code, offset, path.clone(), out);
            }
            return;
        }
        let start = i;
        while i < bytes.len() && is_ident(bytes[i] as char) {
            i += 1;
        }
        if start == i {
            break;
        }
        path.push(code[start..i].to_string());
        if code[i..].starts_with("::") {
            i += 2;
        } else {
            break;
        }
    }
    out.push(path);
}

fn matching_brace(bytes: &[u8], open: usize) -> Option<usize> {
    let mut depth = 0;
    for (k, &b) in bytes.iter().enumerate().skip(open) {
        match b {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(k);
                }
            }
            _ => {}
        }
    }
    None
}

/// Start offsets of the comma-separated items of a group, nested groups kept whole.
fn split_top_level(group: &str) -> Vec<(usize, &str)> {
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push((start, &group[start..k]));
                start = k + 1;
            }
            _ => {}
        }
    }
    items.push((start, &group[start..]));
    items.into_iter().filter(|(_, s)| !s.trim().is_empty()).collect()
}

/// Occurrences of `root::` at a word boundary in `code`, as offsets just past the `::`.
fn roots(code: &str, root: &str) -> Vec<usize> {
    let needle = format!("{root}::");
    code.match_indices(&needle)
        .filter(|(k, _)| !code[..*k].chars().next_back().is_some_and(is_ident))
        .map(|(k, _)| k + needle.len())
        .collect()
}

/// Children declared `mod name;` in `code`.
fn child_modules(code: &str) -> BTreeSet<String> {
    code.lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub(crate) ").or_else(|| l.strip_prefix("pub ")).unwrap_or(l);
            let name = l.strip_prefix("mod ")?.strip_suffix(';')?;
            Some(name.trim().to_string())
        })
        .collect()
}

/// The longest prefix of `path` that names a file under `src`.
fn resolve(src: &Path, path: &[String]) -> Option<PathBuf> {
    let path: Vec<&String> = path.iter().filter(|s| s.as_str() != "self").collect();
    (1..=path.len()).rev().find_map(|k| {
        let base = path[..k].iter().fold(src.to_path_buf(), |p, s| p.join(s.as_str()));
        [base.with_extension("rs"), base.join("mod.rs")].into_iter().find(|c| c.exists())
    })
}

/// One import: the file, its 1-based line, and the file it names.
struct Import {
    from: PathBuf,
    line: usize,
    to: PathBuf,
}

fn imports(src: &Path, files: &[Source]) -> Vec<Import> {
    let mut found = Vec::new();
    for f in files {
        let line_of = |at: usize| f.code[..at].matches('\n').count() + 1;
        let mut add = |at: usize, prefix: Vec<String>| {
            let mut paths = Vec::new();
            paths_at(&f.code, at, prefix, &mut paths);
            for p in paths {
                if let Some(to) = resolve(src, &p) {
                    if to != f.path {
                        found.push(Import { from: f.path.clone(), line: line_of(at), to });
                    }
                }
            }
        };
        for at in roots(&f.code, "crate") {
            add(at, Vec::new());
        }
        for at in roots(&f.code, "self") {
            add(at, f.module.clone());
        }
        for at in roots(&f.code, "super") {
            add(at, f.module[..f.module.len().saturating_sub(1)].to_vec());
        }
        for child in child_modules(&f.code) {
            for (k, _) in f.code.match_indices(&format!("use {child}::")) {
                let mut prefix = f.module.clone();
                prefix.push(child.clone());
                add(k + "use ".len() + child.len() + 2, prefix);
            }
        }
    }
    found
}

/// A file's place in the layers: its top-level module's index; lib.rs and main.rs above all.
fn layer_of(src: &Path, path: &Path) -> (String, usize) {
    let rel = path.strip_prefix(src).unwrap();
    let top = rel.iter().next().unwrap().to_string_lossy();
    let name = top.strip_suffix(".rs").unwrap_or(&top).to_string();
    if name == "lib" || name == "main" {
        return (name, ridesweep::LAYERS.len());
    }
    let index = ridesweep::LAYERS.iter().position(|l| *l == name);
    (
        name.clone(),
        index.unwrap_or_else(|| panic!("{}: module `{name}` has no place in ridesweep::LAYERS", path.display())),
    )
}

/// Files in import cycles: strongly connected components of more than one file (Tarjan).
fn cycles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct Tarjan<'g> {
        graph: &'g BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'g PathBuf, usize>,
        low: BTreeMap<&'g PathBuf, usize>,
        stack: Vec<&'g PathBuf>,
        components: Vec<Vec<PathBuf>>,
    }
    impl<'g> Tarjan<'g> {
        fn visit(&mut self, v: &'g PathBuf) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            for w in &self.graph[v] {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if self.stack.contains(&w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    component.push(w.clone());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.components.push(component);
                }
            }
        }
    }
    let mut t =
        Tarjan { graph, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), components: Vec::new() };
    for v in graph.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.components
}

/// What breaks the rule in the tree at `src`: one line per upward import or cycle.
fn violations(src: &Path) -> Vec<String> {
    let root = src.parent().unwrap();
    let rel = |p: &Path| p.strip_prefix(root).unwrap().display().to_string();
    let files = sources(src);
    let found = imports(src, &files);
    let mut report = Vec::new();
    let mut graph: BTreeMap<PathBuf, BTreeSet<PathBuf>> =
        files.iter().map(|f| (f.path.clone(), BTreeSet::new())).collect();
    for i in &found {
        let (from_layer, from) = layer_of(src, &i.from);
        let (to_layer, to) = layer_of(src, &i.to);
        if to > from {
            report.push(format!(
                "{}:{}: `{from_layer}` imports `{to_layer}` ({}), which is above it",
                rel(&i.from),
                i.line,
                rel(&i.to)
            ));
        }
        graph.get_mut(&i.from).unwrap().insert(i.to.clone());
    }
    for c in cycles(&graph) {
        let mut line = String::from("import cycle:");
        for (k, f) in c.iter().enumerate() {
            let at = found.iter().find(|i| &i.from == f && c.contains(&i.to)).unwrap();
            let _ = write!(line, "{} {}:{} -> {}", if k > 0 { ";" } else { "" }, rel(f), at.line, rel(&at.to));
        }
        report.push(line);
    }
    report
}

#[test]
fn every_import_points_down_the_layers_without_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = sources(&src);
    let found = imports(&src, &files);
    assert!(found.len() > 200, "only {} imports found: the scanner misses `use crate::` paths", found.len());
    let report = violations(&src);
    assert!(report.is_empty(), "{}", report.join("\n"));
}

#[test]
fn lib_declares_every_layer_and_only_those() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let declared = child_modules(&lib);
    let layers: BTreeSet<String> = ridesweep::LAYERS.iter().map(|s| s.to_string()).collect();
    assert_eq!(declared, layers, "lib.rs's `pub mod` lines and ridesweep::LAYERS name different modules");
}

/// An upward import and a two-file cycle planted in a copy of the tree are both found, each
/// with its file and line, also where the import follows a unit-test module.
#[test]
fn a_planted_upward_import_and_cycle_are_caught() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("src");
    copy_tree(&src, &copy);
    let error = copy.join("error.rs");
    let text = std::fs::read_to_string(&error).unwrap();
    std::fs::write(&error, format!("use crate::cli::Cli;\n{text}")).unwrap();
    // An import after a `#[cfg(test)] mod tests;` is still the file's own.
    let spectral = copy.join("solve/spectral/mod.rs");
    let text = std::fs::read_to_string(&spectral).unwrap();
    let test_module = "#[cfg(test)]\nmod tests;\n";
    assert!(text.contains(test_module), "solve/spectral/mod.rs declares its tests before its imports");
    let planted = text.replacen(test_module, &format!("{test_module}use crate::report::Report;\n"), 1);
    let line = planted[..planted.find("use crate::report::Report").unwrap()].matches('\n').count() + 1;
    std::fs::write(&spectral, planted).unwrap();
    let report = violations(&copy);
    assert!(report.iter().any(|l| l.starts_with("src/error.rs:1: `error` imports `cli`")), "{report:?}");
    let upward = format!("src/solve/spectral/mod.rs:{line}: `solve` imports `report`");
    assert!(report.iter().any(|l| l.starts_with(&upward)), "{upward} not in {report:?}");
    assert!(report.iter().any(|l| l.starts_with("import cycle:") && l.contains("error.rs:1")), "{report:?}");
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}
/// Functions (`fn name(…) … {` to its closing brace) longer than `MAX_FN_LINES`, as `file:line name (n lines)`.
fn long_functions(path: &Path, text: &str) -> Vec<String> {
    let code = code_only(text);
    let bytes = code.as_bytes();
    let mut long = Vec::new();
    for (k, _) in code.match_indices("fn ") {
        if code[..k].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        let name: String = code[k + 3..].chars().take_while(|&c| is_ident(c)).collect();
        let Some(open) = code[k..].find(['{', ';']).map(|o| o + k) else { continue };
        if bytes[open] == b';' || name.is_empty() {
            continue;
        }
        let close = matching_brace(bytes, open)
            .unwrap_or_else(|| panic!("{}: fn {name}'s braces do not close", path.display()));
        let first = code[..k].matches('\n').count() + 1;
        let lines = code[k..close].matches('\n').count() + 1;
        if lines > MAX_FN_LINES {
            long.push(format!("{}:{first} fn {name} ({lines} lines)", path.display()));
        }
    }
    long
}

#[test]
fn no_source_file_or_function_is_too_long_to_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches"] {
        collect(&root.join(dir), &mut files);
    }
    let mut report = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let rel = path.strip_prefix(root).unwrap();
        let lines = text.lines().count();
        if lines > MAX_FILE_LINES {
            report.push(format!("{}: {lines} lines (at most {MAX_FILE_LINES})", rel.display()));
        }
        report.extend(long_functions(rel, &text));
    }
    assert!(report.is_empty(), "rooms too large to read:\n{}", report.join("\n"));
}
