//! The `render`, `compare`, `info` and `assemble` subcommands.

mod assemble;
mod info;
pub mod memory;
mod render;

pub use assemble::assemble;
pub use info::info;
pub use render::{compare, render};
