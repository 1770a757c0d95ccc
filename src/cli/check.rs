//! `snowdrift check FILE...`

use std::path::PathBuf;

pub fn run(files: &[PathBuf]) -> bool {
    let mut ok = true;
    for path in files {
        match super::compile_file(path) {
            // One line per system.
            Some((_, c)) => print!("{}", snowdrift::summary(&c.compiled)),
            None => ok = false,
        }
    }
    ok
}
