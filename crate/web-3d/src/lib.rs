//! # sasavan-web-3d
//!
//! The viewer's 3D view as its own wasm module (`web/pkg/sasavan_web_3d*`): the page fetches it
//! only when the 3D tab is first opened, so wgpu (about 1 MB gzip) stays out of the cold start
//! and the transfer of everyone who never looks at 3D. [`view3d::View3d`] draws with wgpu
//! (WebGPU, falling back to WebGL2) from a [`geometry::SceneGeometry`] the main module hands
//! over as JSON.
//!
//! Without the `view` feature (how sasavan-web depends on it) only [`geometry`] and
//! [`panic_hook`] are built, so the main module links no wgpu code.

pub mod geometry;
pub mod panic_hook;
#[cfg(all(feature = "view", target_arch = "wasm32"))]
pub mod view3d;

#[cfg(all(feature = "view", target_arch = "wasm32"))]
pub use view3d::View3d;

#[cfg(all(feature = "view", target_arch = "wasm32"))]
mod start {
    use wasm_bindgen::prelude::*;

    /// Runs when the 3D module is instantiated: installs the panic hook in this module too.
    #[wasm_bindgen(start)]
    pub fn start() {
        crate::panic_hook::install();
    }
}

#[cfg(all(feature = "view", target_arch = "wasm32"))]
pub(crate) fn js_error(e: impl std::fmt::Display) -> wasm_bindgen::JsError {
    wasm_bindgen::JsError::new(&e.to_string())
}
