//! The documentation holds together: every relative link and every `#anchor` of README.md and
//! docs/**/*.md resolves (anchors as GitHub renders them), every scenario file appears in the
//! README's scenario table with a link to its chapter page, the README stays one screen, no
//! issue number leaks into the docs, and the wire contract's message tables are the code's.

use std::collections::{BTreeMap, BTreeSet};
use std::mem::{offset_of, size_of};
use std::path::{Component, Path, PathBuf};

use shared_io::messages::{CommandMsg, StateMsg, SCHEMA_VERSION};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// README.md and every .md under docs/, as (path relative to the root, text).
fn markdown_files(root: &Path) -> BTreeMap<PathBuf, String> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<PathBuf, String>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("read {}: {e}", dir.display()))
            .map(|e| e.expect("directory entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                let text = std::fs::read_to_string(&p)
                    .unwrap_or_else(|e| panic!("read {}: {e}", p.display()));
                out.insert(
                    p.strip_prefix(root).expect("under root").to_path_buf(),
                    text,
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    let readme = root.join("README.md");
    out.insert(
        PathBuf::from("README.md"),
        std::fs::read_to_string(&readme).expect("read README.md"),
    );
    walk(&root.join("docs"), root, &mut out);
    out
}

/// The lines of `text` outside fenced code blocks, with their 1-based numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if t.starts_with("```") || t.starts_with("~~~") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push((i + 1, line));
        }
    }
    out
}

/// `line` without its inline code spans (`` `…` ``), so that `[a](b)` inside code is no link.
fn without_code_spans(line: &str) -> String {
    let mut out = String::new();
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
            out.push(' ');
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// The targets of the inline links and images `[text](target)` of a prose line.
fn link_targets(line: &str) -> Vec<String> {
    let line = without_code_spans(line);
    let mut out = Vec::new();
    let mut rest = line.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let Some(end) = after.find(')') else { break };
        let target = after[..end].trim();
        // `[x](url "title")`: the target is the first word
        let target = target.split_whitespace().next().unwrap_or("");
        out.push(target.trim_matches(|c| c == '<' || c == '>').to_owned());
        rest = &after[end..];
    }
    out
}

/// GitHub's anchor of a heading's text: lower case, markup and punctuation removed (letters,
/// digits, `_`, `-` and spaces kept), spaces turned into `-`.
fn slug(heading: &str) -> String {
    // the rendered text: code spans' content, a link's text, no emphasis markers
    let mut text = String::new();
    let mut chars = heading.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '`' | '*' => {}
            '[' => {}
            ']' if chars.peek() == Some(&'(') => {
                // skip the link's target
                for d in chars.by_ref() {
                    if d == ')' {
                        break;
                    }
                }
            }
            c => text.push(c),
        }
    }
    text.trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '_' || *c == '-' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every anchor a file's headings give, with GitHub's `-1`, `-2` … for repeated headings.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    for (_, line) in prose_lines(text) {
        let t = line.trim_start();
        let hashes = t.chars().take_while(|c| *c == '#').count();
        if hashes == 0 || hashes > 6 || !t[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(t[hashes..].trim().trim_end_matches('#'));
        let n = seen.entry(base.clone()).or_insert(0);
        out.insert(if *n == 0 {
            base.clone()
        } else {
            format!("{base}-{n}")
        });
        *n += 1;
    }
    out
}

/// `base/rel` with `.` and `..` resolved lexically (None if it climbs above the root).
fn join(base: &Path, rel: &str) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in base.join(rel).components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            c => out.push(c),
        }
    }
    Some(out)
}

