//! Checks of an untrusted glTF file before the gltf crate reads it: the binary container's lengths, the
//! animations' indices, each channel's accessors. The gltf crate indexes, unwraps and underflows on what
//! these refuse; the importer runs them first, so that a corrupt file is an error, never a panic. And the
//! files a `.gltf` may name for its buffers.

use std::path::Path;

/// Check the indices in every animation that the gltf crate's validation leaves to its readers (which unwrap
/// them): each channel's sampler and target node.
pub(super) fn check_animation_indices(root: &gltf::json::Root) -> Result<(), String> {
    for (a, anim) in root.animations.iter().enumerate() {
        for (c, ch) in anim.channels.iter().enumerate() {
            if ch.sampler.value() >= anim.samplers.len() {
                return Err(format!(
                    "animation {a}, channel {c} names sampler {} of {}; the file is corrupt",
                    ch.sampler.value(),
                    anim.samplers.len()
                ));
            }
            if ch.target.node.value() >= root.nodes.len() {
                return Err(format!(
                    "animation {a}, channel {c} targets node {} of {}; the file is corrupt",
                    ch.target.node.value(),
                    root.nodes.len()
                ));
            }
        }
    }
    Ok(())
}

/// Check a binary glTF container's header and chunk lengths before the gltf crate reads it (it would index
/// past the end, or underflow, on a corrupt length).
pub(super) fn check_glb(bytes: &[u8]) -> Result<(), String> {
    let word = |at: usize| -> Option<usize> {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let corrupt =
        |what: &str| format!("not a valid .glb: {what}; the file is corrupt or truncated");
    let version = word(4).ok_or_else(|| corrupt("the header is cut short"))?;
    if version != 2 {
        return Err(format!(
            "binary glTF version {version}; this reader reads version 2 (export again as glTF 2.0)"
        ));
    }
    let length = word(8).ok_or_else(|| corrupt("the header is cut short"))?;
    if length < 20 || length > bytes.len() {
        return Err(corrupt(&format!(
            "the header gives a length of {length} bytes, the file holds {}",
            bytes.len()
        )));
    }
    let mut at = 12;
    let mut chunk = 0;
    while at < length {
        let (Some(size), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(corrupt(&format!("chunk {chunk}'s header is cut short")));
        };
        if chunk == 0 && kind != 0x4E4F_534A {
            return Err(corrupt("the first chunk is not JSON"));
        }
        let end = at
            .checked_add(8)
            .and_then(|a| a.checked_add(size))
            .filter(|e| *e <= length)
            .ok_or_else(|| corrupt(&format!("chunk {chunk} of {size} bytes runs past the end")))?;
        at = end;
        chunk += 1;
    }
    Ok(())
}

/// Check an animation channel's sampler accessors before the gltf crate reads them: each has a buffer view
/// inside its buffer, every element inside the view, the element type the reader will take it for (times:
/// scalar floats; translations and scales: float 3-vectors; rotations: 4-vectors of floats or normalized
/// integers), and as many outputs as the interpolation needs for its inputs.
pub(super) fn check_channel(
    ch: &gltf::animation::Channel,
    buffers: &[Vec<u8>],
) -> Result<(), String> {
    use gltf::accessor::{DataType, Dimensions};
    use gltf::animation::{Interpolation, Property};
    let sampler = ch.sampler();
    let (input, output) = (sampler.input(), sampler.output());
    check_accessor(
        &input,
        buffers,
        Dimensions::Scalar,
        &[DataType::F32],
        "keyframe times",
    )?;
    let (dims, types): (Dimensions, &[DataType]) = match ch.target().property() {
        Property::Translation | Property::Scale => (Dimensions::Vec3, &[DataType::F32]),
        Property::Rotation => (
            Dimensions::Vec4,
            &[
                DataType::F32,
                DataType::I8,
                DataType::U8,
                DataType::I16,
                DataType::U16,
            ],
        ),
        // Morph target weights are not read.
        Property::MorphTargetWeights => return Ok(()),
    };
    check_accessor(&output, buffers, dims, types, "keyframe values")?;
    let per_key = if sampler.interpolation() == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if output.count() != input.count().saturating_mul(per_key) {
        return Err(format!(
            "{} keyframe times but {} values (the {:?} interpolation needs {per_key} per time); the file is \
             corrupt",
            input.count(),
            output.count(),
            sampler.interpolation()
        ));
    }
    Ok(())
}

/// Check that the elements of one accessor lie inside its buffer view and buffer, and have the expected type.
pub(super) fn check_accessor(
    acc: &gltf::Accessor,
    buffers: &[Vec<u8>],
    dims: gltf::accessor::Dimensions,
    types: &[gltf::accessor::DataType],
    what: &str,
) -> Result<(), String> {
    let name = format!("the {what} (accessor {})", acc.index());
    if acc.sparse().is_some() {
        return Err(format!(
            "{name} is sparse, which this importer does not read; export without sparse accessors"
        ));
    }
    if acc.dimensions() != dims || !types.contains(&acc.data_type()) {
        return Err(format!(
            "{name} holds {:?} of {:?}, not {dims:?} of {}; the file is corrupt",
            acc.dimensions(),
            acc.data_type(),
            types
                .iter()
                .map(|t| format!("{t:?}"))
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    let Some(view) = acc.view() else {
        return Err(format!("{name} has no buffer view; the file is corrupt"));
    };
    let buffer = buffers.get(view.buffer().index()).ok_or_else(|| {
        format!(
            "{name} names buffer {}, which is missing",
            view.buffer().index()
        )
    })?;
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer.len()) {
        return Err(format!(
            "{name}: buffer view {} ({} bytes from byte {}) runs past the end of its {}-byte buffer; the file is \
             corrupt or truncated",
            view.index(),
            view.length(),
            view.offset(),
            buffer.len()
        ));
    }
    let size = acc.size();
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(format!(
            "{name}: a stride of {stride} bytes is shorter than its {size}-byte elements; the file is corrupt"
        ));
    }
    if acc.count() > 0 {
        let end = (acc.count() - 1)
            .checked_mul(stride)
            .and_then(|v| v.checked_add(acc.offset()))
            .and_then(|v| v.checked_add(size));
        if end.is_none_or(|end| end > view.length()) {
            return Err(format!(
                "{name}: {} elements from byte {} run past the end of its {}-byte buffer view; the file is \
                 corrupt or truncated",
                acc.count(),
                acc.offset(),
                view.length()
            ));
        }
    }
    Ok(())
}

/// A buffer's URI names a file beside the glTF file or in a folder below it: relative, without `..`, not a
/// URL. (Reading from a folder, [`super::load_gltf_clip`] also follows links only within the folder.)
///
/// # Errors
/// What is wrong with the URI, and what to do.
pub fn check_buffer_uri(uri: &str) -> Result<(), String> {
    let path = Path::new(uri);
    let escapes = path.components().any(|c| {
        !matches!(
            c,
            std::path::Component::Normal(_) | std::path::Component::CurDir
        )
    });
    if uri.is_empty() || uri.contains("://") || uri.contains('\\') || escapes {
        return Err(format!(
            "buffer URI {uri:?} does not name a file beside the glTF file or below it (absolute paths, `..` and \
             URLs are refused); put the buffer beside the file, or export a .glb"
        ));
    }
    Ok(())
}
