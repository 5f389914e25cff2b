//! The `render`, `compare` and `info` subcommands.

mod info;
mod render;

pub use info::info;
pub use render::{compare, render};
