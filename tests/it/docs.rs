//! The users' documentation in the repository (README and docs/): every output the
//! code writes is defined there, every link resolves, and no issue number stands in
//! for an explanation.

use crate::common::{repo, vvl};

fn read(rel: &str) -> String {
    std::fs::read_to_string(repo().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// README.md and every Markdown file of docs/.
fn user_docs() -> Vec<(String, String)> {
    let mut files = vec![("README.md".to_string(), read("README.md"))];
    let mut names: Vec<_> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".md"))
        .collect();
    names.sort();
    for n in names {
        let rel = format!("docs/{n}");
        files.push((rel.clone(), read(&rel)));
    }
    files
}

#[test]
fn every_csv_column_and_summary_key_is_defined_in_reading_the_outputs() {
    let doc = read("docs/outputs.md");
    let mut missing: Vec<String> = Vec::new();
    for c in vvl::record::RUN_COLUMNS
        .iter()
        .chain(vvl::record::MECHANISM_COLUMNS.iter())
    {
        if !doc.contains(&format!("`{c}`")) {
            missing.push(c.to_string());
        }
    }
    for c in vvl::record::mechanism_columns() {
        // The per-pair columns are defined once as `force_<pair>_n`, with the pairs.
        let generic = c
            .strip_prefix("force_")
            .map(|_| "`force_<pair>_n`")
            .or_else(|| c.strip_prefix("friction_").map(|_| "`friction_<pair>_n`"));
        let pair = c
            .strip_prefix("force_")
            .or_else(|| c.strip_prefix("friction_"))
            .and_then(|p| p.strip_suffix("_n"));
        let ok = match (generic, pair) {
            (Some(g), Some(p)) => doc.contains(g) && doc.contains(&format!("`{p}`")),
            _ => doc.contains(&format!("`{c}`")),
        };
        if !ok {
            missing.push(c);
        }
    }
    // The summary's keys, from a real run (table load, short).
    let r = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--json",
        "--set",
        "load.model=\"table\"",
        "--set",
        "sim.t_end_s=0.3",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let mut keys: Vec<String> = s.as_object().unwrap().keys().cloned().collect();
    for nested in [
        "verdict",
        "peak_chamber_pressures_mpa_g",
        "volume_balance",
        "integrator",
    ] {
        keys.extend(s[nested].as_object().unwrap().keys().cloned());
    }
    keys.extend(s["switches"][0].as_object().unwrap().keys().cloned());
    for e in s["events"].as_array().unwrap() {
        keys.extend(e.as_object().unwrap().keys().cloned());
        keys.push(e["kind"].as_str().unwrap().to_string());
    }
    keys.sort();
    keys.dedup();
    // A key is defined where it appears as a word of the page (in a table or a
    // `{key, …}` list).
    let words: std::collections::BTreeSet<&str> = doc
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .collect();
    for k in keys {
        if !words.contains(k.as_str()) {
            missing.push(k);
        }
    }
    assert!(
        missing.is_empty(),
        "not defined in docs/outputs.md: {missing:?}"
    );
}

#[test]
fn every_link_of_the_users_docs_resolves_and_no_issue_numbers_appear() {
    for (rel, text) in user_docs() {
        let base = repo().join(&rel);
        let dir = base.parent().unwrap();
        for target in markdown_links(&text) {
            if target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with('#')
            {
                continue;
            }
            let path = target.split('#').next().unwrap();
            assert!(
                dir.join(path).exists(),
                "{rel}: the link {target} points nowhere"
            );
        }
        for (n, line) in text.lines().enumerate() {
            let l = line.to_lowercase();
            let bad = l.match_indices("issue").any(|(i, _)| {
                l[i + 5..]
                    .trim_start_matches(['s', ' ', '#'])
                    .starts_with(|c: char| c.is_ascii_digit())
            });
            assert!(
                !bad,
                "{rel}:{}: an issue number in the users' docs: {line}",
                n + 1
            );
        }
    }
}

/// The targets of Markdown links and images, `[text](target)`.
fn markdown_links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        if let Some(j) = after.find(')') {
            let t = &after[..j];
            if !t.contains(' ') && !t.is_empty() {
                out.push(t.to_string());
            }
            rest = &after[j..];
        } else {
            break;
        }
    }
    out
}
