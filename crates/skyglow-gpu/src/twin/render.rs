//! The twin of `shaders/render.wgsl`'s helper: a tile's pixel in the virtual image (its entry
//! points' twins are the host's tile loop and [`render_pixel`](super::render_pixel)).

/// The pixel (x, y) of the virtual image that pixel `pixel` of a tile is.
pub fn render_tile_pixel(frame: &crate::layout::GpuFrame, pixel: u32) -> [u32; 2] {
    let index = frame.tile_first_pixel + pixel;
    [
        frame.x0 + index % frame.width,
        frame.y0 + index / frame.width,
    ]
}
