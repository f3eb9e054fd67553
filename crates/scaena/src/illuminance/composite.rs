//! Step 8 of the fast method, shared by both: compositing,
//! E_RGB = Σ_k v_k E_k c_k per pixel (the note's M4), from the layers.
//!
//! **Invariant:** each pixel sums in layer (scene) order whatever the
//! blocks and threads, so the result does not depend on the thread count.
//! **Tests:** `tests/suite/physics.rs` —
//! `superposition_the_scene_equals_the_sum_of_its_single_source_scenes`,
//! `output_does_not_depend_on_the_thread_count`.

use super::{PARALLEL_PIXELS, SourceLayer};
use crate::scene::Scene;
use rayon::prelude::*;

/// E_RGB = Σ_k v_k E_k c_k, per pixel, in the order of the layers (in
/// parallel over blocks of pixels; each pixel sums in layer order).
///
/// Runs of `RUN` pixels are collected straight into the result (rayon
/// writes an indexed iterator's items into the vector's spare capacity):
/// no pass zeroes it first, as `vec![0.0; n]` on reused memory would, on
/// one thread, before the parallel part starts.
#[must_use]
pub fn composite(scene: &Scene, npix: usize, layers: &[SourceLayer]) -> Vec<f32> {
    const RUN: usize = 64;
    let colours: Vec<[f32; 3]> = layers
        .iter()
        .map(|l| scene.sources[l.source].colour.map(|x| x as f32))
        .collect();
    // Pixels start..start + out.len() (a layer shorter than the surface,
    // which none is, adds nothing past its end).
    let run = |start: usize, out: &mut [[f32; 3]]| {
        for (i, (l, c)) in layers.iter().zip(&colours).enumerate() {
            let end = start + out.len();
            let v = l.visibility.get(start..end).unwrap_or_default();
            let u = l.unoccluded.get(start..end).unwrap_or_default();
            for ((px, &v), &u) in out.iter_mut().zip(v).zip(u) {
                let e = v * u;
                if i == 0 {
                    // 0 + x: the same bits as adding to 0.
                    *px = [0.0 + e * c[0], 0.0 + e * c[1], 0.0 + e * c[2]];
                } else {
                    px[0] += e * c[0];
                    px[1] += e * c[1];
                    px[2] += e * c[2];
                }
            }
        }
    };
    let full = npix / RUN;
    let block = |k: usize| {
        let mut out = [[0.0f32; 3]; RUN];
        run(k * RUN, &mut out);
        out
    };
    let mut runs: Vec<[[f32; 3]; RUN]> = Vec::with_capacity(full + 1);
    if npix >= PARALLEL_PIXELS {
        (0..full)
            .into_par_iter()
            .with_min_len(128)
            .map(block)
            .collect_into_vec(&mut runs);
    } else {
        runs.extend((0..full).map(block));
    }
    let mut rgb = runs.into_flattened();
    let mut rest = vec![[0.0f32; 3]; npix - full * RUN];
    run(full * RUN, &mut rest);
    rgb.extend(rest);
    rgb.into_flattened()
}
