//! The convolution stacks of the encoders as plain numbers (kernel, stride) and the map sizes
//! they give. Kept apart from the network ([`crate::model`]) so that the config's checks and the
//! memory estimate ([`crate::memory`]) can ask "does this depth image fit the CNN?" without
//! depending on the network, which itself depends on the config.

use serde::{Deserialize, Serialize};

/// The depth CNN's geometry: the reference's (k8 s4, k4 s2, k3 s2), or with a stride-1 last
/// convolution that keeps a 4×4 map at 64×64 depth ([`DEPTH_CONVS_SPATIAL`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthCnn {
    #[default]
    Reference,
    Spatial,
}

/// One convolution's geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConvGeometry {
    pub kernel: usize,
    pub stride: usize,
}

/// Depth CNN geometry (k8 s4, k4 s2, k3 s2), as the reference.
pub const DEPTH_CONVS: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 8, stride: 4 },
    ConvGeometry { kernel: 4, stride: 2 },
    ConvGeometry { kernel: 3, stride: 2 },
];
/// Audio CNN for inputs at least 30 in both dims (Replica 65×69).
pub const AUDIO_CONVS_LARGE: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 8, stride: 4 },
    ConvGeometry { kernel: 4, stride: 2 },
    ConvGeometry { kernel: 3, stride: 1 },
];
/// Audio CNN for inputs under 30 in either dim (MP3D 65×26).
pub const AUDIO_CONVS_SMALL: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 5, stride: 2 },
    ConvGeometry { kernel: 3, stride: 2 },
    ConvGeometry { kernel: 3, stride: 1 },
];

/// The reference's rule for choosing the audio CNN (spec §3).
pub fn audio_convs(freq_bins: usize, frames: usize) -> [ConvGeometry; 3] {
    if freq_bins >= 30 && frames >= 30 {
        AUDIO_CONVS_LARGE
    } else {
        AUDIO_CONVS_SMALL
    }
}

/// Output size after a stack of unpadded convolutions, `None` if it vanishes.
pub fn conv_stack_output(h: usize, w: usize, convs: &[ConvGeometry]) -> Option<(usize, usize)> {
    convs.iter().try_fold((h, w), |(h, w), c| {
        (h >= c.kernel && w >= c.kernel).then(|| ((h - c.kernel) / c.stride + 1, (w - c.kernel) / c.stride + 1))
    })
}

/// The depth CNN with a stride-1 last convolution (k8 s4, k4 s2, k3 s1), as the reference's
/// audio CNN ends: at 64×64 it keeps a 4×4 map where [`DEPTH_CONVS`] ends at 2×2, so the
/// encoder still sees where in the view the free space and the walls are.
pub const DEPTH_CONVS_SPATIAL: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 8, stride: 4 },
    ConvGeometry { kernel: 4, stride: 2 },
    ConvGeometry { kernel: 3, stride: 1 },
];

/// The depth CNN geometry a config asks for.
pub fn depth_convs(cnn: DepthCnn) -> [ConvGeometry; 3] {
    match cnn {
        DepthCnn::Reference => DEPTH_CONVS,
        DepthCnn::Spatial => DEPTH_CONVS_SPATIAL,
    }
}

/// The depth CNN's output map (height, width) for an `h`×`w` image; `None` when the image is too small.
pub fn depth_cnn_output(h: usize, w: usize, cnn: DepthCnn) -> Option<(usize, usize)> {
    conv_stack_output(h, w, &depth_convs(cnn))
}

/// AV-WaN's geometric-map CNN for a 200 × 200 map (Replica, apartment): k8 s4, k4 s2, k3 s1 → 21 × 21.
pub const GEOMETRIC_MAP_CONVS_SMALL: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 8, stride: 4 },
    ConvGeometry { kernel: 4, stride: 2 },
    ConvGeometry { kernel: 3, stride: 1 },
];
/// AV-WaN's geometric-map CNN for a 400 × 400 map (MP3D, house): k8 s5, k4 s4, k3 s2 → 9 × 9.
pub const GEOMETRIC_MAP_CONVS_LARGE: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 8, stride: 5 },
    ConvGeometry { kernel: 4, stride: 4 },
    ConvGeometry { kernel: 3, stride: 2 },
];
/// AV-WaN's acoustic-map CNN (20 × 20 → 4 × 4): k5 s2, k3 s1, k3 s1.
pub const ACOUSTIC_MAP_CONVS: [ConvGeometry; 3] = [
    ConvGeometry { kernel: 5, stride: 2 },
    ConvGeometry { kernel: 3, stride: 1 },
    ConvGeometry { kernel: 3, stride: 1 },
];

/// The reference's rule for the geometric-map CNN (upstream `map_cnn.py` chooses by map size):
/// the large-map geometry from 400 cells on, the small-map one below.
pub fn geometric_map_convs(side: usize) -> [ConvGeometry; 3] {
    if side >= 400 {
        GEOMETRIC_MAP_CONVS_LARGE
    } else {
        GEOMETRIC_MAP_CONVS_SMALL
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conv_geometry_matches_the_spec() {
        assert_eq!(depth_cnn_output(128, 128, DepthCnn::Reference), Some((6, 6)));
        assert_eq!(conv_stack_output(65, 69, &audio_convs(65, 69)), Some((4, 5)));
        assert_eq!(conv_stack_output(65, 26, &audio_convs(65, 26)), Some((13, 3)));
        assert_eq!(depth_cnn_output(64, 64, DepthCnn::Reference), Some((2, 2)));
        assert_eq!(depth_cnn_output(64, 64, DepthCnn::Spatial), Some((4, 4)));
        assert_eq!(depth_cnn_output(20, 20, DepthCnn::Reference), None);
        // AV-WaN (spec §4.1).
        assert_eq!(conv_stack_output(200, 200, &geometric_map_convs(200)), Some((21, 21)));
        assert_eq!(conv_stack_output(400, 400, &geometric_map_convs(400)), Some((9, 9)));
        // The pooled maps (`model.geometric_map_pool = 2`): apartment 100 → 24 → 11 → 9, house
        // 200 → 21 (the small-map stack, chosen by the pooled side); 36 is the smallest side
        // the small-map stack runs on.
        assert_eq!(conv_stack_output(100, 100, &geometric_map_convs(100)), Some((9, 9)));
        assert_eq!(conv_stack_output(200, 200, &geometric_map_convs(200)), Some((21, 21)));
        assert_eq!(conv_stack_output(36, 36, &geometric_map_convs(36)), Some((1, 1)));
        assert_eq!(conv_stack_output(35, 35, &geometric_map_convs(35)), None);
        assert_eq!(conv_stack_output(20, 20, &ACOUSTIC_MAP_CONVS), Some((4, 4)));
    }
}
