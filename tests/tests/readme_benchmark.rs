//! The benchmark pages' summary sections quote the published reports. The
//! noise benchmark (`docs/noise-benchmark.md`, its section "The noise
//! benchmark: what it found"; the reports `docs/noise-benchmark/*.md`,
//! written by `scripts/bench-noise.sh --publish`): every figure it prints in
//! scientific notation, every three-digit ratio and every paired factor with
//! its interval appears in one of them. The latency summary
//! (`docs/latency.md`, its first section; the reports `docs/latency/*.md`,
//! written by `scripts/bench-latency.sh` and `scripts/hop-phases.sh
//! --publish`): every decimal figure and every throughput appears in one of
//! them. So a re-run that changes a report shows here as the page's stale
//! figure. The README quotes measured figures in one row, zenoh's in its
//! dependency table, from the reports of the stack across hosts.

use stack_tests::reference::root;

/// The text of a page between two headings.
fn section(page: &str, from: &str, to: &str) -> String {
    let start = page.find(from).unwrap_or_else(|| panic!("no heading {from:?}"));
    let end = page[start..].find(to).map_or(page.len(), |e| start + e);
    page[start..end].to_owned()
}

/// The `figures` that no report (`*.md`) in the folder `dir` holds.
fn not_in_reports(figures: &[String], dir: &str) -> Vec<String> {
    let reports: String = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .map(|p| std::fs::read_to_string(p).expect("report"))
        .collect();
    figures.iter().filter(|f| !reports.contains(f.as_str())).cloned().collect()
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
fn the_noise_benchmark_page_quotes_the_published_reports() {
    let page = std::fs::read_to_string(root().join("docs/noise-benchmark.md")).expect("docs/noise-benchmark.md");
    let quoted = section(&page, "## The noise benchmark", "## Timing as data");
    let figures = figures(&quoted);
    assert!(figures.len() > 20, "the section's figures: {figures:?}");
    let missing = not_in_reports(&figures, "docs/noise-benchmark");
    assert!(missing.is_empty(), "docs/noise-benchmark.md figures in no published report: {missing:?}");
}

#[test]
fn figures_are_read_as_a_report_prints_them() {
    let got = figures("θ1 3.88e-4 and 1e-10, ratio 0.996 / 1.008; ×2.36 (2.30 to 2.43), 42×, and (so on to x), v0.36.");
    assert_eq!(got, ["3.88e-4", "1e-10", "0.996", "1.008", "×2.36 (2.30 to 2.43)"]);
}

/// Every decimal (`37.6`, `1.56`) and every number of five digits or more
/// (`30341` ticks/s) in `text`.
fn measured(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        let word = word.trim_matches('.');
        let decimal = word.split('.').count() == 2 && word.split('.').all(|p| !p.is_empty());
        if decimal || (word.len() >= 5 && word.chars().all(|c| c.is_ascii_digit())) {
            out.push(word.to_owned());
        }
    }
    out
}

#[test]
fn the_latency_page_summary_quotes_the_latency_reports() {
    let page = std::fs::read_to_string(root().join("docs/latency.md")).expect("docs/latency.md");
    let quoted = section(&page, "## Latency, jitter and rate", "## The three chains");
    let figures = measured(&quoted);
    assert!(figures.len() > 10, "the section's figures: {figures:?}");
    let missing = not_in_reports(&figures, "docs/latency");
    assert!(missing.is_empty(), "docs/latency.md figures in no published report: {missing:?}");
    assert_eq!(measured("p50 37.6 us, 1.56x, 30341 ticks/s at 1000 Hz, v0.36."), ["37.6", "1.56", "30341", "0.36"]);
}

/// The README's status line on the loop at the floor quotes the latency
/// reports it links (its ratios, `1.09 / 1.25`, in `docs/latency/NAME.md`).
#[test]
fn the_readme_s_latency_status_quotes_the_reports_it_links() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let status = section(&readme, "(issue 19", "[docs/latency.md]");
    let links: Vec<&str> = status.split("](").skip(1).filter_map(|l| l.split(')').next()).collect();
    assert!(!links.is_empty(), "no linked report in {status:?}");
    let reports: String =
        links.iter().map(|l| std::fs::read_to_string(root().join(l)).unwrap_or_else(|e| panic!("{l}: {e}"))).collect();
    let ratios: Vec<String> = measured(&status).into_iter().filter(|f| f.len() == 4).collect();
    assert!(ratios.len() >= 4, "the status's ratios: {ratios:?}");
    let missing: Vec<_> = ratios.iter().filter(|r| !reports.contains(r.as_str())).collect();
    assert!(missing.is_empty(), "README status figures not in {links:?}: {missing:?}");
}

/// The page of the stack across hosts (`docs/hosts.md`) and the README's
/// row for zenoh quote the reports of `scripts/bench-hosts.sh` and
/// `scripts/bench-tunnel.sh` (`docs/hosts/*.md`).
#[test]
fn the_hosts_page_and_the_readme_s_transport_row_quote_the_hosts_reports() {
    let page = std::fs::read_to_string(root().join("docs/hosts.md")).expect("docs/hosts.md");
    // Its verdict per transport quotes the noise benchmark's reports.
    let mut page_figures = measured(&page);
    page_figures.extend(figures(&page));
    assert!(page_figures.len() > 8, "the page's figures: {page_figures:?}");
    let missing = not_in_reports(&not_in_reports(&page_figures, "docs/hosts"), "docs/noise-benchmark");
    assert!(missing.is_empty(), "docs/hosts.md figures in no published report: {missing:?}");
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let row = readme.lines().find(|l| l.starts_with("| zenoh")).expect("the README's zenoh row");
    // Every number of the row: decimals, and the counts and seconds.
    let figures: Vec<String> =
        row.split(|c: char| !(c.is_ascii_digit() || c == '.')).map(|w| w.trim_matches('.').to_owned()).collect();
    let figures: Vec<String> = figures.into_iter().filter(|w| w.len() >= 3).collect();
    assert!(figures.len() >= 6, "the row's figures: {figures:?}");
    let missing = not_in_reports(&figures, "docs/hosts");
    assert!(missing.is_empty(), "README zenoh row figures in no published report: {missing:?}");
}
