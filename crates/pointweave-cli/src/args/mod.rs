//! Flag groups shared by several subcommands.

pub mod common;
pub mod output;
