//! The BPA one depth at a time, for teaching: each level's candidates (every predecessor of
//! a kept cell of the level before, one step further back in time from the Top Event), which
//! are kept and which pruned because their path probability falls below ε, and the coverage
//! growing level by level. The levels are computed here from the chain, apart from the
//! engine's search, and walked with the keys; the kept cells of all levels are exactly the
//! nodes of the BPA's tree (a test holds the two against each other).

use super::{AnalysisKey, App, View};
use ccmt_engine::markov::Chain;

/// The most predecessor edges a teaching walk looks at: a tree for a lecture is small, and a
/// larger one is browsed in the tree view.
pub const TEACH_EDGE_LIMIT: u64 = 2_000_000;

/// One candidate of a level: a cell one step before a kept cell of the level before.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The chain state of the cell.
    pub state: u64,
    /// The kept candidate of the level before it steps into (`None` at depth 1: the event).
    pub parent: Option<u32>,
    /// Step probability `q` towards the parent (into the event at depth 1).
    pub step: f64,
    /// Path probability: the parent's times `q`.
    pub path: f64,
    /// Whether `path ≥ ε` (and > 0), so the search keeps it and goes on from it.
    pub kept: bool,
}

/// One depth of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub depth: usize,
    /// Every candidate, in decreasing path probability (ties by state).
    pub candidates: Vec<Candidate>,
    /// Indices into `candidates` of the kept ones, in the order of the level after's parents.
    pub kept: Vec<u32>,
    /// Σ path probability of the kept candidates.
    pub kept_probability: f64,
    /// Σ path probability over every sequence of this depth (`ε = 0`): first passage.
    pub exact: f64,
}

impl Level {
    pub fn pruned(&self) -> usize {
        self.candidates.len() - self.kept.len()
    }

    /// Σ path probability of the pruned candidates: what ε costs at this depth.
    pub fn pruned_probability(&self) -> f64 {
        self.candidates
            .iter()
            .filter(|c| !c.kept)
            .map(|c| c.path)
            .sum()
    }
}

/// A walk through the levels of one analysis.
#[derive(Debug, Clone)]
pub struct Teaching {
    pub key: AnalysisKey,
    pub truncation: f64,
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

/// Every level of the search from Top Event `event`, to depth `depth`, keeping paths of at
/// least `truncation`; `None` when it would look at more than `TEACH_EDGE_LIMIT` edges.
pub fn levels(
    chain: &Chain<'_>,
    event: usize,
    depth: usize,
    truncation: f64,
) -> Option<Vec<Level>> {
    let keep = |p: f64| p > 0.0 && p >= truncation;
    let exact: Vec<f64> = chain
        .first_passage(event, depth)
        .iter()
        .map(|f| {
            f.iter()
                .enumerate()
                .filter(|&(s, _)| chain.is_live(s))
                .map(|(_, p)| p)
                .sum()
        })
        .collect();
    let mut edges = 0u64;
    let mut out: Vec<Level> = Vec::new();
    for d in 1..=depth {
        let mut candidates = Vec::new();
        match out.last() {
            None => {
                let first = chain.first_passage(event, 1);
                for (s, &p) in first[0].iter().enumerate() {
                    if p > 0.0 && chain.is_live(s) {
                        candidates.push(Candidate {
                            state: s as u64,
                            parent: None,
                            step: p,
                            path: p,
                            kept: keep(p),
                        });
                    }
                }
            }
            Some(before) => {
                for &k in &before.kept {
                    let parent = before.candidates[k as usize];
                    edges += chain.for_each_predecessor(parent.state as usize, |pred, q| {
                        let path = parent.path * q;
                        candidates.push(Candidate {
                            state: pred as u64,
                            parent: Some(k),
                            step: q,
                            path,
                            kept: keep(path),
                        });
                    });
                    if edges > TEACH_EDGE_LIMIT {
                        return None;
                    }
                }
            }
        }
        if candidates.is_empty() {
            break;
        }
        candidates.sort_by(|a, b| b.path.total_cmp(&a.path).then(a.state.cmp(&b.state)));
        let kept: Vec<u32> = (0..candidates.len() as u32)
            .filter(|&i| candidates[i as usize].kept)
            .collect();
        let kept_probability = kept.iter().map(|&i| candidates[i as usize].path).sum();
        let done = kept.is_empty();
        out.push(Level {
            depth: d,
            candidates,
            kept,
            kept_probability,
            exact: exact[d - 1],
        });
        if done {
            break;
        }
    }
    Some(out)
}

impl App {
    /// Opens the teaching view on the analysis on screen, at its first level.
    pub fn open_teaching(&mut self) {
        self.view = View::Teach;
        self.focus = super::Focus::Main;
        let (Some(analysis), Some(map), Some(key)) = (
            self.analysis.clone(),
            self.map.clone(),
            self.analysis_key.clone(),
        ) else {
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
        match Chain::new(&map, &self.model.transitions, &self.model.top_events) {
            Err(e) => teaching.problem = Some(e.to_string()),
            Ok(chain) => match levels(&chain, p.event, p.depth, p.truncation) {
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
