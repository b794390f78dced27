//! Browsing the BPA tree: which nodes are expanded, the rows that are visible (built only for
//! expanded nodes, so a tree of 10^5 nodes costs nothing until it is opened), the selection,
//! sibling and parent moves, sorting, and search by cell vector or state name.

use std::collections::HashSet;

use ccmt_engine::bpa::{ROOT, Tree};
use ccmt_engine::map::Map;

/// How siblings are ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SortOrder {
    /// Highest weight from the initial state first (the default: what a risk analyst ranks by).
    Weight,
    /// Highest path probability first (the tree's own order).
    Probability,
    /// By cell: configuration, then region id.
    Cell,
}

/// A visible row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row {
    /// The node, or `ROOT` for the Top Event.
    pub node: u32,
    /// 0 for the Top Event.
    pub level: u16,
    /// Bit `i` set: the ancestor at level `i + 1` is the last of its siblings (no guide line).
    pub last_mask: u64,
    pub last: bool,
}

#[derive(Debug, Clone, Default)]
pub struct Search {
    pub query: String,
    /// Matching nodes, in tree order.
    pub matches: Vec<u32>,
    pub current: usize,
}

#[derive(Debug, Clone)]
pub struct TreeView {
    expanded: HashSet<u32>,
    rows: Vec<Row>,
    pub selected: usize,
    pub offset: usize,
    pub sort: SortOrder,
    pub search: Option<Search>,
    /// Each node's weight, by node index, for ranking by weight (empty: the tree's order).
    weights: Vec<f64>,
}

impl Default for TreeView {
    fn default() -> Self {
        Self {
            expanded: HashSet::new(),
            rows: Vec::new(),
            selected: 0,
            offset: 0,
            sort: SortOrder::Weight,
            search: None,
            weights: Vec::new(),
        }
    }
}

impl TreeView {
    /// A fresh view of a new tree: the Top Event expanded, its children closed.
    pub fn reset(&mut self, tree: &Tree, map: &Map) {
        self.expanded.clear();
        self.selected = 0;
        self.offset = 0;
        self.search = None;
        self.rebuild(tree, map);
        if self.rows.len() > 1 {
            self.selected = 1;
        }
    }

    /// The weights that ranking by weight reads, one per node of the next tree shown.
    pub fn set_weights(&mut self, weights: Vec<f64>) {
        self.weights = weights;
    }

