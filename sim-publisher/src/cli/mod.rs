//! One module per subcommand. Each exposes `Args` (clap) and `run(Args) -> anyhow::Result<()>`.

pub mod array_library;
pub mod body;
pub mod build_library;
pub mod dataset;
pub mod evaluate;
pub mod limits;
pub mod regime;
pub mod report;
pub mod sensors;
pub mod signal;
pub mod stream;
pub mod stream_array;
