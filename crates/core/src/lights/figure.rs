//! The paper-style figure: regions and lights drawn over the tone-mapped map.

use super::LightSet;
use crate::envmap::EnvMap;
use crate::image::{Image, tone_map_texel};

/// The paper's figure: the tone-mapped map with each region's border and a
/// marker on each light. `exposure` in stops; `None` picks one that puts the
/// map's median luminance at mid-grey.
pub fn regions_figure(map: &EnvMap, set: &LightSet, exposure: Option<f32>) -> Image {
    let (w, h) = (map.width(), map.height());
    let exposure = exposure.unwrap_or_else(|| auto_exposure(map));
    let scale = 2f32.powf(exposure);
    let mut pixels: Vec<[f32; 4]> = map
        .texels()
        .iter()
        .map(|t| {
            let c = tone_map_texel(*t, scale);
            [c[0], c[1], c[2], 1.0]
        })
        .collect();
    let mut put = |x: i64, y: i64, c: [f32; 4]| {
        if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
            pixels[y as usize * w as usize + x as usize] = c;
        }
    };
    // Borders: the left and top edge of every region (the right and bottom
    // edges are the neighbours' left and top, or the map's edge).
    // Lines two pixels wide from 1024 wide up, so that they survive
    // being shown smaller.
    let border = [0.1, 0.9, 0.2, 1.0];
    let thick = (w as i64 / 512).max(1);
    for l in &set.lights {
        let r = l.region;
        for t in 0..thick {
            for x in r.x0..r.x1 {
                put(x as i64, r.y0 as i64 + t, border);
            }
            for y in r.y0..r.y1 {
                put(r.x0 as i64 + t, y as i64, border);
            }
        }
    }
    // Markers: a small cross, dark outline then a bright centre.
    let marker = [1.0, 0.15, 0.1, 1.0];
    for l in &set.lights {
        let cx = (l.uv[0] * w as f64).floor() as i64;
        let cy = (l.uv[1] * h as f64).floor() as i64;
        let arm = (w as i64 / 400).clamp(1, 4);
        for d in -arm..=arm {
            put(cx + d, cy, marker);
            put(cx, cy + d, marker);
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// The exposure (stops) that puts the map's median luminance at 0.18.
pub fn auto_exposure(map: &EnvMap) -> f32 {
    crate::image::exposure_for_median(map.texels().iter().map(|t| crate::color::luminance(*t)))
}
