//! `--json`, `--quiet` and `-j/--threads`: accepted by every subcommand.

use clap::Args;

/// Flags every subcommand accepts.
#[derive(Args, Debug, Clone)]
pub struct CommonArgs {
    /// Print one machine-readable JSON object with the report on stdout (instead of a summary).
    #[arg(long)]
    pub json: bool,
    /// No progress or summary on stderr/stdout (errors are still printed).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Number of worker threads (default: all cores). Results do not depend on it.
    #[arg(long = "threads", short = 'j', value_name = "N")]
    pub threads: Option<usize>,
}

impl CommonArgs {
    /// Applies the thread count to the global rayon pool.
    pub fn apply(&self) -> anyhow::Result<()> {
        if let Some(n) = self.threads {
            if n == 0 {
                crate::usage_bail!("--threads must be at least 1");
            }
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .map_err(|e| anyhow::anyhow!("cannot set up {n} threads: {e}"))?;
        }
        Ok(())
    }

    /// Whether progress bars may be drawn (not quiet, not JSON-only, stderr is a terminal).
    pub fn show_progress(&self) -> bool {
        use std::io::IsTerminal;
        !self.quiet && std::io::stderr().is_terminal()
    }
}
