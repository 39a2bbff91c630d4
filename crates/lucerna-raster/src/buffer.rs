//! [`Buffer2d`]: a row-major image of any pixel type.

/// A row-major 2D buffer of pixels; `(0, 0)` is the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Buffer2d<P> {
    width: u32,
    height: u32,
    pixels: Vec<P>,
}

impl<P: Copy> Buffer2d<P> {
    /// A `width` × `height` buffer with every pixel set to `fill`.
    ///
    /// # Panics
    /// If `width * height` does not fit in `usize` (the allocation could not
    /// exist anyway).
    pub fn new(width: u32, height: u32, fill: P) -> Buffer2d<P> {
        let len = (width as usize)
            .checked_mul(height as usize)
            .expect("Buffer2d size overflows usize");
        Buffer2d {
            width,
            height,
            pixels: vec![fill; len],
        }
    }

    /// Wraps existing row-major pixels; `None` unless `pixels.len() == width * height`.
    pub fn from_vec(width: u32, height: u32, pixels: Vec<P>) -> Option<Buffer2d<P>> {
        let len = (width as usize).checked_mul(height as usize)?;
        (pixels.len() == len).then_some(Buffer2d {
            width,
            height,
            pixels,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixel at column `x`, row `y`.
    ///
    /// # Panics
    /// If `(x, y)` lies outside the buffer (like slice indexing).
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> P {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}x{}",
            self.width,
            self.height
        );
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets the pixel at column `x`, row `y`.
    ///
    /// # Panics
    /// If `(x, y)` lies outside the buffer (like slice indexing).
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, p: P) {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}x{}",
            self.width,
            self.height
        );
        self.pixels[y as usize * self.width as usize + x as usize] = p;
    }

    /// All pixels, row by row from the top.
    pub fn as_slice(&self) -> &[P] {
        &self.pixels
    }

    /// All pixels, row by row from the top, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [P] {
        &mut self.pixels
    }

    /// The pixels, row by row from the top.
    pub fn into_vec(self) -> Vec<P> {
        self.pixels
    }

    /// Sets every pixel to `p`.
    pub fn fill(&mut self, p: P) {
        self.pixels.fill(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_major_top_left_origin() {
        let mut b = Buffer2d::new(3, 2, 0u8);
        b.set(2, 1, 7);
        assert_eq!(b.as_slice()[5], 7);
        assert_eq!(b.get(2, 1), 7);
        b.fill(1);
        assert!(b.as_slice().iter().all(|&p| p == 1));
        assert!(Buffer2d::from_vec(2, 2, vec![0u8; 3]).is_none());
        assert_eq!(b.into_vec().len(), 6);
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn out_of_bounds_get_panics() {
        let b = Buffer2d::new(3, 2, 0u8);
        let _ = b.get(3, 0);
    }
}
