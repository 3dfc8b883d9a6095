//! docs/reference/cli.md holds the binaries' `-h` output by hand: every block checked here is
//! exactly what the binary prints, so a flag added, renamed or reworded without the page fails.

use std::process::Command;
use tests::{binary, workspace_root};

/// The ```text block that follows `## {heading}` in cli.md.
fn documented(page: &str, heading: &str) -> String {
    let start = page
        .find(&format!("\n## {heading}\n"))
        .unwrap_or_else(|| panic!("cli.md has no section `## {heading}`"));
    let rest = &page[start..];
    let open = rest.find("```text\n").expect("a ```text block") + "```text\n".len();
    let close = rest[open..].find("```").expect("the block's end");
    rest[open..open + close].to_owned()
}

fn printed(bin: &str, args: &[&str]) -> String {
    let out = Command::new(binary(bin)).args(args).output().unwrap();
    assert!(out.status.success(), "{bin} {args:?}");
    String::from_utf8(out.stdout).unwrap()
}

fn lines(text: &str) -> Vec<&str> {
    text.trim_end().lines().map(str::trim_end).collect()
}

#[test]
fn the_cli_reference_is_the_binaries_help() {
    let page = std::fs::read_to_string(workspace_root().join("docs/reference/cli.md")).unwrap();
    for (heading, bin, args) in [
        ("plant-service", "plant-service", &["-h"][..]),
        (
            "plant-service simulate",
            "plant-service",
            &["simulate", "-h"][..],
        ),
        ("plant-service serve", "plant-service", &["serve", "-h"][..]),
        (
            "plant-service launch",
            "plant-service",
            &["launch", "-h"][..],
        ),
        ("controller-service", "controller-service", &["-h"][..]),
    ] {
        let doc = documented(&page, heading);
        let help = printed(bin, args);
        assert_eq!(
            lines(&doc),
            lines(&help),
            "docs/reference/cli.md `## {heading}` differs from `{bin} {}`",
            args.join(" ")
        );
    }
}
