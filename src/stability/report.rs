//! The stability table as Markdown (for people) and JSON (for scripts).

use super::{Case, Row, Verdict};

/// Numbers as the table shows them: "-" where a row has none.
fn count(v: Option<u64>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

fn error(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1e}"))
}

fn verdict(v: &Verdict) -> String {
    match v {
        Verdict::Pass => "pass".into(),
        Verdict::Fail(why) => format!("**FAIL**: {why}"),
        Verdict::KnownLimit(why) => format!("known limit: {why}"),
        Verdict::Skipped(why) => format!("skipped: {why}"),
    }
}

/// The table: one line per case x method, the cases described below it. `header`: where and when it
/// was measured.
pub fn markdown(rows: &[Row], cases: &[Case], header: &str) -> String {
    let mut out = format!("# tetvr stability\n\n{header}\n\n");
    let (pass, fail, limit, skip) = tally(rows);
    out += &format!("{pass} pass, {fail} fail, {limit} known limits, {skip} skipped.\n\n");
    out += "| case | method | bound | lost | stuck | NaN px | RMSE | max | conflicts | closed | ms | verdict |\n";
    out += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let closed = r.iso_closed.map_or("-".into(), |c| if c { "yes".to_string() } else { "no".to_string() });
        let ms = r.ms.map_or("-".into(), |ms| format!("{ms:.1}"));
        let conflicts = match (r.order_conflicts, r.cycle_breaks) {
            (Some(c), Some(b)) if b > 0 => format!("{c} ({b} cycle breaks)"),
            (c, _) => count(c),
        };
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {closed} | {ms} | {} |\n",
            r.case,
            r.method,
            r.bound,
            count(r.lost_rays),
            count(r.stuck_rays),
            count(r.nan_pixels),
            error(r.rmse),
            error(r.max_abs),
            conflicts,
            verdict(&r.verdict)
        );
    }
    out += "\n## Cases\n\n";
    for c in cases.iter().filter(|c| rows.iter().any(|r| r.case == c.name)) {
        out += &format!("- **{}**: {}\n", c.name, c.what);
    }
    out
}

/// (pass, fail, known limit, skipped) counts.
pub fn tally(rows: &[Row]) -> (usize, usize, usize, usize) {
    let n = |f: fn(&Verdict) -> bool| rows.iter().filter(|r| f(&r.verdict)).count();
    (n(|v| matches!(v, Verdict::Pass)), n(|v| matches!(v, Verdict::Fail(_))), n(|v| matches!(v, Verdict::KnownLimit(_))), n(|v| matches!(v, Verdict::Skipped(_))))
}

/// One line per case: the error of each volume method (RMSE / max, and its verdict) and the other rows'
/// verdicts, for the README.
pub fn summary(rows: &[Row], cases: &[Case], header: &str) -> String {
    const COLUMNS: [&str; 4] = ["raycast", "raycast-gpu", "project", "project-gpu"];
    let mut out = format!("{header}\n\n| case | {} | other rows |\n|---|---|---|---|---|---|\n", COLUMNS.join(" | "));
    let mark = |v: &Verdict| match v {
        Verdict::Pass => "pass",
        Verdict::Fail(_) => "**FAIL**",
        Verdict::KnownLimit(_) => "known limit",
        Verdict::Skipped(_) => "skipped",
    };
    for c in cases {
        let of_case: Vec<&Row> = rows.iter().filter(|r| r.case == c.name).collect();
        if of_case.is_empty() {
            continue;
        }
        let cell = |method: &str| match of_case.iter().find(|r| r.method == method) {
            Some(r) if r.rmse.is_some() => format!("{} / {} {}", error(r.rmse), error(r.max_abs), mark(&r.verdict)),
            Some(r) => mark(&r.verdict).to_string(),
            None => "-".into(),
        };
        let others: Vec<String> = of_case.iter().filter(|r| !COLUMNS.contains(&r.method.as_str())).map(|r| format!("{} {}", r.method, mark(&r.verdict))).collect();
        out += &format!("| {} | {} | {} | {} | {} | {} |\n", c.name, cell("raycast"), cell("raycast-gpu"), cell("project"), cell("project-gpu"), others.join(", "));
    }
    out
}