/// Every broken relative link or anchor of `files` (paths relative to `root`), as
/// "file:line: target: why". `exists` says whether a path (relative to the root) exists.
fn broken_links(files: &BTreeMap<PathBuf, String>, exists: impl Fn(&Path) -> bool) -> Vec<String> {
    let anchors_of: BTreeMap<&PathBuf, BTreeSet<String>> =
        files.iter().map(|(p, t)| (p, anchors(t))).collect();
    let mut broken = Vec::new();
    for (file, text) in files {
        let dir = file.parent().unwrap_or(Path::new(""));
        for (n, line) in prose_lines(text) {
            for target in link_targets(line) {
                if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                    if target.is_empty() {
                        broken.push(format!("{}:{n}: empty link target", file.display()));
                    }
                    continue;
                }
                let (path, anchor) = match target.split_once('#') {
                    Some((p, a)) => (p, Some(a)),
                    None => (target.as_str(), None),
                };
                let resolved = if path.is_empty() {
                    file.clone()
                } else {
                    match join(dir, path) {
                        Some(p) => p,
                        None => {
                            broken.push(format!(
                                "{}:{n}: {target}: leaves the repository",
                                file.display()
                            ));
                            continue;
                        }
                    }
                };
                if !files.contains_key(&resolved) && !exists(&resolved) {
                    broken.push(format!(
                        "{}:{n}: {target}: no file {}",
                        file.display(),
                        resolved.display()
                    ));
                    continue;
                }
                if let Some(anchor) = anchor {
                    match anchors_of.get(&resolved) {
                        Some(known) if known.contains(anchor) => {}
                        Some(_) => broken.push(format!(
                            "{}:{n}: {target}: no heading with anchor #{anchor} in {}",
                            file.display(),
                            resolved.display()
                        )),
                        None => broken.push(format!(
                            "{}:{n}: {target}: an anchor into a file that is not markdown",
                            file.display()
                        )),
                    }
                }
            }
        }
    }
    broken
}

