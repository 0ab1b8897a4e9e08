//! Exposure that holds still in a live view: the log-average a frame is tone-mapped with adapts
//! to the measured one over several frames, as a camera's auto-exposure does, instead of jumping
//! with every frame (pfstmo's "temporal coherent" mode for Reinhard 2002 likewise limits how far
//! the key's anchor moves per frame).

/// How the exposure follows the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptation {
    /// Fraction of the remaining (logarithmic) distance to the measured log-average covered per
    /// frame.
    pub rate: f32,
    /// The largest change of the log-average per frame, as a factor (1.01: 1 %). A change of the
    /// exposure by `f` changes display values by at most about `f − 1`.
    pub max_step: f32,
}

impl Default for Adaptation {
    /// A time constant of about five frames, and no exposure change over 1 % a frame: the mean
    /// display value moves by at most about 1 % a frame through the exposure (half the 2 %
    /// that issue #16 allows), and a change of the scene's key by 2× is caught up in about
    /// 70 frames (a second or two in the window).
    fn default() -> Self {
        Adaptation {
            rate: 0.2,
            max_step: 1.01,
        }
    }
}

/// The adapted log-average of a sequence of frames.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveExposure {
    pub adaptation: Adaptation,
    current: Option<f32>,
}

impl AdaptiveExposure {
    pub fn new(adaptation: Adaptation) -> AdaptiveExposure {
        AdaptiveExposure {
            adaptation,
            current: None,
        }
    }

    /// The log-average to tone-map the next frame with: `None` before the first frame (which is
    /// then tone-mapped with its own).
    pub fn current(&self) -> Option<f32> {
        self.current
    }

    /// Takes a frame's measured log-average into account (non-finite or non-positive
    /// measurements, e.g. an all-black frame, leave the exposure where it is). Returns whether
    /// the exposure has yet to reach it (to within 0.1 %): the view is still settling.
    pub fn observe(&mut self, measured: f32) -> bool {
        if !(measured.is_finite() && measured > 0.0) {
            return false;
        }
        let next = match self.current {
            None => measured,
            Some(now) => {
                let limit = self.adaptation.max_step.max(1.0).ln();
                let step = (self.adaptation.rate.clamp(0.0, 1.0) * (measured / now).ln())
                    .clamp(-limit, limit);
                now * step.exp()
            }
        };
        self.current = Some(next);
        (next / measured - 1.0).abs() > 1e-3
    }

    /// Forget the history: the next frame is exposed on its own (a new scene, a reset camera).
    pub fn reset(&mut self) {
        self.current = None;
    }
}

/// Mean display luminance of a tone-mapped frame (Rec.709 weights of the display values).
pub fn mean_display(display: &crate::hdr::HdrImage) -> f32 {
    let n = display.pixels.len().max(1) as f64;
    (display
        .pixels
        .iter()
        .map(|&c| crate::hdr::luminance(c) as f64)
        .sum::<f64>()
        / n) as f32
}

/// Frame-to-frame changes of the mean display value that the scene did not cause: for each
/// frame, `|Δ_tone-mapped − Δ_fixed|`, where `Δ` is the relative change of the mean from the
/// frame before, `means` the tone mapper's and `fixed` those of the same frames tone-mapped
/// with one fixed exposure (what the scene itself changed). Returns one value per frame after
/// the first.
pub fn unexplained_jumps(means: &[f32], fixed: &[f32]) -> Vec<f32> {
    let relative = |m: &[f32]| -> Vec<f32> {
        m.windows(2)
            .map(|w| (w[1] - w[0]) / w[0].abs().max(1e-6))
            .collect()
    };
    relative(means)
        .into_iter()
        .zip(relative(fixed))
        .map(|(a, b)| (a - b).abs())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jumps_the_scene_explains_are_not_counted() {
        // The scene brightens by 10 % at frame 2; a tone mapper that follows exactly has no
        // unexplained jump, one that re-exposes at once (mean held at 1) has −10 % there.
        let fixed = [1.0, 1.0, 1.1, 1.1];
        assert!(unexplained_jumps(&fixed, &fixed).iter().all(|&j| j == 0.0));
        let held = [1.0, 1.0, 1.0, 1.0];
        let j = unexplained_jumps(&held, &fixed);
        assert!((j[1] - 0.1).abs() < 1e-6 && j[0] == 0.0 && j[2] == 0.0);
    }

    #[test]
    fn the_first_frame_is_exposed_on_its_own_and_steps_are_capped() {
        let mut e = AdaptiveExposure::new(Adaptation::default());
        assert_eq!(e.current(), None);
        assert!(
            !e.observe(0.5),
            "the first frame is exposed on its own: settled"
        );
        assert_eq!(e.current(), Some(0.5));
        // The scene's key doubles: the exposure moves by at most 1 % a frame, monotonically,
        // and gets there.
        let mut last = 0.5f32;
        let mut frames = 0;
        loop {
            let settling = e.observe(1.0);
            let now = e.current().unwrap();
            assert!(now >= last && now / last <= 1.01 + 1e-6, "{last} -> {now}");
            last = now;
            frames += 1;
            assert!(frames < 200);
            if !settling {
                break;
            }
        }
        assert!(
            frames > 60 && (last - 1.0).abs() <= 1e-3,
            "{frames}: {last}"
        );
        // A small change is followed at the rate, under the cap.
        e.observe(1.004);
        let moved = e.current().unwrap() / last;
        assert!((moved.ln() - 0.2 * (1.004f32 / last).ln()).abs() < 1e-5);
    }

    #[test]
    fn black_or_broken_frames_leave_the_exposure_alone_and_reset_forgets() {
        let mut e = AdaptiveExposure::new(Adaptation::default());
        e.observe(0.3);
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            e.observe(bad);
            assert_eq!(e.current(), Some(0.3));
        }
        e.reset();
        assert_eq!(e.current(), None);
        e.observe(2.0);
        assert_eq!(e.current(), Some(2.0));
    }
}
