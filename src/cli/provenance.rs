//! Where and when a measurement was made: the UTC date, this machine, the commit built. Every table
//! tetvr writes carries it, so a figure can be traced to its run.

use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// UTC, YYYY-MM-DD HH:MM.
    pub date: String,
    /// CPU model, logical cores and memory, from /proc (Linux), else the OS name.
    pub machine: String,
    pub commit: &'static str,
}

impl Provenance {
    pub fn now() -> Provenance {
        Provenance { date: utc_now(), machine: machine(), commit: env!("TETVR_COMMIT") }
    }

    /// One line for a report's header.
    pub fn line(&self) -> String {
        format!("{} UTC, {}, commit {}", self.date, self.machine, self.commit)
    }
}

fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}", rem / 3600, rem % 3600 / 60)
}

/// Howard Hinnant's days-to-civil: (year, month, day) of the day `z` days after 1970-01-01.
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| s.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|s| s.trim().to_string()));
    let memory = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| s.lines().next().and_then(|l| l.split_whitespace().nth(1)).and_then(|kb| kb.parse::<f64>().ok())).map(|kb| format!(", {:.0} GiB", kb / 1048576.0));
    format!("{} x {cores} cores{}", cpu.unwrap_or_else(|| std::env::consts::OS.to_string()), memory.unwrap_or_default())
}

#[cfg(test)]
mod tests {
    #[test]
    fn days_map_to_the_civil_calendar() {
        assert_eq!(super::civil_from_days(0), (1970, 1, 1));
        assert_eq!(super::civil_from_days(20_437), (2025, 12, 15));
        assert_eq!(super::civil_from_days(11_016), (2000, 2, 29));
    }
}
