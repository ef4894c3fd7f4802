//! A screenshot of an X display: `xwd -root` read into RGB pixels, and the measures that tell a
//! rendered viewer from a blank window.
//!
//! The X Window Dump format (X11R6 `XWDFile.h`): a header of 25 big-endian `u32` fields (its
//! own size first), the window name, `ncolors` colour-map entries of 12 bytes, then the image,
//! `bytes_per_line` bytes per row. Xvfb at depth 24 writes a ZPixmap of 32 bits per pixel;
//! `byte_order` says how a pixel's bytes are laid out and the three masks where red, green and
//! blue sit in it. Only that layout (32-bit ZPixmap, true colour) is read; anything else is an
//! error naming the field.

use std::collections::HashSet;
use std::path::Path;

/// An RGB image, row-major from the top-left corner.
pub struct Screenshot {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// `width x height` pixels, `[r, g, b]`.
    pub pixels: Vec<[u8; 3]>,
}

/// ZPixmap, the only image format a true-colour `xwd -root` writes.
const ZPIXMAP: u32 = 2;

impl Screenshot {
    /// Decodes an XWD file's bytes.
    pub fn from_xwd(bytes: &[u8]) -> Result<Self, String> {
        let field = |i: usize| -> Result<u32, String> {
            bytes
                .get(4 * i..4 * i + 4)
                .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
                .ok_or_else(|| format!("XWD header cut at field {i}"))
        };
        let header_size = field(0)? as usize;
        let (format, width, height) = (field(2)?, field(4)? as usize, field(5)? as usize);
        let (byte_order, bits_per_pixel, bytes_per_line) =
            (field(7)?, field(11)?, field(12)? as usize);
        let masks = [field(14)?, field(15)?, field(16)?];
        let ncolors = field(19)? as usize;
        if format != ZPIXMAP || bits_per_pixel != 32 {
            return Err(format!(
                "XWD pixmap_format {format}, bits_per_pixel {bits_per_pixel}: only a 32-bit ZPixmap is read"
            ));
        }
        let start = header_size + 12 * ncolors;
        let image = bytes
            .get(start..start + bytes_per_line * height)
            .ok_or("XWD image shorter than bytes_per_line x height")?;
        let channel = |pixel: u32, mask: u32| ((pixel & mask) >> mask.trailing_zeros()) as u8;
        let mut pixels = Vec::with_capacity(width * height);
        for row in image.chunks_exact(bytes_per_line) {
            for b in row[..4 * width].chunks_exact(4) {
                let b = [b[0], b[1], b[2], b[3]];
                let pixel = if byte_order == 0 {
                    u32::from_le_bytes(b)
                } else {
                    u32::from_be_bytes(b)
                };
                pixels.push(masks.map(|m| channel(pixel, m)));
            }
        }
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// How many different colours the whole image has: a blank or single-colour window has one
    /// or two, a rendered viewer (text, plots, shaded spheres) thousands.
    pub fn distinct_colours(&self) -> usize {
        self.pixels.iter().collect::<HashSet<_>>().len()
    }

    /// Saturated, bright pixels (HSV saturation > 0.6, value > 0.5: the chain colours, not the
    /// grey singlets, the dark background or the text) in the rectangle of fractions
    /// `x0..x1`, `y0..y1` of the image, counted per hue sector of 30 degrees.
    pub fn vivid_hues(&self, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> [usize; 12] {
        let mut sectors = [0; 12];
        let xs = (x0 * self.width as f64) as usize..(x1 * self.width as f64) as usize;
        let ys = (y0 * self.height as f64) as usize..(y1 * self.height as f64) as usize;
        for y in ys {
            for x in xs.clone() {
                let [r, g, b] = self.pixels[y * self.width + x].map(f64::from);
                let (max, min) = (r.max(g).max(b), r.min(g).min(b));
                if max <= 127.0 || max - min <= 0.6 * max {
                    continue;
                }
                let hue_deg = if max == r {
                    60.0 * ((g - b) / (max - min)).rem_euclid(6.0)
                } else if max == g {
                    60.0 * ((b - r) / (max - min) + 2.0)
                } else {
                    60.0 * ((r - g) / (max - min) + 4.0)
                };
                sectors[(hue_deg / 30.0) as usize % 12] += 1;
            }
        }
        sectors
    }

    /// Writes the image as a PNG (to look at when a check fails).
    pub fn save_png(&self, path: &Path) {
        let file = std::fs::File::create(path).expect("the PNG can be created");
        let mut encoder = png::Encoder::new(
            std::io::BufWriter::new(file),
            self.width as u32,
            self.height as u32,
        );
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
        encoder
            .write_header()
            .and_then(|mut w| w.write_image_data(&data))
            .expect("the PNG is written");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 x 1 XWD as Xvfb writes it: LSB-first 32-bit pixels, masks 0xff0000/0xff00/0xff.
    fn two_pixels(left: u32, right: u32) -> Vec<u8> {
        let mut header = [0u32; 25];
        header[0] = 100 + 4; // header and a 4-byte window name
        header[1] = 7;
        header[2] = ZPIXMAP;
        header[3] = 24;
        header[4] = 2;
        header[5] = 1;
        header[11] = 32;
        header[12] = 8;
        header[14] = 0xff_0000;
        header[15] = 0xff00;
        header[16] = 0xff;
        let mut bytes: Vec<u8> = header.iter().flat_map(|f| f.to_be_bytes()).collect();
        bytes.extend(b"win\0");
        bytes.extend(left.to_le_bytes());
        bytes.extend(right.to_le_bytes());
        bytes
    }

    #[test]
    fn pixels_are_read_through_the_masks_in_the_files_byte_order() {
        let shot = Screenshot::from_xwd(&two_pixels(0x00ff_8000, 0x0000_00ff)).unwrap();
        assert_eq!((shot.width, shot.height), (2, 1));
        assert_eq!(shot.pixels, [[255, 128, 0], [0, 0, 255]]);
        assert_eq!(shot.distinct_colours(), 2);
        let hues = shot.vivid_hues((0.0, 1.0), (0.0, 1.0));
        // Orange (30 degrees) and blue (240 degrees).
        assert_eq!(hues[1], 1, "{hues:?}");
        assert_eq!(hues[8], 1, "{hues:?}");
    }

    #[test]
    fn a_cut_file_is_an_error() {
        let bytes = two_pixels(0, 0);
        assert!(Screenshot::from_xwd(&bytes[..bytes.len() - 1]).is_err());
        assert!(Screenshot::from_xwd(&bytes[..50]).is_err());
    }
}
