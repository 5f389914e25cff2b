//! The `render`, `compare` and `info` subcommands.

mod info;
pub mod memory;
mod render;

pub use info::info;
pub use render::{compare, render};
