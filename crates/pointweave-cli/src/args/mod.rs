//! Flag groups shared by several subcommands.

pub mod budget;
pub mod common;
pub mod output;

/// A combination of flags that does not make sense: reported like clap's own usage errors
/// (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Returns early with a [`UsageError`].
#[macro_export]
macro_rules! usage_bail {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::args::UsageError(format!($($arg)*))))
    };
}
