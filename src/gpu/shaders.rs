//! WGSL sources and their validation. Each entry file in `shaders/` is compiled together with the
//! shared `fiv_common.wgsl` (WGSL has no includes); the entry file comes first so that naga's line
//! numbers point into it, and errors past its end are mapped back into the common file.
//!
//! Every module is parsed and validated with naga before wgpu sees it, so a bad shader is a
//! located [`ShaderError`], never a device-lost panic.

use std::path::Path;

use thiserror::Error;

/// The shared declarations every FIV entry file is compiled with.
pub const COMMON: ShaderFile = ShaderFile {
    name: "fiv_common.wgsl",
    source: include_str!("../../shaders/fiv_common.wgsl"),
};
pub const GBUFFER: ShaderFile = ShaderFile {
    name: "fiv_gbuffer.wgsl",
    source: include_str!("../../shaders/fiv_gbuffer.wgsl"),
};
pub const SHADE: ShaderFile = ShaderFile {
    name: "fiv_shade.wgsl",
    source: include_str!("../../shaders/fiv_shade.wgsl"),
};
pub const SHADOW: ShaderFile = ShaderFile {
    name: "fiv_shadow.wgsl",
    source: include_str!("../../shaders/fiv_shadow.wgsl"),
};
/// Every FIV entry file.
pub const ENTRY_FILES: [ShaderFile; 3] = [GBUFFER, SHADE, SHADOW];

/// One WGSL file, by its name in `shaders/`.
#[derive(Debug, Clone, Copy)]
pub struct ShaderFile {
    pub name: &'static str,
    pub source: &'static str,
}

#[derive(Debug, Error)]
#[error("shaders/{file}:{line}:{column}: {message}")]
pub struct ShaderError {
    pub file: String,
    pub line: u32,
    pub column: u32,
    pub message: String,
}

/// An entry file joined with the common declarations, validated.
pub struct ShaderModule {
    pub source: String,
    pub module: naga::Module,
}

/// Joins `entry` with `common` and `generated` (the constants written from Rust definitions:
/// `render::gpu::constants` for the FIV files) and validates the result with naga.
pub fn compile(
    entry: &str,
    entry_name: &str,
    common: &str,
    generated: &str,
) -> Result<ShaderModule, ShaderError> {
    let source = format!("{entry}\n{common}\n{generated}");
    let entry_lines = entry.lines().count() as u32 + 1;
    let locate = |loc: Option<naga::SourceLocation>, message: String| {
        let (line, column) = loc.map_or((0, 0), |l| (l.line_number, l.line_position));
        let (file, line) = if line > entry_lines {
            (COMMON.name.to_string(), line - entry_lines)
        } else {
            (entry_name.to_string(), line)
        };
        ShaderError {
            file,
            line,
            column,
            message,
        }
    };
    let module = naga::front::wgsl::parse_str(&source).map_err(|e| {
        let labels: Vec<String> = e.labels().map(|(_, l)| l.to_string()).collect();
        let detail = if labels.is_empty() {
            String::new()
        } else {
            format!(" ({})", labels.join("; "))
        };
        locate(e.location(&source), format!("{}{detail}", e.message()))
    })?;
    // `unpack2x16float` (f16 grids) needs SHADER_FLOAT16_IN_FLOAT32, which wgpu grants wherever
    // the downlevel flag SHADER_F16_IN_F32 is set: every Vulkan, Metal and DX12 device.
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default() | naga::valid::Capabilities::SHADER_FLOAT16_IN_FLOAT32,
    )
    .validate(&module)
    .map_err(|e| {
        // The validator's message is a chain: "function 'f' is invalid" → the reason.
        let mut message = e.to_string();
        let mut cause = std::error::Error::source(&e);
        while let Some(c) = cause {
            message.push_str(&format!(": {c}"));
            cause = c.source();
        }
        locate(e.location(&source), message)
    })?;
    Ok(ShaderModule { source, module })
}

/// Compiles a built-in entry file with the common file and `generated`.
pub fn compile_builtin(file: ShaderFile, generated: &str) -> Result<ShaderModule, ShaderError> {
    compile(file.source, file.name, COMMON.source, generated)
}

/// Compiles an entry file from a shader folder (for live editing), with that folder's common file.
pub fn compile_from_dir(
    dir: &Path,
    file: ShaderFile,
    generated: &str,
) -> Result<ShaderModule, ShaderError> {
    let read = |name: &str| {
        std::fs::read_to_string(dir.join(name)).map_err(|e| ShaderError {
            file: name.to_string(),
            line: 0,
            column: 0,
            message: format!("cannot read {}: {e}", dir.join(name).display()),
        })
    };
    compile(&read(file.name)?, file.name, &read(COMMON.name)?, generated)
}

/// Size in bytes of the WGSL struct `name` as naga lays it out.
/// A WGSL struct's members with their byte offsets (naga's layout), padding members
/// (`_pad…`) left out, and its size.
pub fn struct_layout(module: &naga::Module, name: &str) -> Option<(Vec<(String, u32)>, u32)> {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).ok()?;
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, ty)| ty.name.as_deref() == Some(name))?;
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        return None;
    };
    let fields = members
        .iter()
        .filter_map(|m| Some((m.name.clone()?, m.offset)))
        .filter(|(n, _)| !n.starts_with("_pad"))
        .collect();
    Some((fields, layouter[handle].size))
}

/// The value of the WGSL constant `name` (a module-scope `const` of a concrete type), so a test
/// can hold it to the host constant it mirrors.
pub fn constant(module: &naga::Module, name: &str) -> Option<naga::Literal> {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))?;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(l) => Some(l),
        _ => None,
    }
}

/// Checks that a host `#[repr(C)]` mirror matches the WGSL struct `name` member by member: the
/// same fields (padding aside) at the same offsets, and the same size. `host` lists the host
/// fields as [`std::mem::offset_of!`] gives them.
pub fn check_mirror(
    module: &naga::Module,
    name: &str,
    host: &[(&str, usize)],
    host_size: usize,
) -> Result<(), String> {
    let (fields, size) = struct_layout(module, name).ok_or(format!("no struct {name}"))?;
    let host: Vec<(String, u32)> = host
        .iter()
        .filter(|(n, _)| !n.starts_with("_pad"))
        .map(|&(n, o)| (n.to_string(), o as u32))
        .collect();
    if fields != host {
        return Err(format!("{name}: shader {fields:?}, host {host:?}"));
    }
    if size as usize != host_size {
        return Err(format!("{name}: shader size {size}, host {host_size}"));
    }
    Ok(())
}

/// `(field, offset)` of each named field of a host struct, for [`check_mirror`].
#[macro_export]
macro_rules! host_fields {
    ($t:ty: $($f:ident),* $(,)?) => {
        [$((stringify!($f), std::mem::offset_of!($t, $f))),*]
    };
}
