//! `inspector`: live view of the lateral-line pipeline (stub: filled in by the pipeline issue).
fn main() {
    eprintln!("inspector: not implemented yet");
    std::process::exit(1);
}