#[test]
fn every_relative_link_and_anchor_of_the_docs_resolves() {
    let root = root();
    let files = markdown_files(&root);
    assert!(files.len() > 10, "found only {:?}", files.keys());
    let broken = broken_links(&files, |p| root.join(p).exists());
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_checker_finds_a_missing_file_a_missing_anchor_and_ignores_code() {
    let mut files = BTreeMap::new();
    files.insert(
        PathBuf::from("README.md"),
        "# Top\n\n## Two hosts (zenoh)\n\n## `controller.kind` keys\n\n## Top\n\n\
         [ok](docs/a.md#74-passivity-measured) [ok](#two-hosts-zenoh) [ok](#controllerkind-keys)\n\
         [ok](#top-1) [web](https://example.com/x#y) `[code](nowhere.md)`\n\
         ```\n[fenced](nowhere.md)\n```\n\
         [bad](docs/missing.md) [bad](#no-such-heading) [bad](docs/a.md#nope)\n"
            .to_owned(),
    );
    files.insert(
        PathBuf::from("docs/a.md"),
        "# A\n\n## §7.4 passivity, measured\n\n[up](../README.md#top) [bad](../../out.md)\n"
            .to_owned(),
    );
    let broken = broken_links(&files, |_| false);
    let expect = [
        "README.md:14: docs/missing.md: no file",
        "README.md:14: #no-such-heading: no heading",
        "README.md:14: docs/a.md#nope: no heading",
        "docs/a.md:5: ../../out.md: leaves the repository",
    ];
    assert_eq!(broken.len(), expect.len(), "{broken:#?}");
    for (b, e) in broken.iter().zip(expect) {
        assert!(b.starts_with(e), "{b} should start with {e}");
    }
}

#[test]
fn github_slugs() {
    assert_eq!(slug("Two hosts (zenoh)"), "two-hosts-zenoh");
    assert_eq!(slug("§7.4 passivity, measured"), "74-passivity-measured");
    assert_eq!(
        slug("FMU state snapshots (learned weights)"),
        "fmu-state-snapshots-learned-weights"
    );
    assert_eq!(
        slug("Why the printed Table 6.3.1 loses its g-net"),
        "why-the-printed-table-631-loses-its-g-net"
    );
    assert_eq!(slug("The `launch` command"), "the-launch-command");
    assert_eq!(slug("Ex 5.1.1 — force"), "ex-511--force");
}

/// The README's table rows (lines starting with `|`).
fn readme_table_rows(readme: &str) -> Vec<&str> {
    prose_lines(readme)
        .into_iter()
        .map(|(_, l)| l)
        .filter(|l| l.trim_start().starts_with('|'))
        .collect()
}

#[test]
fn every_scenario_file_is_in_the_readme_table_with_its_chapter_page() {
    let root = root();
    let readme = std::fs::read_to_string(root.join("README.md")).expect("read README.md");
    let rows = readme_table_rows(&readme);
    let mut stems: Vec<String> = std::fs::read_dir(root.join("scenarios"))
        .expect("read scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    stems.sort();
    assert!(stems.len() > 40, "{stems:?}");
    let mut missing = Vec::new();
    for stem in &stems {
        let file = format!("`{stem}.toml`");
        let chapter: String = stem
            .strip_prefix("ex")
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .collect();
        // A book example names its chapter (ex4_…: ch4); another scenario (arm6_…, the book's
        // laws on another arm) links the chapter page it belongs to.
        let page = if chapter.is_empty() {
            "(docs/book/ch".to_owned()
        } else {
            format!("(docs/book/ch{chapter}.md")
        };
        match rows.iter().find(|r| r.contains(&file)) {
            None => missing.push(format!("{stem}.toml: not in the README's scenario table")),
            Some(row) if !row.contains(&page) => missing.push(format!(
                "{stem}.toml: its row does not link docs/book/ch{chapter}.md: {row}"
            )),
            Some(_) => {}
        }
    }
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}

#[test]
fn the_readme_is_one_screen_and_the_docs_name_no_issue_numbers() {
    let root = root();
    let files = markdown_files(&root);
    let readme_lines = files[Path::new("README.md")].lines().count();
    assert!(
        readme_lines <= 250,
        "README.md has {readme_lines} lines (at most 250)"
    );
    let mut found = Vec::new();
    for (file, text) in &files {
        for (n, line) in prose_lines(text) {
            let lower = line.to_lowercase();
            let bytes = lower.as_bytes();
            let issue = ["issue ", "issues ", "issue #"].iter().any(|w| {
                lower.match_indices(w).any(|(i, _)| {
                    bytes
                        .get(i + w.len())
                        .is_some_and(|b| b.is_ascii_digit() || *b == b'#')
                })
            });
            // "#13" as GitHub writes an issue; an anchor such as "#74-passivity" is no number
            let hash_number = lower.match_indices('#').any(|(i, _)| {
                let digits = bytes[i + 1..]
                    .iter()
                    .take_while(|b| b.is_ascii_digit())
                    .count();
                let after = bytes.get(i + 1 + digits);
                digits > 0
                    && (i == 0 || bytes[i - 1] == b' ' || bytes[i - 1] == b'(')
                    && !after.is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'-' || *b == b'_')
            });
            if issue || hash_number {
                found.push(format!("{}:{n}: {line}", file.display()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "issue numbers in the docs:\n{}",
        found.join("\n")
    );
}

/// The rows `| offset | field | …` of the table under `### heading` in `text`.
fn message_table(text: &str, heading: &str) -> Vec<(usize, String)> {
    let start = text
        .find(&format!("### {heading}\n"))
        .unwrap_or_else(|| panic!("no ### {heading} in the wire contract"));
    text[start..]
        .lines()
        .skip(1)
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let offset = cells.get(1)?.parse().ok()?;
            Some((offset, cells.get(2)?.trim_matches('`').to_owned()))
        })
        .collect()
}

#[test]
fn the_wire_contract_tables_are_the_message_layouts() {
    let text = std::fs::read_to_string(root().join("docs/reference/wire-contract.md"))
        .expect("read docs/reference/wire-contract.md");
    let state = vec![
        (offset_of!(StateMsg, seq), "seq"),
        (offset_of!(StateMsg, t), "t"),
        (offset_of!(StateMsg, steps), "steps"),
        (
            offset_of!(StateMsg, scenario_fingerprint),
            "scenario_fingerprint",
        ),
        (offset_of!(StateMsg, wait_strategy), "wait_strategy"),
        (offset_of!(StateMsg, flags), "flags"),
        (offset_of!(StateMsg, reason), "reason"),
        (offset_of!(StateMsg, dim), "dim"),
        (offset_of!(StateMsg, x), "x"),
        (offset_of!(StateMsg, send_time_ns), "send_time_ns"),
        (offset_of!(StateMsg, period), "period"),
        (offset_of!(StateMsg, substeps), "substeps"),
        (offset_of!(StateMsg, reserved), "reserved"),
    ];
    let command = vec![
        (offset_of!(CommandMsg, seq), "seq"),
        (offset_of!(CommandMsg, flags), "flags"),
        (offset_of!(CommandMsg, reason), "reason"),
        (offset_of!(CommandMsg, dim), "dim"),
        (offset_of!(CommandMsg, n_state_values), "n_state_values"),
        (offset_of!(CommandMsg, u), "u"),
        (offset_of!(CommandMsg, r_norm), "r_norm"),
        (offset_of!(CommandMsg, state_values), "state_values"),
        (offset_of!(CommandMsg, recv_time_ns), "recv_time_ns"),
        (offset_of!(CommandMsg, send_time_ns), "send_time_ns"),
    ];
    for (name, code, size) in [
        ("StateMsg", state, size_of::<StateMsg>()),
        ("CommandMsg", command, size_of::<CommandMsg>()),
    ] {
        let doc = message_table(&text, name);
        let code: Vec<(usize, String)> = code.into_iter().map(|(o, f)| (o, f.to_owned())).collect();
        assert_eq!(
            doc, code,
            "{name}: the table (offset, field) differs from the struct"
        );
        let header = format!("type name `nncontrol.{name}.v{SCHEMA_VERSION}`, {size} bytes");
        assert!(
            text.contains(&header),
            "the wire contract should say: {header}"
        );
    }
}

/// The CLI reference is the binaries' own `-h`: every `## binary [subcommand]` section's first
/// ```` ```text ```` block equals what `binary [subcommand] -h` prints (trailing spaces aside),
/// and every binary and subcommand `-h` lists has its section.
#[test]
fn the_cli_reference_is_what_the_binaries_print() {
    let text = std::fs::read_to_string(root().join("docs/reference/cli.md")).expect("cli.md");
    let mut sections: Vec<(Vec<String>, String)> = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let Some(title) = line.strip_prefix("## ") else {
            continue;
        };
        // A binary's section is titled by its command line (lower case: `plant-service
        // simulate`); others (`Exit codes`, `Environment`) are prose.
        if !title.starts_with(|c: char| c.is_ascii_lowercase()) {
            continue;
        }
        let words: Vec<String> = title.split_whitespace().map(str::to_owned).collect();
        let mut block = None;
        for l in lines.by_ref() {
            if l.starts_with("## ") {
                panic!("cli.md: section {title:?} has no ```text block");
            }
            if l == "```text" {
                let body: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
                block = Some(body.join("\n"));
                break;
            }
        }
        sections.push((words, block.expect("a ```text block")));
    }
    let norm = |s: &str| {
        s.lines()
            .map(str::trim_end)
            .collect::<Vec<_>>()
            .join("\n")
            .trim()
            .to_owned()
    };
    let documented: BTreeSet<Vec<String>> = sections.iter().map(|(w, _)| w.clone()).collect();
    let mut failures = Vec::new();
    for (words, block) in &sections {
        let out = std::process::Command::new(tests::binary(&words[0]))
            .args(&words[1..])
            .arg("-h")
            .output()
            .expect("run the binary");
        let printed = String::from_utf8_lossy(&out.stdout);
        if norm(&printed) != norm(block) {
            failures.push(format!(
                "`{} -h` differs from docs/reference/cli.md; it prints:\n{printed}",
                words.join(" ")
            ));
        }
        // Every subcommand the binary lists is documented.
        if words.len() == 1 {
            let commands = printed
                .split("Commands:\n")
                .nth(1)
                .map(|rest| rest.split("\n\n").next().unwrap_or(""));
            for line in commands.unwrap_or("").lines() {
                let Some(sub) = line.split_whitespace().next() else {
                    continue;
                };
                if sub != "help" && !documented.contains(&vec![words[0].clone(), sub.to_owned()]) {
                    failures.push(format!(
                        "docs/reference/cli.md has no section `## {} {sub}`",
                        words[0]
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
