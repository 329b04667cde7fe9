//! Stage timings and the final report: JSON on stdout with `--json`, a short summary otherwise.

use std::time::Instant;

use serde_json::{Map, Value};

/// Collects per-stage wall times (seconds) in the order the stages ran.
#[derive(Default)]
pub struct Timings {
    stages: Vec<(String, f64)>,
}

impl Timings {
    /// Runs `f` as stage `name`, recording its wall time.
    pub fn time<T>(&mut self, name: &str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        self.stages.push((name.to_string(), t.elapsed().as_secs_f64()));
        out
    }

    /// The timings as a JSON object `{stage: seconds}`.
    pub fn to_json(&self) -> Value {
        let mut m = Map::new();
        for (k, v) in &self.stages {
            m.insert(k.clone(), Value::from((v * 1e6).round() / 1e6));
        }
        Value::Object(m)
    }
}

/// A library result's stage list as a JSON object `{stage: seconds}` (keys sorted, as in every
/// JSON object of the CLI); a stage that ran more than once (snap's attempts) is the sum of its
/// runs.
pub fn stages_json(stages: &[(&'static str, f64)]) -> Value {
    let mut m = Map::new();
    for &(name, seconds) in stages {
        let sum = m.get(name).and_then(Value::as_f64).unwrap_or(0.0) + seconds;
        m.insert(name.to_string(), Value::from(sum));
    }
    Value::Object(m)
}

/// Prints the report: the JSON object on stdout with `--json`; otherwise `summary` lines on
/// stdout unless `quiet`.
pub fn emit(json: bool, quiet: bool, report: &Value, summary: &[String]) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else if !quiet {
        for line in summary {
            println!("{line}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_stages_are_summed() {
        let json = stages_json(&[("voxelization", 1.5), ("tracing", 2.0), ("voxelization", 0.25), ("check", 1.0)]);
        let m = json.as_object().unwrap();
        assert_eq!(m.len(), 3);
        assert_eq!(m["voxelization"].as_f64(), Some(1.75));
        assert_eq!(m["tracing"].as_f64(), Some(2.0));
        assert_eq!(stages_json(&[]), Value::Object(Map::new()));
    }
}
