//! Rule: the guide cannot drift from the code. Every relative link of README.md and the guide
//! (docs/src) reaches a file, and a heading where it names one; SUMMARY.md lists every chapter;
//! the JSON Schemas and key references are what `boomlab schema --write docs` writes today;
//! every shipped scene, sweep and preset file names its schema on its first line; every
//! example marked `sh,runnable` exits 0; every command and long flag of `boomlab --help` is in
//! the commands chapter; no issue numbers in the docs. (What the reference and the outputs
//! chapter cover: tests/docs_coverage.rs.)

mod common;

use std::collections::BTreeSet;

use common::docs::{anchors, docs, links, prose, read};
use common::{boomlab, boomlab_bin, repo};

#[test]
fn every_relative_link_reaches_a_file_and_its_heading() {
    // Rule: a relative link or image of the README or a chapter names an existing file (and,
    // with `#anchor`, one of its headings).
    let mut bad = Vec::new();
    for doc in docs() {
        let text = read(&doc);
        for target in links(&prose(&text)) {
            if target.contains("://") || target.starts_with("mailto:") || target.is_empty() {
                continue;
            }
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                doc.clone()
            } else {
                doc.parent().unwrap().join(file)
            };
            if !path.exists() {
                bad.push(format!("{}: {target}: no such file", doc.display()));
                continue;
            }
            if let Some(a) = anchor {
                if path.extension().is_some_and(|e| e == "md") && !anchors(&read(&path)).contains(a)
                {
                    bad.push(format!("{}: {target}: no such heading", doc.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "broken links:\n{}", bad.join("\n"));
}

#[test]
fn the_summary_lists_every_chapter() {
    // Rule: mdBook renders only what SUMMARY.md lists, so every chapter file is in it.
    let summary = read(&repo().join("docs/src/SUMMARY.md"));
    let listed: BTreeSet<String> = links(&summary).into_iter().collect();
    for doc in docs().iter().skip(1) {
        let name = doc.file_name().unwrap().to_string_lossy().to_string();
        if name != "SUMMARY.md" {
            assert!(
                listed.contains(&name),
                "docs/src/SUMMARY.md does not list {name}"
            );
        }
    }
}

#[test]
fn the_schemas_and_key_references_are_current() {
    // Rule: the shipped JSON Schemas and the reference chapters are what the code's schema
    // gives today (regenerate with `boomlab schema --write docs`).
    let o = boomlab(&["schema", "--write", "docs", "--check"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // And the schema is a real one: the scene's names the keys a scene has, refuses others.
    let s: serde_json::Value = serde_json::from_slice(&boomlab(&["schema", "scene"]).stdout)
        .expect("the scene schema is JSON");
    assert_eq!(s["additionalProperties"], false);
    for key in [
        "seed",
        "duration_s",
        "hydraulics",
        "sensors",
        "control",
        "faults",
    ] {
        assert!(
            s["properties"].get(key).is_some(),
            "no `{key}` in the scene schema"
        );
    }
    let req: BTreeSet<&str> = s["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(req, BTreeSet::from(["duration_s", "seed"]));
}

#[test]
fn every_shipped_file_names_its_schema() {
    // Rule: the first line of every shipped scene, sweep and preset file is a `#:schema` line
    // that reaches its kind's schema, so editors validate it.
    let out = std::process::Command::new("git")
        .args(["ls-files", "*.toml"])
        .current_dir(repo())
        .output()
        .expect("git");
    let mut seen = 0;
    for f in String::from_utf8_lossy(&out.stdout).lines() {
        let skip = f.ends_with("Cargo.toml")
            || f.starts_with("fuzz/")
            || f.ends_with("pyproject.toml")
            || f.ends_with("book.toml");
        if skip {
            continue;
        }
        let text = read(&repo().join(f));
        let kind = if f.starts_with("scenes/presets/") {
            "preset"
        } else if text.lines().any(|l| l.trim() == "[test]") {
            "test"
        } else if text.contains("[sweep]") {
            "sweep"
        } else {
            "scene"
        };
        let first = text.lines().next().unwrap_or("");
        let target = first
            .strip_prefix("#:schema ")
            .unwrap_or_else(|| panic!("{f}: its first line is not `#:schema …`: {first}"));
        assert!(
            target.ends_with(&format!("docs/schema/{kind}.schema.json")),
            "{f}: names {target}, not the {kind} schema"
        );
        let p = repo().join(f).parent().unwrap().join(target);
        assert!(p.exists(), "{f}: {target} does not exist");
        seen += 1;
    }
    assert!(seen >= 25, "only {seen} files");
}

#[test]
fn the_runnable_examples_run() {
    // Rule: every line of a `sh,runnable` block in the README or the guide exits 0, run from
    // the repository root with this build's `boomlab` first on PATH.
    let bin_dir = boomlab_bin().parent().unwrap().to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for doc in docs() {
        let text = read(&doc);
        let mut runnable = false;
        for (n, l) in text.lines().enumerate() {
            let t = l.trim_start();
            if let Some(info) = t.strip_prefix("```") {
                runnable = !runnable && info.split([',', ' ']).any(|w| w == "runnable");
                continue;
            }
            if !runnable || t.is_empty() || t.starts_with('#') {
                continue;
            }
            let o = std::process::Command::new("sh")
                .args(["-c", t])
                .env("PATH", &path)
                .current_dir(repo())
                .output()
                .expect("sh");
            assert!(
                o.status.success(),
                "{}:{}: `{t}` exited {:?}: {}",
                doc.display(),
                n + 1,
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
            );
            ran += 1;
        }
    }
    assert!(ran >= 3, "only {ran} runnable lines");
}

/// The long flags of a help text.
fn flags(help: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for w in help.split(|c: char| c.is_whitespace() || c == ',' || c == '[' || c == ']') {
        if let Some(f) = w.strip_prefix("--") {
            let f: String = f
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            if !f.is_empty() && f != "help" && f != "version" {
                out.insert(format!("--{f}"));
            }
        }
    }
    out
}

/// The subcommands a help text lists under `Commands:`.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn the_commands_chapter_has_every_command_and_flag() {
    // Rule: what `--help` offers is in the guide: every command (and sub-command) by name and
    // every one of its long flags.
    let chapter = read(&repo().join("docs/src/commands.md"));
    let help = |args: &[&str]| String::from_utf8_lossy(&boomlab(args).stdout).to_string();
    let top = help(&["--help"]);
    let commands = subcommands(&top);
    assert!(commands.len() >= 14, "{top}");
    let mut missing = Vec::new();
    for c in &commands {
        let mut paths = vec![vec![c.clone()]];
        let h = help(&[c, "--help"]);
        for s in subcommands(&h) {
            paths.push(vec![c.clone(), s]);
        }
        for p in paths {
            let name = format!("boomlab {}", p.join(" "));
            if !chapter.contains(&name) {
                missing.push(format!("command `{name}`"));
            }
            let mut args: Vec<&str> = p.iter().map(String::as_str).collect();
            args.push("--help");
            for f in flags(&help(&args)) {
                if !chapter.contains(&f) {
                    missing.push(format!("`{name}`'s flag {f}"));
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/src/commands.md lacks:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_docs_and_sources_name_no_issue_numbers() {
    // Rule: the docs and code comments say what a thing is, not which ticket made it.
    let mut hits = Vec::new();
    let mut files = docs();
    let mut stack = vec![
        repo().join("src"),
        repo().join("tests"),
        repo().join("scenes"),
    ];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p
                .extension()
                .is_some_and(|e| e == "rs" || e == "toml" || e == "sh" || e == "py")
            {
                files.push(p);
            }
        }
    }
    let needle = ["issue", " "].concat();
    for f in files {
        let text = read(&f).to_lowercase();
        let mut rest = text.as_str();
        while let Some(i) = rest.find(&needle) {
            let after = &rest[i + needle.len()..];
            if after.starts_with(|c: char| c.is_ascii_digit()) {
                hits.push(format!(
                    "{}: …{}…",
                    f.display(),
                    &rest[i..(i + 12).min(rest.len())]
                ));
            }
            rest = after;
        }
    }
    assert!(hits.is_empty(), "{}", hits.join("\n"));
}

#[test]
fn the_files_the_guide_names_exist() {
    // Rule: a repository path the README or a chapter names (`src/…`, `tests/…`, `scenes/…`,
    // …, in code or prose) is there: a file moved or split is renamed in the docs too.
    let roots = [
        "src/",
        "tests/",
        "scenes/",
        "urdf/",
        "examples/",
        "benches/",
        "python/",
        "viewer/",
        "docs/",
    ];
    let mut missing = Vec::new();
    for doc in docs() {
        let text = read(&doc);
        for raw in text.split(|c: char| c.is_whitespace() || "`()[]<>\"',;|".contains(c)) {
            let w = raw.trim_end_matches(['.', ':']);
            let w = w.trim_start_matches("../").trim_start_matches("../");
            // `file.py:function` names a file and a callable in it.
            let w = match w.split_once(".py:") {
                Some((file, _)) => &w[..file.len() + 3],
                None => w,
            };
            if !roots.iter().any(|r| w.starts_with(r))
                || w.contains(['*', '{', '}', '$'])
                || w.contains("<")
            {
                continue;
            }
            if !repo().join(w).exists() && !w.starts_with("docs/book") {
                missing.push(format!("{}: {w}", doc.display()));
            }
        }
    }
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "named but not there:\n{}",
        missing.join("\n")
    );
}
