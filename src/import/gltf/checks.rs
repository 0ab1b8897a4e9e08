//! What the glTF crate's reader does not check and fiv does before reading a file's data: that
//! accessors lie in their buffers and have the types the specification allows, that sparse
//! indices name elements, that nodes form trees, and that data URIs are base64. Each failure
//! is a message naming the accessor, node or buffer.

use gltf::accessor::{DataType, Dimensions};

/// That an accessor's elements lie inside its bufferView, and the view inside its buffer: the
/// crate's reader answers `None` for data past the end, which would read as a missing attribute.
pub(super) fn check_accessor(
    accessor: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
    what: &str,
) -> Result<(), String> {
    let Some(view) = accessor.view() else {
        return Ok(());
    };
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    let needed = match accessor.count() {
        0 => 0,
        n => accessor
            .offset()
            .saturating_add(stride.saturating_mul(n - 1))
            .saturating_add(element),
    };
    if needed > view.length() {
        return Err(format!(
            "accessor {} ({what}): {} elements from byte {} need {needed} bytes of bufferView {}, \
             which has {}",
            accessor.index(),
            accessor.count(),
            accessor.offset(),
            view.index(),
            view.length()
        ));
    }
    let buffer = view.buffer().index();
    let have = buffers.get(buffer).map_or(0, |d| d.0.len());
    let end = view.offset().saturating_add(view.length());
    if end > have {
        return Err(format!(
            "bufferView {} ends at byte {end} of buffer {buffer}, which has {have} bytes",
            view.index()
        ));
    }
    Ok(())
}

/// Component types an attribute may have (glTF 2.0, 3.7.2.1), and whether integer ones must be
/// normalized.
pub(super) struct Components(&'static [DataType], bool);

pub(super) const FLOAT: Components = Components(&[DataType::F32], false);
pub(super) const FLOAT_OR_NORMALIZED: Components =
    Components(&[DataType::F32, DataType::U8, DataType::U16], true);
pub(super) const UNSIGNED: Components =
    Components(&[DataType::U8, DataType::U16, DataType::U32], false);
pub(super) const JOINT_INDICES: Components = Components(&[DataType::U8, DataType::U16], false);

/// That an accessor has a type and component type the specification allows for `what`: the
/// crate's reader would otherwise read, say, bytes or a VEC2 as float VEC3s.
pub(super) fn check_accessor_type(
    accessor: &gltf::Accessor,
    what: &str,
    dimensions: &[Dimensions],
    Components(types, normalized): Components,
) -> Result<(), String> {
    let (d, t) = (accessor.dimensions(), accessor.data_type());
    let integer = t != DataType::F32;
    if !dimensions.contains(&d)
        || !types.contains(&t)
        || (integer && normalized && !accessor.normalized())
    {
        return Err(format!(
            "accessor {} ({what}) is {d:?} of {t:?}{}; expected {} of {}",
            accessor.index(),
            if accessor.normalized() {
                " (normalized)"
            } else {
                ""
            },
            dimensions
                .iter()
                .map(|d| format!("{d:?}"))
                .collect::<Vec<_>>()
                .join(" or "),
            types
                .iter()
                .map(|t| match (t, normalized) {
                    (DataType::F32, _) => "F32".to_string(),
                    (t, true) => format!("normalized {t:?}"),
                    (t, false) => format!("{t:?}"),
                })
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(())
}

/// That every index of an accessor's sparse substitution names one of its elements (the
/// crate's reader skips one past `count` without a word).
pub(super) fn check_sparse_indices(
    accessor: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Result<(), String> {
    use gltf::accessor::sparse::IndexType;
    let Some(sparse) = accessor.sparse() else {
        return Ok(());
    };
    let indices = sparse.indices();
    let view = indices.view();
    let size = match indices.index_type() {
        IndexType::U8 => 1,
        IndexType::U16 => 2,
        IndexType::U32 => 4,
    };
    let buffer = buffers
        .get(view.buffer().index())
        .map_or(&[][..], |d| d.0.as_slice());
    let start = view.offset().saturating_add(indices.offset());
    let bytes = start
        .checked_add(sparse.count().saturating_mul(size))
        .filter(|&end| end <= buffer.len() && end <= view.offset().saturating_add(view.length()))
        .map(|end| &buffer[start..end])
        .ok_or_else(|| {
            format!(
                "accessor {}: its {} sparse indices lie past the end of bufferView {}",
                accessor.index(),
                sparse.count(),
                view.index()
            )
        })?;
    for (k, chunk) in bytes.chunks_exact(size).enumerate() {
        let index = chunk
            .iter()
            .rev()
            .fold(0usize, |v, &b| (v << 8) | b as usize);
        if index >= accessor.count() {
            return Err(format!(
                "accessor {}: sparse index {k} is {index}, past its {} elements",
                accessor.index(),
                accessor.count()
            ));
        }
    }
    Ok(())
}

/// That the nodes form trees, as glTF requires: a node is the child of at most one node (and
/// then no scene's root), and no node is its own ancestor. Each failure is named for what it
/// is, a node used twice or a cycle. Returns each node's parent.
pub(super) fn check_hierarchy(document: &gltf::Document) -> Result<Vec<Option<usize>>, String> {
    let count = document.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; count];
    for node in document.nodes() {
        for child in node.children() {
            if let Some(first) = parent[child.index()] {
                return Err(format!(
                    "node {} is a child of both node {first} and node {}; glTF nodes form \
                     trees (a node has at most one parent: reuse a mesh, not a node)",
                    child.index(),
                    node.index()
                ));
            }
            parent[child.index()] = Some(node.index());
        }
    }
    for start in 0..count {
        let mut at = start;
        for _ in 0..=count {
            match parent[at] {
                Some(p) if p == start => {
                    return Err(format!(
                        "node {start} is its own ancestor (the node hierarchy has a cycle)"
                    ))
                }
                Some(p) => at = p,
                None => break,
            }
        }
    }
    for scene in document.scenes() {
        for root in scene.nodes() {
            if let Some(p) = parent[root.index()] {
                return Err(format!(
                    "node {} is a root of scene {} and a child of node {p}; glTF nodes form trees",
                    root.index(),
                    scene.index()
                ));
            }
        }
    }
    Ok(parent)
}

/// A buffer's `data:` URI, checked before the crate decodes it (its own message is the base64
/// decoder's, "Invalid byte 33, offset 0."): a `;base64,` payload of base64 characters.
pub(super) fn check_data_uri(data: &str) -> Result<(), String> {
    let Some((_, payload)) = data.split_once(";base64,") else {
        return Err("is not base64 (expected data:application/octet-stream;base64,…)".to_string());
    };
    let bad = payload
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || matches!(c, '+' | '/' | '=' | '-' | '_')));
    match bad {
        Some((at, c)) => Err(format!(
            "holds {c:?} at character {at} of its base64 payload, which is not a base64 character"
        )),
        None => Ok(()),
    }
}
