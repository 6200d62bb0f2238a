//! A schedule of course commands: ψ_c of MODEL.md §7 as a piecewise-constant function of
//! time, the manoeuvres of a run (a turn, then another) where MODEL.md's runs hold one
//! command. no_std, no heap, `Copy`: [`CourseSteps`] holds at most [`MAX_COURSE_STEPS`]
//! steps (t_s, course) in two fixed arrays, and [`CourseSchedule`] walks them tick by
//! tick, so that an autopilot can follow a planned manoeuvre as the simulator does.
//!
//! The command at tick time t is the course of the last step with t_s ≤ t (the base
//! course before the first). A step time within 1e-9 of a tick (relative, as the
//! simulator rounds a duration to ticks) takes effect at that tick, so that t_s = 10 s
//! at T_s = 0.01 s is tick 1000 whatever the rounding of k · T_s.
use crate::error::{check, Error, Result};

/// Most steps one [`CourseSteps`] holds (a manoeuvre suite's turns, with room to spare).
pub const MAX_COURSE_STEPS: usize = 16;

/// The names of the steps' fields, `course_steps[i].t_s` and `course_steps[i].course`:
/// static, so that the heap-free [`Error`] can name the step.
macro_rules! step_names {
    ($field:literal: $($i:literal)*) => {
        [$(concat!("course_steps[", $i, "].", $field)),*]
    };
}
const T_NAMES: [&str; MAX_COURSE_STEPS] = step_names!("t_s": 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15);
const COURSE_NAMES: [&str; MAX_COURSE_STEPS] =
    step_names!("course": 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15);

/// Steps of the course command: after `t_s` seconds the command becomes `course` (rad,
/// not wrapped), in increasing t_s; empty by default ([`CourseSteps::NONE`]), which
/// leaves a run's one command as it was, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourseSteps {
    len: usize,
    /// t_s of each step, s (0 past `len`).
    t: [f64; MAX_COURSE_STEPS],
    /// The course each step commands, rad (0 past `len`).
    course: [f64; MAX_COURSE_STEPS],
}

impl Default for CourseSteps {
    fn default() -> Self {
        Self::NONE
    }
}

impl CourseSteps {
    /// No step: the run's course throughout.
    pub const NONE: Self = Self {
        len: 0,
        t: [0.0; MAX_COURSE_STEPS],
        course: [0.0; MAX_COURSE_STEPS],
    };

    /// The steps `(t_s, course)` (s, rad), checked: at most [`MAX_COURSE_STEPS`], each
    /// t_s finite and > 0 (a step at 0 would be the run's own course, said twice) and
    /// greater than the one before, each course finite. Whether the steps come before
    /// the end of a run is checked with the run ([`before`](Self::before)). The error
    /// names the step's field (`course_steps[2].t_s`) and its value.
    pub fn new(steps: &[(f64, f64)]) -> Result<Self> {
        let n = steps.len();
        if n > MAX_COURSE_STEPS {
            return Err(Error::invalid(
                "course_steps",
                n as f64,
                "at most 16 steps (MAX_COURSE_STEPS)",
            ));
        }
        let mut s = Self::NONE;
        for (i, &(t, course)) in steps.iter().enumerate() {
            match i {
                0 => check(T_NAMES[i], t, t > 0.0, "finite and > 0 (s)")?,
                _ => check(
                    T_NAMES[i],
                    t,
                    t > s.t[i - 1],
                    "finite and > the previous step's t_s (s)",
                )?,
            }
            check(COURSE_NAMES[i], course, true, "finite (rad)")?;
            s.t[i] = t;
            s.course[i] = course;
        }
        s.len = n;
        Ok(s)
    }

    /// How many steps.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No step at all.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The steps `(t_s, course)` (s, rad), in time order.
    pub fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.t[..self.len]
            .iter()
            .copied()
            .zip(self.course[..self.len].iter().copied())
    }

    /// Checks that every step comes before the end of a run of `duration` s (a step at or
    /// after it would command nothing); the error names the first that does not.
    pub fn before(&self, duration: f64) -> Result<()> {
        for (i, &t) in self.t[..self.len].iter().enumerate() {
            check(
                T_NAMES[i],
                t,
                t < duration,
                "before the end of the run: < duration (s)",
            )?;
        }
        Ok(())
    }
}

/// The command of a run tick by tick: `course` until the first step, then each step's
/// course in turn. Asked at non-decreasing tick times; the test per tick is one
/// comparison with the next step's time (+∞ once there is none, or without steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourseSchedule {
    steps: CourseSteps,
    /// The next step to take effect.
    next: usize,
    /// The first tick time at which it does (+∞ when none is left).
    next_t: f64,
    /// T_s, s: the tolerance of a step time is relative to it.
    slow_dt: f64,
}

