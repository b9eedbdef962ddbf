//! The pre-integration table on the device, for every stage that looks segments up in it: a storage
//! buffer of the CPU's entries, or a filtered 3D texture.

use super::common::{scoped, storage};
use super::GpuContext;
use crate::optics::PreintegrationTable;
use crate::{layout, Error, Result};

/// How the walk reads the pre-integration table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// A storage buffer of the CPU's f32 entries, interpolated with the CPU's arithmetic (the default:
    /// the same picture as the CPU to f32 rounding).
    Buffer,
    /// A 3D Rgba16Float texture, interpolated by the sampler (filterable on every device).
    TextureF16,
    /// A 3D Rgba32Float texture, interpolated by the sampler (needs FLOAT32_FILTERABLE).
    TextureF32,
}

impl TableKind {
    pub const NAMES: [&'static str; 3] = ["buffer", "texture-f16", "texture-f32"];

    pub fn parse(name: &str) -> Option<TableKind> {
        Some(match name {
            "buffer" => TableKind::Buffer,
            "texture-f16" => TableKind::TextureF16,
            "texture-f32" => TableKind::TextureF32,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub(crate) fn is_texture(self) -> bool {
        self != TableKind::Buffer
    }
}

/// The pre-integration table on the device.
pub struct GpuTable {
    pub(crate) header: layout::TableHeader,
    pub(crate) kind: TableKind,
    pub(crate) binding: TableBinding,
}

pub(crate) enum TableBinding {
    Buffer(wgpu::Buffer),
    /// The texture, its sampler and the scalar axis (`ScalarAxis::device_words`).
    Texture(wgpu::TextureView, wgpu::Sampler, wgpu::Buffer),
}

impl GpuTable {
    pub fn upload(gpu: &GpuContext, table: &PreintegrationTable, kind: TableKind) -> Result<GpuTable> {
        let mut header = table.header;
        let binding = match kind {
            TableKind::Buffer => {
                // The entries, then the scalar axis's words four to an element, then the light
                // weights where there are (table_buffer.wgsl).
                let words = table.axis.device_words();
                let axis = words.chunks(4).map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0)));
                let mut contents: Vec<[f32; 4]> = table.data.iter().copied().chain(axis).collect();
                if let Some(light) = &table.light {
                    header.light_offset = contents.len() as u32;
                    contents.extend_from_slice(light);
                }
                TableBinding::Buffer(storage(gpu, "the pre-integration table", &contents)?)
            }
            TableKind::TextureF16 | TableKind::TextureF32 if table.light.is_some() => {
                return Err(Error::Usage(format!("--gpu-table {}: shadows and ambient occlusion read the light weights from the table's buffer; use --gpu-table buffer", kind.name())));
            }
            TableKind::TextureF16 | TableKind::TextureF32 => {
                let (view, sampler) = scoped(gpu, "uploading the pre-integration table", || texture(gpu, table, kind))??;
                TableBinding::Texture(view, sampler, storage(gpu, "the pre-integration table's scalar axis", &table.axis.device_words())?)
            }
        };
        Ok(GpuTable { header, kind, binding })
    }

    pub fn kind(&self) -> TableKind {
        self.kind
    }

    /// The bind-group entries of the table: binding 7 (the buffer holds the scalar axis too), and
    /// for a texture its sampler at 10 and the scalar axis at 13 (what
    /// `shaders/common/table_buffer.wgsl` and `table_texture.wgsl` declare).
    pub(crate) fn bind_entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        match &self.binding {
            TableBinding::Buffer(b) => vec![wgpu::BindGroupEntry { binding: 7, resource: b.as_entire_binding() }],
            TableBinding::Texture(view, sampler, axis) => vec![
                wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(view) },
                wgpu::BindGroupEntry { binding: 10, resource: wgpu::BindingResource::Sampler(sampler) },
                wgpu::BindGroupEntry { binding: 13, resource: axis.as_entire_binding() },
            ],
        }
    }

    pub(crate) fn bytes(&self) -> u64 {
        match &self.binding {
            TableBinding::Buffer(b) => b.size(),
            TableBinding::Texture(v, _, axis) => {
                let t = v.texture();
                let texel = if self.kind == TableKind::TextureF16 { 8 } else { 16 };
                (t.width() * t.height() * t.depth_or_array_layers()) as u64 * texel + axis.size()
            }
        }
    }
}

/// The largest optical depth an f16 texel holds (f16's largest finite value is 65504).
const F16_MAX_DEPTH: f32 = 65000.0;

/// The table as a filtered 3D texture: x the length, y s_back, z s_front, as `data` is laid out.
fn texture(gpu: &GpuContext, table: &PreintegrationTable, kind: TableKind) -> Result<(wgpu::TextureView, wgpu::Sampler)> {
    let (ns, nl) = (table.header.n_scalar, table.header.n_length);
    let f32_texture = kind == TableKind::TextureF32;
    if f32_texture && !gpu.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        return Err(Error::Gpu(format!("{} cannot filter Rgba32Float textures (no FLOAT32_FILTERABLE): use --gpu-table texture-f16 or buffer", gpu.info.name)));
    }
    let max = gpu.device.limits().max_texture_dimension_3d;
    if ns.max(nl) > max {
        return Err(Error::Gpu(format!("a {ns}x{ns}x{nl} table is past {}'s largest 3D texture ({max} per side): use --gpu-table buffer", gpu.info.name)));
    }
    let size = wgpu::Extent3d { width: nl, height: ns, depth_or_array_layers: ns };
    let (format, bytes): (wgpu::TextureFormat, Vec<u8>) = if f32_texture {
        (wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&table.data).to_vec())
    } else {
        // Depths past f16's range (65504) clamp: at that depth nothing behind shows anyway, and an
        // infinity would make the filter's zero weights NaN.
        let halves: Vec<u16> = table.data.iter().flat_map(|e| [e[0], e[1], e[2], e[3].min(F16_MAX_DEPTH)]).map(|v| half::f16::from_f32(v).to_bits()).collect();
        (wgpu::TextureFormat::Rgba16Float, bytemuck::cast_slice(&halves).to_vec())
    };
    let texel = if f32_texture { 16 } else { 8 };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("table"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gpu.queue.write_texture(
        texture.as_image_copy(),
        &bytes,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(nl * texel), rows_per_image: Some(ns) },
        size,
    );
    let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("table"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    Ok((texture.create_view(&Default::default()), sampler))
}
