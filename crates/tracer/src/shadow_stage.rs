//! The shadow stage: each queued [`crate::batch::ShadowBatch`] traced as one occlusion packet (its
//! traced lanes only), in queue order, and what came back clear added to the sample's shadowed
//! parts once a light's last sample is in. Per lane and light, with n samples of which c reached
//! the point (a lane the light does not arrive at counts as reached, as with a point light):
//!
//! - `centre` illumination: shadowed = the centre's terms × c/n (so never above the unshadowed
//!   terms, and a point light's n = 1 gives the terms or zero);
//! - `shape` illumination: shadowed = (Σ of the clear samples' terms)·(1/n), the unshadowed
//!   being (Σ of every sample's terms)·(1/n), added in the same order (so never below);
//! - the visibility layer takes c/n, and the blocked layer the luminance of unshadowed − shadowed.

use crate::film::luminance;
use crate::light_stage::{NO_TERMS, add_terms, masked, mean_of};
use crate::parts::Part;
use crate::stats::RayCounts;
use crate::tile::{Frame, LightLayers, Tile, add};
use lanes::{lane_mask, lanes, v3};
use lighting::{Illumination, Terms};
use wide::f32x16;

impl Tile {
    /// The shadow stage of one sample: traces the queued batches and adds their contributions
    /// (the module's rules), then the sample's lit parts into the sums.
    pub(crate) fn trace_shadows<const ALL: bool>(
        &mut self,
        frame: &Frame,
        layers: &mut LightLayers,
        counts: &mut RayCounts,
    ) {
        let bvh = &frame.scene.bvh;
        let found = self.hits_found();
        let sample = &mut self.sample;
        // The current light's samples so far: how many reached each lane, and the terms of the
        // lit and of the clear ones (shape illumination).
        let mut reached = f32x16::ZERO;
        let (mut lit_sum, mut clear_sum) = (NO_TERMS, NO_TERMS);
        for b in self.shadows.batches() {
            let blocked = if b.traced != 0 {
                bvh.occluded_rows(&b.rays, b.reach, b.traced)
            } else {
                0
            };
            counts.shadow += u64::from(b.traced.count_ones());
            counts.shadow_blocked += u64::from(blocked.count_ones());
            reached += lane_mask(found & !blocked).bitselect(f32x16::ONE, f32x16::ZERO);
            let t = Terms {
                diffuse: b.diffuse,
                specular: b.specular,
            };
            if b.mode == Illumination::Shape {
                add_terms(&mut lit_sum, &masked(b.lit, &t));
                add_terms(&mut clear_sum, &masked(b.lit & !blocked, &t));
            }
            if b.index + 1 < b.samples {
                continue;
            }
            // The light's last sample: its shadowed parts, and its layers.
            // (A point light's one sample needs no division: c/1 = c.)
            let fraction = match b.samples {
                1 => reached,
                n => reached / f32x16::splat(n as f32),
            };
            let (unshadowed, shadowed) = match b.mode {
                Illumination::Centre => {
                    let on = lane_mask(b.lit);
                    let shadowed = Terms {
                        diffuse: v3::only(on, &v3::scale(&t.diffuse, fraction)),
                        specular: v3::only(on, &v3::scale(&t.specular, fraction)),
                    };
                    (masked(b.lit, &t), shadowed)
                }
                Illumination::Shape => {
                    (mean_of(&lit_sum, b.samples), mean_of(&clear_sum, b.samples))
                }
            };
            add(&mut sample[Part::Diffuse.index()], &shadowed.diffuse);
            add(&mut sample[Part::Specular.index()], &shadowed.specular);
            if ALL {
                let f = fraction.to_array();
                for k in lanes(found) {
                    let i = layers.at(k, b.light);
                    layers.vis[i] += f[k];
                    if f[k] < 1.0 {
                        let d = v3::lane(&unshadowed.diffuse, k) - v3::lane(&shadowed.diffuse, k);
                        let s = v3::lane(&unshadowed.specular, k) - v3::lane(&shadowed.specular, k);
                        layers.blocked[i] += luminance(d + s);
                    }
                }
            }
            reached = f32x16::ZERO;
            (lit_sum, clear_sum) = (NO_TERMS, NO_TERMS);
        }
        let lit_parts: &[Part] = if ALL {
            &Part::ALL[Part::Diffuse.index()..]
        } else {
            &[Part::Diffuse, Part::Specular]
        };
        for p in lit_parts {
            let i = p.index();
            add(&mut self.sums[i], &self.sample[i]);
        }
    }
}
