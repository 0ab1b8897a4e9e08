//! The window's clock over a scene's time range: which instant of the animation it shows,
//! playing in real time and looping, paused, stepped a frame at a time or restarted. Plain data
//! (the time is worked out from instants handed in), so it is tested without a window.

use std::time::Instant;

use crate::scene::animation::TimeRange;

#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    range: Option<TimeRange>,
    playing: bool,
    /// The time shown at `since`, in seconds of the scene.
    base: f64,
    since: Instant,
}

impl Playback {
    /// A clock over `range` (`None`: a still scene, always at 0), playing from its start.
    pub fn new(range: Option<TimeRange>, now: Instant) -> Playback {
        Playback {
            range,
            playing: range.is_some(),
            base: range.map_or(0.0, |r| r.start),
            since: now,
        }
    }

    /// Whether the clock moves by itself (the window then redraws continuously).
    pub fn playing(&self) -> bool {
        self.playing && self.range.is_some()
    }

    /// Seconds one pass of the range lasts: its frames, each `1 / fps`.
    fn period(r: &TimeRange) -> f64 {
        (r.last_frame() + 1) as f64 / r.fps
    }

    /// The scene's time at `now`: looping over the range while playing.
    pub fn time(&self, now: Instant) -> f64 {
        let Some(r) = self.range else {
            return self.base;
        };
        let elapsed = if self.playing {
            now.saturating_duration_since(self.since).as_secs_f64()
        } else {
            0.0
        };
        r.start + (self.base - r.start + elapsed).rem_euclid(Self::period(&r))
    }

    /// The frame number the time at `now` falls in.
    pub fn frame(&self, now: Instant) -> u64 {
        self.range.map_or(0, |r| {
            (((self.time(now) - r.start) * r.fps + 1e-6).floor().max(0.0) as u64)
                .min(r.last_frame())
        })
    }

    /// Space: pauses where it is, or plays on from there.
    pub fn toggle(&mut self, now: Instant) {
        self.base = self.time(now);
        self.since = now;
        self.playing = !self.playing;
    }

    /// `,` and `.`: pauses on the frame `by` frames away, wrapping around the range.
    pub fn step(&mut self, by: i64, now: Instant) {
        let Some(r) = self.range else { return };
        let frames = r.last_frame() as i64 + 1;
        let k = (self.frame(now) as i64 + by).rem_euclid(frames);
        self.base = r.time_of(k as u64);
        self.since = now;
        self.playing = false;
    }

    /// `r`: back to the first frame, playing.
    pub fn restart(&mut self, now: Instant) {
        self.base = self.range.map_or(0.0, |r| r.start);
        self.since = now;
        self.playing = self.range.is_some();
    }

    /// A reloaded scene's range: the clock keeps its time and whether it plays (a still scene
    /// that becomes animated starts playing).
    pub fn set_range(&mut self, range: Option<TimeRange>, now: Instant) {
        let t = self.time(now);
        let was_still = self.range.is_none();
        self.range = range;
        self.base = t;
        self.since = now;
        if was_still {
            *self = Playback::new(range, now);
        }
    }

    /// For the title: ` — t 1.25 / 4.00 s, frame 30 (paused)`; nothing for a still scene.
    pub fn label(&self, now: Instant) -> String {
        let Some(r) = self.range else {
            return String::new();
        };
        format!(
            " — t {:.2} / {:.2} s, frame {}{}",
            self.time(now),
            r.end,
            self.frame(now),
            if self.playing { "" } else { " (paused)" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_clock_plays_loops_pauses_steps_and_restarts() {
        let r = TimeRange {
            start: 1.0,
            end: 2.0,
            fps: 4.0,
        };
        let t0 = Instant::now();
        let at = |s: f64| t0 + Duration::from_secs_f64(s);
        let mut p = Playback::new(Some(r), t0);
        assert!(p.playing());
        assert_eq!(p.time(at(0.5)), 1.5);
        assert_eq!(p.frame(at(0.5)), 2);
        // Five frames of ¼ s: a pass lasts 1.25 s, then it loops.
        assert!((p.time(at(1.5)) - 1.25).abs() < 1e-9);
        p.toggle(at(0.5));
        assert!(!p.playing());
        assert_eq!(p.time(at(9.0)), 1.5, "paused, the time holds");
        p.step(1, at(9.0));
        assert_eq!(p.time(at(9.0)), 1.75);
        p.step(-4, at(9.0));
        assert_eq!(p.frame(at(9.0)), 4, "wraps back to the last frame");
        p.toggle(at(10.0));
        assert_eq!(
            p.time(at(10.25)),
            1.0,
            "plays on from the last frame into the first"
        );
        p.restart(at(20.0));
        assert_eq!(p.time(at(20.0)), 1.0);
        // A reload keeps the time.
        p.set_range(Some(TimeRange { end: 3.0, ..r }), at(20.5));
        assert_eq!(p.time(at(20.5)), 1.5);
        assert!(p.label(at(20.5)).contains("frame 2"));
        let still = Playback::new(None, t0);
        assert!(!still.playing() && still.label(t0).is_empty() && still.time(at(3.0)) == 0.0);
    }
}
