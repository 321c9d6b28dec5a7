use glam::Vec3;
use serde::{Deserialize, Serialize};

/// An RGB8 colour as a drone's LED shows it. Black `(0, 0, 0)` means dark.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Rgb(pub [u8; 3]);

impl Rgb {
    /// The dark LED.
    pub const BLACK: Rgb = Rgb([0, 0, 0]);
    /// Pure white.
    pub const WHITE: Rgb = Rgb([255, 255, 255]);

    /// A colour from its three channels.
    pub const fn new(r: u8, g: u8, b: u8) -> Rgb {
        Rgb([r, g, b])
    }

    /// Whether this colour is dark (all channels zero).
    pub fn is_dark(self) -> bool {
        self.0 == [0, 0, 0]
    }
}

impl std::fmt::Display for Rgb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }
}

/// A pixel `p`: the configuration `(x, y, z, c)` of one lit point of a frame.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pixel {
    /// World position in metres.
    pub position: Vec3,
    /// Colour the drone at this position shows.
    pub color: Rgb,
}

impl Pixel {
    /// A pixel at `position` in `color`.
    pub fn new(position: Vec3, color: Rgb) -> Pixel {
        Pixel { position, color }
    }
}
