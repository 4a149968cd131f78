//! The README's benchmark section quotes the published reports
//! (`docs/noise-benchmark/*.md`, written by `scripts/bench-noise.sh
//! --publish`): every figure it prints in scientific notation, every
//! three-digit ratio and every paired factor with its interval appears in
//! one of them, so a re-run that changes a report shows here as the
//! README's stale figure.

use stack_tests::reference::root;

/// The text of the README between two headings.
fn section(readme: &str, from: &str, to: &str) -> String {
    let start = readme.find(from).unwrap_or_else(|| panic!("README: no heading {from:?}"));
    let end = readme[start..].find(to).map_or(readme.len(), |e| start + e);
    readme[start..end].to_owned()
}

/// The figures of `text` a report would print: `1.23e-4`, `0.996`, and
/// `×2.36 (2.30 to 2.43)`.
fn figures(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let starts =
            chars[i].is_ascii_digit() && (i == 0 || !(chars[i - 1].is_ascii_alphanumeric() || chars[i - 1] == '.'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && (chars[j].is_ascii_digit() || chars[j] == '.' || chars[j] == 'e' || chars[j] == '-') {
            j += 1;
        }
        let word: String = chars[i..j].iter().collect::<String>().trim_end_matches(['.', '-']).to_owned();
        let scientific = word.contains('e') && word.split('e').all(|p| !p.is_empty());
        let ratio = word.len() == 5 && word.as_bytes()[1] == b'.' && !word.contains('e');
        if scientific || ratio {
            out.push(word);
        }
        i = j;
    }
    let mut rest = text;
    while let Some(at) = rest.find('×') {
        rest = &rest[at..];
        // `×2.36 (2.30 to 2.43)`: a factor and its interval, nothing else.
        let factor = rest.find(')').map(|c| &rest[..=c]).filter(|f| {
            f.contains(" (") && f.contains(" to ") && f.chars().all(|c| c.is_ascii_digit() || "×.e- ()to".contains(c))
        });
        out.extend(factor.map(str::to_owned));
        rest = &rest['×'.len_utf8()..];
    }
    out
}

#[test]
fn the_readme_quotes_the_published_reports() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let quoted = section(&readme, "## The noise benchmark", "## Timing as data");
    let reports: String = std::fs::read_dir(root().join("docs/noise-benchmark"))
        .expect("docs/noise-benchmark")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .map(|p| std::fs::read_to_string(p).expect("report"))
        .collect();
    let figures = figures(&quoted);
    assert!(figures.len() > 20, "the section's figures: {figures:?}");
    let missing: Vec<&String> = figures.iter().filter(|f| !reports.contains(f.as_str())).collect();
    assert!(missing.is_empty(), "README figures in no published report: {missing:?}");
}

#[test]
fn figures_are_read_as_a_report_prints_them() {
    let got = figures("θ1 3.88e-4 and 1e-10, ratio 0.996 / 1.008; ×2.36 (2.30 to 2.43), 42×, and (so on to x), v0.36.");
    assert_eq!(got, ["3.88e-4", "1e-10", "0.996", "1.008", "×2.36 (2.30 to 2.43)"]);
}
