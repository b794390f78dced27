//! The BPA one depth at a time, for teaching: the levels the engine computes
//! (`ccmt_engine::bpa::levels`: each depth's candidates, which are kept and which pruned, and
//! the coverage growing level by level), walked with the keys.

use super::{AnalysisKey, App, View};
use ccmt_engine::analysis::Pipeline;
use ccmt_engine::bpa::Level;

/// The most predecessor edges a teaching walk looks at: a tree for a lecture is small, and a
/// larger one is browsed in the tree view.
pub const TEACH_EDGE_LIMIT: u64 = 2_000_000;

/// A walk through the levels of one analysis.
#[derive(Debug, Clone)]
pub struct Teaching {
    pub key: AnalysisKey,
    pub truncation: ccmt_engine::truncation::Truncation,
    pub depth: usize,
    pub levels: Vec<Level>,
    /// Levels shown so far (1 = the first).
    pub shown: usize,
    /// First candidate row shown.
    pub scroll: usize,
    /// Why the walk could not be made, when it could not.
    pub problem: Option<String>,
}

impl Teaching {
    pub fn current(&self) -> Option<&Level> {
        self.shown.checked_sub(1).and_then(|i| self.levels.get(i))
    }

    /// The chain states of a kept candidate's sequence, from its cell to the one entering
    /// the event (the order of the tree's `path`, reversed).
    pub fn sequence(&self, depth: usize, index: u32) -> Vec<u64> {
        let mut out = Vec::with_capacity(depth);
        let mut at = Some(index);
        for d in (0..depth).rev() {
            let Some(i) = at else { break };
            let c = &self.levels[d].candidates[i as usize];
            out.push(c.state);
            at = c.parent;
        }
        out
    }

    /// Σ kept path probability over the levels shown, and Σ exact over every depth to K.
    pub fn coverage(&self) -> (f64, f64) {
        let kept = self.levels[..self.shown.min(self.levels.len())]
            .iter()
            .map(|l| l.kept_probability)
            .sum();
        (kept, self.levels.iter().map(|l| l.exact).sum())
    }
}

impl App {
    /// Opens the teaching view on the analysis on screen, at its first level.
    pub fn open_teaching(&mut self) {
        self.view = View::Teach;
        self.focus = super::Focus::Main;
        let Some((analysis, map, key)) = self.screen_parts() else {
            self.teach = None;
            self.status =
                "no tree yet: the step-by-step BPA opens once the analysis is done".into();
            return;
        };
        if self.teach.as_ref().is_some_and(|t| t.key == key) {
            return;
        }
        let p = analysis.params;
        let mut teaching = Teaching {
            key,
            truncation: p.truncation,
            depth: p.depth,
            levels: Vec::new(),
            shown: 1,
            scroll: 0,
            problem: None,
        };
        let mission = self.model.analysis.mission_steps;
        match Pipeline::new(&self.model, &map, p, mission) {
            Err(e) => teaching.problem = Some(e.to_string()),
            Ok(pipeline) => match pipeline.levels(TEACH_EDGE_LIMIT) {
                Some(l) => teaching.levels = l,
                None => {
                    teaching.problem = Some(format!(
                        "this search looks at more than {TEACH_EDGE_LIMIT} edges, too many to walk level by level; raise ε or lower K (or browse the tree view)"
                    ))
                }
            },
        }
        self.teach = Some(teaching);
    }

    /// Shows the next level (`forward`) or the one before.
    pub fn teach_step(&mut self, forward: bool) {
        let Some(t) = &mut self.teach else { return };
        let n = t.levels.len();
        t.shown = if forward {
            (t.shown + 1).min(n)
        } else {
            t.shown.saturating_sub(1).max(1)
        };
        t.scroll = 0;
    }

    pub fn teach_scroll(&mut self, delta: isize) {
        let Some(t) = &mut self.teach else { return };
        let rows = t.current().map_or(0, |l| l.candidates.len());
        t.scroll = (t.scroll as isize + delta).clamp(0, rows.saturating_sub(1) as isize) as usize;
    }
}