    /// The next order of siblings: weight, path probability, cell, and round again.
    pub fn next_sort(&self) -> SortOrder {
        match self.sort {
            SortOrder::Weight => SortOrder::Probability,
            SortOrder::Probability => SortOrder::Cell,
            SortOrder::Cell => SortOrder::Weight,
        }
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    pub fn selected_node(&self) -> Option<u32> {
        self.rows.get(self.selected).map(|r| r.node)
    }

    pub fn is_expanded(&self, node: u32) -> bool {
        node == ROOT || self.expanded.contains(&node)
    }

    fn children(&self, tree: &Tree, map: &Map, node: u32) -> Vec<u32> {
        let mut kids: Vec<u32> = ccmt_engine::report::children(tree, node)
            .map(|i| i as u32)
            .collect();
        match self.sort {
            SortOrder::Cell => kids.sort_by_key(|&i| {
                let cell = map.state_cell(tree.nodes[i as usize].state as usize);
                (cell.config, cell.region)
            }),
            // A stable sort: equal weights keep the tree's order (by path probability).
            SortOrder::Weight if self.weights.len() == tree.nodes.len() => {
                let w = &self.weights;
                kids.sort_by(|&a, &b| w[b as usize].total_cmp(&w[a as usize]));
            }
            SortOrder::Weight | SortOrder::Probability => {}
        }
        kids
    }

    /// Rebuilds the visible rows, keeping the selection on the same node when it is visible.
    pub fn rebuild(&mut self, tree: &Tree, map: &Map) {
        let keep = self.selected_node();
        self.rows.clear();
        self.rows.push(Row {
            node: ROOT,
            level: 0,
            last_mask: 0,
            last: true,
        });
        // Depth first over expanded nodes only.
        let mut stack: Vec<(u32, u16, u64)> = Vec::new();
        let push = |stack: &mut Vec<(u32, u16, u64)>, kids: Vec<u32>, level: u16, mask: u64| {
            let n = kids.len();
            for (k, &c) in kids.iter().enumerate().rev() {
                let last = k + 1 == n;
                let bit = if last && level <= 64 {
                    1u64 << (level - 1)
                } else {
                    0
                };
                stack.push((c, level, mask | bit));
            }
        };
        push(&mut stack, self.children(tree, map, ROOT), 1, 0);
        while let Some((node, level, mask)) = stack.pop() {
            let last = level <= 64 && mask & (1 << (level - 1)) != 0;
            self.rows.push(Row {
                node,
                level,
                last_mask: mask,
                last,
            });
            if self.expanded.contains(&node) {
                push(&mut stack, self.children(tree, map, node), level + 1, mask);
            }
        }
        self.selected = keep
            .and_then(|n| self.rows.iter().position(|r| r.node == n))
            .unwrap_or(self.selected.min(self.rows.len() - 1));
    }

    pub fn move_by(&mut self, delta: isize) {
        let last = self.rows.len().saturating_sub(1) as isize;
        self.selected = (self.selected as isize + delta).clamp(0, last) as usize;
    }

    pub fn top(&mut self) {
        self.selected = 0;
    }

    pub fn bottom(&mut self) {
        self.selected = self.rows.len().saturating_sub(1);
    }

    fn has_children(tree: &Tree, node: u32) -> bool {
        !ccmt_engine::report::children(tree, node).is_empty()
    }

    /// Expands the selected node, or moves into its first child when it is open.
    pub fn expand(&mut self, tree: &Tree, map: &Map) {
        let Some(node) = self.selected_node() else {
            return;
        };
        if !Self::has_children(tree, node) {
            return;
        }
        if self.is_expanded(node) {
            self.move_by(1);
        } else {
            self.expanded.insert(node);
            self.rebuild(tree, map);
        }
    }

    /// Collapses the selected node, or moves to its parent when it is closed.
    pub fn collapse(&mut self, tree: &Tree, map: &Map) {
        let Some(node) = self.selected_node() else {
            return;
        };
        if node != ROOT && self.expanded.contains(&node) {
            self.expanded.remove(&node);
            self.rebuild(tree, map);
        } else {
            self.parent(tree);
        }
    }

    pub fn toggle(&mut self, tree: &Tree, map: &Map) {
        let Some(node) = self.selected_node() else {
            return;
        };
        if node == ROOT {
            return;
        }
        if !self.expanded.remove(&node) && Self::has_children(tree, node) {
            self.expanded.insert(node);
        }
        self.rebuild(tree, map);
    }

    pub fn parent(&mut self, tree: &Tree) {
        let Some(node) = self.selected_node() else {
            return;
        };
        if node == ROOT {
            return;
        }
        let parent = tree.nodes[node as usize].parent;
        if let Some(i) = self.rows.iter().position(|r| r.node == parent) {
            self.selected = i;
        }
    }

    /// Moves to the next (`forward`) or previous sibling.
    pub fn sibling(&mut self, tree: &Tree, map: &Map, forward: bool) {
        let Some(node) = self.selected_node() else {
            return;
        };
        if node == ROOT {
            return;
        }
        let siblings = self.children(tree, map, tree.nodes[node as usize].parent);
        let Some(at) = siblings.iter().position(|&s| s == node) else {
            return;
        };
        let next = if forward {
            siblings.get(at + 1)
        } else {
            at.checked_sub(1).and_then(|i| siblings.get(i))
        };
        if let Some(&n) = next
            && let Some(i) = self.rows.iter().position(|r| r.node == n)
        {
            self.selected = i;
        }
    }

    /// Expands every node with children, or, when that is already so, closes them all.
    /// Returns false (and does nothing) for trees larger than `limit` nodes.
    pub fn toggle_all(&mut self, tree: &Tree, map: &Map, limit: usize) -> bool {
        if tree.nodes.len() > limit {
            return false;
        }
        let with_children: Vec<u32> = (0..tree.nodes.len() as u32)
            .filter(|&i| tree.nodes[i as usize].child_count > 0)
            .collect();
        if with_children.iter().all(|i| self.expanded.contains(i)) {
            self.expanded.clear();
        } else {
            self.expanded.extend(with_children);
        }
        self.rebuild(tree, map);
        true
    }

    pub fn set_sort(&mut self, sort: SortOrder, tree: &Tree, map: &Map) {
        self.sort = sort;
        self.rebuild(tree, map);
    }

    /// Shows and selects `node`, expanding its ancestors.
    pub fn reveal(&mut self, tree: &Tree, map: &Map, node: u32) {
        let mut at = tree.nodes[node as usize].parent;
        while at != ROOT {
            self.expanded.insert(at);
            at = tree.nodes[at as usize].parent;
        }
        self.rebuild(tree, map);
        if let Some(i) = self.rows.iter().position(|r| r.node == node) {
            self.selected = i;
        }
    }

    /// Finds the nodes whose cell vector or state names contain `query` (case-insensitive),
    /// and shows the first.
    pub fn search(&mut self, tree: &Tree, map: &Map, query: &str) -> usize {
        let q = query.trim().to_lowercase();
        let space = map.space();
        let matches: Vec<u32> = if q.is_empty() {
            Vec::new()
        } else {
            (0..tree.nodes.len() as u32)
                .filter(|&i| {
                    let cell = map.state_cell(tree.nodes[i as usize].state as usize);
                    let vector = space.vector(cell).to_string();
                    if vector.to_lowercase().contains(&q) {
                        return true;
                    }
                    let d = space.describe(cell);
                    space
                        .components
                        .iter()
                        .zip(&d.components)
                        .any(|(c, &s)| c.values[s as usize].to_lowercase().contains(&q))
                        || space
                            .modes
                            .iter()
                            .zip(&d.modes)
                            .any(|(m, &v)| m.values[v as usize].to_lowercase().contains(&q))
                })
                .collect()
        };
        let n = matches.len();
        if let Some(&first) = matches.first() {
            self.reveal(tree, map, first);
        }
        self.search = Some(Search {
            query: query.to_string(),
            matches,
            current: 0,
        });
        n
    }

    pub fn next_match(&mut self, tree: &Tree, map: &Map, forward: bool) {
        let Some(search) = &mut self.search else {
            return;
        };
        if search.matches.is_empty() {
            return;
        }
        let n = search.matches.len();
        search.current = if forward {
            (search.current + 1) % n
        } else {
            (search.current + n - 1) % n
        };
        let node = search.matches[search.current];
        self.reveal(tree, map, node);
    }

    /// Keeps the selection inside a window of `height` rows.
    pub fn scroll_into_view(&mut self, height: usize) {
        if height == 0 {
            return;
        }
        if self.selected < self.offset {
            self.offset = self.selected;
        } else if self.selected >= self.offset + height {
            self.offset = self.selected + 1 - height;
        }
        let max_offset = self.rows.len().saturating_sub(height);
        self.offset = self.offset.min(max_offset);
    }
}
