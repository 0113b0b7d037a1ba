//! PNG reading and writing for RGB images and 16-bit depth images (pure Rust `png`).

use std::io::Cursor;

use thiserror::Error;

/// Errors reading or writing images.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ImageError {
    /// The PNG could not be decoded or is not of the expected kind.
    #[error("image: {0}")]
    Format(String),
    /// File system error.
    #[error("image file: {0}")]
    Io(String),
}

/// A decoded image: width, height, channels and samples (8-bit widened, or 16-bit).
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Channels per pixel (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA).
    pub channels: usize,
    /// Bits per sample (8 or 16).
    pub bit_depth: u8,
    /// Samples row-major, each widened to u16.
    pub samples: Vec<u16>,
}

fn fmt(e: impl std::fmt::Display) -> ImageError {
    ImageError::Format(e.to_string())
}

/// Encodes 8-bit RGB pixels as PNG.
pub fn encode_rgb(width: usize, height: usize, rgb: &[[u8; 3]]) -> Result<Vec<u8>, ImageError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(fmt)?;
        let data: Vec<u8> = rgb.iter().flat_map(|p| p.iter().copied()).collect();
        w.write_image_data(&data).map_err(fmt)?;
    }
    Ok(out)
}

/// Encodes a depth image (metres, 0 = none) as 16-bit PNG in `1 / scale` units (the
/// contract: millimetres, `scale` = 1000).
pub fn encode_depth(
    width: usize,
    height: usize,
    depth: &[f32],
    scale: f64,
) -> Result<Vec<u8>, ImageError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().map_err(fmt)?;
        let data: Vec<u8> = depth
            .iter()
            .flat_map(|d| ((*d as f64 * scale).round().clamp(0.0, 65535.0) as u16).to_be_bytes())
            .collect();
        w.write_image_data(&data).map_err(fmt)?;
    }
    Ok(out)
}

/// Decodes any 8- or 16-bit PNG.
///
/// # Examples
/// ```
/// use pickplace::world::image_io::{decode, encode_rgb};
/// let png = encode_rgb(2, 1, &[[255, 0, 0], [0, 0, 255]]).unwrap();
/// let img = decode(&png).unwrap();
/// assert_eq!((img.width, img.channels, img.samples[0], img.samples[5]), (2, 3, 255, 255));
/// assert!(decode(b"not a png").is_err());
/// ```
pub fn decode(bytes: &[u8]) -> Result<DecodedImage, ImageError> {
    let mut dec = png::Decoder::new(Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().map_err(fmt)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| ImageError::Format("image too large".into()))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(fmt)?;
    let channels = info.color_type.samples();
    let bit_depth = match info.bit_depth {
        png::BitDepth::Sixteen => 16,
        _ => 8,
    };
    let data = &buf[..info.buffer_size()];
    let samples = if bit_depth == 16 {
        data.chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect()
    } else {
        data.iter().map(|&b| b as u16).collect()
    };
    Ok(DecodedImage {
        width: info.width as usize,
        height: info.height as usize,
        channels,
        bit_depth,
        samples,
    })
}

/// Reads a real RGB-D frame as the contract gives it: an RGB PNG, a 16-bit depth PNG
/// (0 = no reading) and the camera JSON (`width`, `height`, `fx`, `fy`, `cx`, `cy`,
/// `depth_scale`, `pose` of the optical frame in `base_footprint`). The labels are all 0:
/// nothing but the pixels is known.
pub fn load_frame(
    rgb: &[u8],
    depth: &[u8],
    camera_json: &str,
) -> Result<super::camera::Frame, ImageError> {
    let cam: serde_json::Value = serde_json::from_str(camera_json)
        .map_err(|e| ImageError::Format(format!("camera JSON: {e}")))?;
    let num = |k: &str| {
        cam[k]
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| ImageError::Format(format!("camera JSON lacks a number `{k}`")))
    };
    let intr = super::camera::Intrinsics {
        width: num("width")? as usize,
        height: num("height")? as usize,
        fx: num("fx")?,
        fy: num("fy")?,
        cx: num("cx")?,
        cy: num("cy")?,
    };
    if intr.width == 0 || intr.height == 0 || intr.fx <= 0.0 || intr.fy <= 0.0 {
        return Err(ImageError::Format(
            "camera size and focal lengths must be positive".into(),
        ));
    }
    let scale = cam["depth_scale"].as_f64().unwrap_or(0.001);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(ImageError::Format("depth_scale must be positive".into()));
    }
    let arr = |v: &serde_json::Value, n: usize| -> Result<Vec<f64>, ImageError> {
        v.as_array()
            .filter(|a| a.len() == n && a.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)))
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .ok_or_else(|| ImageError::Format("camera pose needs xyz[3] and quat_xyzw[4]".into()))
    };
    let xyz = arr(&cam["pose"]["xyz"], 3)?;
    let q = arr(&cam["pose"]["quat_xyzw"], 4)?;
    let pose = crate::kinematics::ik::pose_from_xyz_quat(
        [xyz[0], xyz[1], xyz[2]],
        [q[0], q[1], q[2], q[3]],
    )
    .map_err(|e| ImageError::Format(format!("camera pose: {e}")))?;
    let im = decode(rgb)?;
    let dm = decode(depth)?;
    if (im.width, im.height) != (intr.width, intr.height)
        || (dm.width, dm.height) != (intr.width, intr.height)
    {
        return Err(ImageError::Format(
            "image sizes do not match the camera's width and height".into(),
        ));
    }
    if dm.channels != 1 {
        return Err(ImageError::Format(
            "depth PNG must be single-channel (16-bit)".into(),
        ));
    }
    let n = intr.width * intr.height;
    let rgb: Vec<[u8; 3]> = (0..n)
        .map(|i| {
            let c = &im.samples[i * im.channels..];
            let s = |k: usize| {
                let v = c[k.min(im.channels - 1)];
                if im.bit_depth == 16 {
                    (v >> 8) as u8
                } else {
                    v as u8
                }
            };
            if im.channels >= 3 {
                [s(0), s(1), s(2)]
            } else {
                [s(0), s(0), s(0)]
            }
        })
        .collect();
    let depth: Vec<f32> = dm
        .samples
        .iter()
        .map(|&d| (d as f64 * scale) as f32)
        .collect();
    Ok(super::camera::Frame {
        intrinsics: intr,
        pose,
        rgb,
        depth,
        labels: vec![0; n],
    })
}
