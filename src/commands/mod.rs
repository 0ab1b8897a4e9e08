//! The subcommands, one file each; `main.rs` parses arguments and dispatches here.

pub mod bake;
pub mod batch;
pub mod device;
pub mod inspect;
pub mod live;
pub mod progress;
pub mod render;
pub mod study;
pub mod tonemap;
pub mod viewer;
pub mod watch;