impl CourseSchedule {
    /// The schedule of `steps` at ticks of `slow_dt` s (> 0).
    pub fn new(steps: &CourseSteps, slow_dt: f64) -> Self {
        let mut s = Self {
            steps: *steps,
            next: 0,
            next_t: f64::INFINITY,
            slow_dt,
        };
        s.next_t = s.start(0);
        s
    }

    /// The first tick time at which step `i` is in force (+∞ past the last step): within
    /// 1e-9 of a tick (relative) counts as that tick.
    fn start(&self, i: usize) -> f64 {
        if i < self.steps.len {
            let t = self.steps.t[i];
            t - 1e-9 * t.max(self.slow_dt)
        } else {
            f64::INFINITY
        }
    }

    /// The new command when a step takes effect at tick time `t` (the last of those whose
    /// time has come, when several have), None while the command stays.
    #[inline(always)]
    pub fn switch(&mut self, t: f64) -> Option<f64> {
        if t >= self.next_t {
            Some(self.advance(t))
        } else {
            None
        }
    }

    /// Past every step in force at `t`; the course of the last.
    #[cold]
    fn advance(&mut self, t: f64) -> f64 {
        while t >= self.next_t {
            self.next += 1;
            self.next_t = self.start(self.next);
        }
        self.steps.course[self.next - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_checked_naming_the_step_and_its_value() {
        let e = |steps: &[(f64, f64)]| CourseSteps::new(steps).unwrap_err().to_string();
        assert_eq!(
            e(&[(5.0, 0.1), (5.0, 0.2)]),
            "invalid course_steps[1].t_s = 5: must be finite and > the previous step's t_s (s)"
        );
        assert_eq!(
            e(&[(0.0, 0.1)]),
            "invalid course_steps[0].t_s = 0: must be finite and > 0 (s)"
        );
        assert!(e(&[(1.0, 0.1), (f64::NAN, 0.2)]).starts_with("invalid course_steps[1].t_s = NaN"));
        assert!(e(&[(1.0, f64::INFINITY)]).starts_with("invalid course_steps[0].course = inf"));
        let many = [(1.0, 0.0); 17];
        assert_eq!(
            e(&many),
            "invalid course_steps = 17: must be at most 16 steps (MAX_COURSE_STEPS)"
        );
        let full: [(f64, f64); 16] = core::array::from_fn(|i| (i as f64 + 1.0, 0.1 * i as f64));
        let s = CourseSteps::new(&full).unwrap();
        assert_eq!(s.len(), 16);
        assert!(s.iter().eq(full.iter().copied()));
        assert_eq!(
            s.before(16.0).unwrap_err().to_string(),
            "invalid course_steps[15].t_s = 16: must be before the end of the run: < duration (s)"
        );
        assert!(s.before(16.5).is_ok() && CourseSteps::NONE.before(1e-9).is_ok());
        assert!(CourseSteps::new(&[]).unwrap().is_empty());
    }

    #[test]
    fn the_command_switches_at_the_tick_of_each_step() {
        let steps = CourseSteps::new(&[(0.3, 1.0), (0.7, 2.0), (0.71, 3.0), (0.72, 4.0)]).unwrap();
        let mut s = CourseSchedule::new(&steps, 0.1);
        let switched: [Option<f64>; 10] = core::array::from_fn(|k| s.switch(k as f64 * 0.1));
        // 0.3 and 0.7 are ticks 3 and 7 (3 · 0.1 rounds above 0.3, 7 · 0.1 above 0.7);
        // 0.71 and 0.72 come between ticks 7 and 8: at tick 8 the last of them holds
        let want = [
            None,
            None,
            None,
            Some(1.0),
            None,
            None,
            None,
            Some(2.0),
            Some(4.0),
            None,
        ];
        assert_eq!(switched, want);
        // a step time a rounding below or above a tick is that tick
        for t_s in [1.0 - 1e-12, 1.0, 1.0 + 1e-12] {
            let steps = CourseSteps::new(&[(t_s, 5.0)]).unwrap();
            let mut s = CourseSchedule::new(&steps, 0.01);
            let k = (0..200).find(|&k| s.switch(k as f64 * 0.01).is_some());
            assert_eq!(k, Some(100), "t_s = {t_s}");
        }
        // no step: never
        let mut none = CourseSchedule::new(&CourseSteps::NONE, 0.01);
        assert!((0..1000).all(|k| none.switch(k as f64 * 0.01).is_none()));
    }
}
