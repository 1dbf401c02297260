//! Accessors within their views, views within their buffers, buffers
//! within the bytes behind them.

use gltf::json::validation::Checked;

use super::images::{data_uri_length, resolve_uri};
use super::{BufferSources, Validator};
use crate::scene::data::Meshopt;

impl Validator<'_> {
    /// Accessors within their views, views within their buffers, buffers
    /// within the bytes behind them: all in u64, before anything is read.
    pub(super) fn extents(&mut self, sources: &BufferSources) {
        let r = self.root;
        // The importer reads each external buffer whole, however little of
        // it the file declares: their files together are budgeted.
        let mut external = 0u64;
        // EXT_meshopt_compression's fallback buffers, allocated and decoded into.
        let mut fallback = 0u64;
        for (i, b) in r.buffers.iter().enumerate() {
            let declared = b.byte_length.0;
            if declared == 0 {
                self.problem(
                    format!("buffers[{i}].byteLength"),
                    "is 0; a buffer holds at least one byte",
                );
            }
            let available = match &b.uri {
                None if i == 0 => sources.blob.map(|blob| blob.len() as u64),
                None => None,
                Some(uri) if uri.starts_with("data:") => data_uri_length(uri),
                Some(uri) => resolve_uri(sources.dir, uri)
                    .and_then(|p| crate::files::regular_file_len(&p).ok())
                    .inspect(|&n| external = external.saturating_add(n)),
            };
            match available {
                Some(n) if n < declared => self.problem(
                    format!("buffers[{i}].byteLength"),
                    format!("{declared} bytes declared, but only {n} are there (a truncated or wrong file)"),
                ),
                None if b.uri.is_none() && crate::scene::data::is_meshopt_fallback(b) => {
                    fallback = fallback.saturating_add(declared);
                }
                None if b.uri.is_none() => self.problem(
                    format!("buffers[{i}]"),
                    "has no uri and there is no binary chunk for it",
                ),
                _ => {}
            }
        }
        let budgets = self.budgets;
        if external > budgets.external_buffer_bytes {
            self.problem(
                "buffers",
                format!(
                    "its external buffers' files hold {external} bytes together, {}",
                    budgets.above(budgets.external_buffer_bytes)
                ),
            );
        }
        if fallback > budgets.decoded_bytes {
            self.problem(
                "buffers",
                format!(
                    "its EXT_meshopt_compression fallback buffers hold {fallback} bytes together, {}",
                    budgets.above(budgets.decoded_bytes)
                ),
            );
        }
        for (i, v) in r.buffer_views.iter().enumerate() {
            if let Some(m) = crate::scene::data::Meshopt::of(v) {
                self.meshopt_view(i, v, m);
            }
            let Some(buffer) = r.buffers.get(v.buffer.value()) else {
                continue;
            };
            let start = v.byte_offset.map_or(0, |o| o.0);
            let end = start.checked_add(v.byte_length.0);
            if end.is_none_or(|e| e > buffer.byte_length.0) {
                self.problem(
                    format!("bufferViews[{i}]"),
                    format!(
                        "bytes {start} + {} run past buffers[{}] ({} bytes)",
                        v.byte_length.0,
                        v.buffer.value(),
                        buffer.byte_length.0
                    ),
                );
            }
            if let Some(s) = v.byte_stride
                && !(4..=252).contains(&s.0)
            {
                self.problem(
                    format!("bufferViews[{i}].byteStride"),
                    format!("{} is not from 4 to 252", s.0),
                );
            }
        }
        for (i, a) in r.accessors.iter().enumerate() {
            let (Checked::Valid(component), Checked::Valid(kind)) = (&a.component_type, &a.type_)
            else {
                self.problem(
                    format!("accessors[{i}]"),
                    "has an invalid componentType or type",
                );
                continue;
            };
            let element = (component.0.size() * kind.multiplicity()) as u64;
            if let Some(view) = a.buffer_view.and_then(|v| r.buffer_views.get(v.value())) {
                let stride = view.byte_stride.map_or(element, |s| s.0 as u64);
                let offset = a.byte_offset.map_or(0, |o| o.0);
                let count = a.count.0;
                let needed = count
                    .checked_sub(1)
                    .map_or(Some(0), |c| {
                        c.checked_mul(stride).and_then(|b| b.checked_add(element))
                    })
                    .and_then(|b| b.checked_add(offset));
                if needed.is_none_or(|n| n > view.byte_length.0) {
                    self.problem(
                        format!("accessors[{i}].count"),
                        format!(
                            "{count} elements of {element} bytes (stride {stride}, offset {offset}) exceed bufferViews[{}] ({} bytes)",
                            a.buffer_view.map_or(0, |v| v.value()),
                            view.byte_length.0
                        ),
                    );
                }
            }
            if let Some(s) = &a.sparse {
                let count = s.count.0;
                let index_size = match &s.indices.component_type {
                    Checked::Valid(c) => c.0.size() as u64,
                    Checked::Invalid => 4,
                };
                for (name, view, offset, size) in [
                    (
                        "indices",
                        s.indices.buffer_view,
                        s.indices.byte_offset.0,
                        index_size,
                    ),
                    (
                        "values",
                        s.values.buffer_view,
                        s.values.byte_offset.0,
                        element,
                    ),
                ] {
                    let Some(v) = r.buffer_views.get(view.value()) else {
                        continue;
                    };
                    let needed = count.checked_mul(size).and_then(|b| b.checked_add(offset));
                    if needed.is_none_or(|n| n > v.byte_length.0) {
                        self.problem(
                            format!("accessors[{i}].sparse.{name}"),
                            format!(
                                "{count} entries of {size} bytes exceed bufferViews[{}] ({} bytes)",
                                view.value(),
                                v.byte_length.0
                            ),
                        );
                    }
                }
                if count > a.count.0 {
                    self.problem(
                        format!("accessors[{i}].sparse.count"),
                        format!("{count} is more than the accessor's count {}", a.count.0),
                    );
                }
            }
        }
    }
}

impl Validator<'_> {
    /// A compressed view: its object as the extension defines it, its
    /// compressed bytes within their buffer, its decoded bytes within the view.
    fn meshopt_view(&mut self, i: usize, v: &gltf::json::buffer::View, m: Result<Meshopt, String>) {
        let at = format!("bufferViews[{i}].extensions.EXT_meshopt_compression");
        let m = match m.and_then(|m| m.check().map(|()| m)) {
            Ok(m) => m,
            Err(e) => return self.problem(at, e),
        };
        match self.root.buffers.get(m.buffer) {
            None => self.index(
                format!("{at}.buffer"),
                m.buffer,
                "buffers",
                self.root.buffers.len(),
            ),
            Some(b)
                if m.byte_offset
                    .checked_add(m.byte_length)
                    .is_none_or(|e| e > b.byte_length.0) =>
            {
                self.problem(
                    at.clone(),
                    format!(
                        "compressed bytes {} + {} run past buffers[{}] ({} bytes)",
                        m.byte_offset, m.byte_length, m.buffer, b.byte_length.0
                    ),
                )
            }
            Some(_) => {}
        }
        if m.decoded_len() > v.byte_length.0 {
            self.problem(
                at,
                format!(
                    "{} elements of {} bytes decode to more than the view's {} bytes",
                    m.count, m.byte_stride, v.byte_length.0
                ),
            );
        }
    }
}
