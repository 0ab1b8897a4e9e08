//! What the benchmarks share: the `fiv` binary's allocator (so they time what it does) and
//! reading their command-line options.

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The value after `name` on the command line, parsed, or `default`.
pub fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The comma-separated values after `name` (or in `default`), those that parse.
// Not every bench reads a list.
#[allow(dead_code)]
pub fn list_arg<T: std::str::FromStr>(args: &[String], name: &str, default: &str) -> Vec<T> {
    arg(args, name, default.to_string())
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect()
}
