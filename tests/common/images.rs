//! Depth images for the tests, written with the format crates (not lacuna's
//! writers): 16-bit PNG, TIFF of any grey colour type, `.npy` by hand.

/// A 16-bit grayscale PNG written with the `png` crate.
pub fn png16(width: u32, height: u32, samples: &[u16]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let mut w = enc.write_header().expect("a PNG header");
    let bytes: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
    w.write_image_data(&bytes).expect("PNG data");
    w.finish().expect("a PNG");
    out
}

/// A TIFF of colour type `C` written with the `tiff` crate.
pub fn tiff<C: tiff::encoder::colortype::ColorType>(
    width: u32,
    height: u32,
    data: &[C::Inner],
) -> Vec<u8>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut out = std::io::Cursor::new(Vec::new());
    tiff::encoder::TiffEncoder::new(&mut out)
        .expect("a TIFF encoder")
        .write_image::<C>(width, height, data)
        .expect("a TIFF");
    out.into_inner()
}

/// An `.npy` file written by hand (version 1.0 header, padded to 64 bytes).
pub fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
        if fortran { "True" } else { "False" }
    );
    let mut header = dict.into_bytes();
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(b' ');
    }
    header.push(b'\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(&header);
    b.extend_from_slice(data);
    b
}
