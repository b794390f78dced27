//! The detail pane: the selected node decoded (ranges with units, component states by name,
//! the controller mode at the cell's centre), its step probability split into `q = h × g`
//! with the sample counts behind `g` and the component changes behind `h`, the path
//! probability, and the whole sequence in words. For the Top Event: its cells and the coverage.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Focus};
use ccmt_engine::bpa::ROOT;
use ccmt_engine::map::Map;
use ccmt_engine::model::Model;
use ccmt_engine::report::{fmt_probability, fmt_range, step_view};
use ccmt_engine::space::{Cell, RegionKind};

const NOTE: &str = "g: the share of the cell's sample points that one step of the simulator carries into the next cell. h: the probability of the component change over the step. Their product q is the step probability; the path probability multiplies the steps up to the Top Event.";

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let block = theme.block(" Detail ", focused(app, Focus::Detail));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let lines = match (&app.results, app.tree.selected_node()) {
        (Some(r), Some(node)) if node != ROOT => {
            node_lines(app, &r.model, &r.analysis.tree, &r.map, node, theme)
        }
        (Some(r), _) => event_lines(&r.model, &r.analysis.tree, theme),
        _ => vec![Line::styled("select a node of the tree", theme.dim())],
    };
    frame.render_widget(
        Paragraph::new(wrap_lines(lines, inner.width as usize)).scroll((app.detail_scroll, 0)),
        inner,
    );
}

fn node_lines<'a>(
    app: &App,
    model: &Model,
    tree: &ccmt_engine::bpa::Tree,
    map: &Map,
    node: u32,
    theme: Theme,
) -> Vec<Line<'a>> {
    let space = map.space();
    let n = &tree.nodes[node as usize];
    let cell = map.state_cell(n.state as usize);
    let view = step_view(space, cell, n.step_probability);
    let event = &model.top_events[tree.params.event].name;
    let mut out = vec![Line::from(vec![
        Span::styled(format!("Cell {}", view.vector_text), theme.title()),
        Span::raw(format!(
            "  · {} step{} to {event}",
            tree.depth(node),
            if tree.depth(node) == 1 { "" } else { "s" }
        )),
    ])];
    for r in &view.ranges {
        out.push(Line::raw(format!("  {:<12} {}", r.label, fmt_range(r))));
    }
    for (m, (_, value)) in space.modes.iter().zip(&view.modes) {
        out.push(Line::raw(format!("  {:<12} {value}", m.label)));
    }
    for (c, (_, state)) in space.components.iter().zip(&view.components) {
        out.push(Line::raw(format!("  {:<12} {state}", c.label)));
    }
    let d = space.describe(cell);
    if d.kind == RegionKind::Regular {
        let centre = space.centre(&d.partitions);
        for (what, value) in model.system.annotate(&centre, &d.modes, &d.components) {
            out.push(Line::raw(format!("  {what} at the centre: {value}")));
        }
    }
    out.push(Line::raw(""));
    // The step, split into h and g.
    let samples = map.samples_per_cell();
    if n.parent == ROOT {
        let (arrivals, h_total) = into_event(model, map, cell, tree.params.event);
        out.push(Line::styled(
            format!(
                "Step into {event}: q = {}",
                fmt_probability(n.step_probability)
            ),
            theme.title(),
        ));
        out.push(Line::raw(format!(
            "  g: {arrivals} of {samples} sample points land in {event} regions"
        )));
        out.push(Line::raw(format!(
            "  h: the next configuration is one the event allows with probability {}",
            fmt_probability(h_total)
        )));
    } else {
        let parent = &tree.nodes[n.parent as usize];
        let to = map.state_cell(parent.state as usize);
        let arrivals = map.arrivals(cell, to.region);
        let g = f64::from(arrivals) / f64::from(samples);
        let h = model.transitions.probability(cell.config, to.config);
        out.push(Line::styled(
            format!(
                "Step: q = h × g = {} × {} = {}",
                fmt_probability(h),
                fmt_probability(g),
                fmt_probability(n.step_probability)
            ),
            theme.title(),
        ));
        out.push(Line::raw(format!(
            "  g = {}: {arrivals} of {samples} sample points land in the next cell in time, {}",
            fmt_probability(g),
            space.vector(to)
        )));
        let before = space.config_states(cell.config);
        let after = space.config_states(to.config);
        for (m, c) in space.components.iter().enumerate() {
            let p = model.components[m]
                .matrix
                .get(before[m] as usize, after[m] as usize);
            let change = if before[m] == after[m] {
                format!("stays {}", c.values[before[m] as usize])
            } else {
                format!(
                    "{} → {}",
                    c.values[before[m] as usize], c.values[after[m] as usize]
                )
            };
            out.push(Line::raw(format!(
                "  h = {}: {} {change}",
                fmt_probability(p),
                c.label
            )));
        }
    }
    out.push(Line::styled(
        format!(
            "Path probability {}",
            path_product(tree, node, n.path_probability)
        ),
        theme.title(),
    ));
    if let Some(a) = app.analysis() {
        out.extend(super::figures::weight_lines(app, a, node, theme));
        out.extend(super::figures::confirmation_lines(app, a, node, theme));
    }
    out.push(Line::raw(""));
    out.push(Line::styled("The sequence", theme.title()));
    let path = tree.path(node);
    for (k, &i) in path.iter().enumerate() {
        let c = map.state_cell(tree.nodes[i as usize].state as usize);
        let v = step_view(space, c, 0.0);
        let states: Vec<String> = v.components.iter().map(|(_, s)| s.clone()).collect();
        let change = if k > 0 {
            let prev = map.state_cell(tree.nodes[path[k - 1] as usize].state as usize);
            changes(space, prev, c)
        } else {
            String::new()
        };
        let ranges: Vec<String> = v
            .ranges
            .iter()
            .filter(|r| {
                space
                    .variables
                    .iter()
                    .find(|var| var.name == r.name)
                    .is_some_and(|var| var.cells > 1)
            })
            .map(|r| format!("{} {}", r.label, fmt_range(r)))
            .collect();
        let lead = if k == 0 {
            "start in".to_string()
        } else {
            format!("step {k}:{change} to")
        };
        out.push(Line::raw(format!(
            "  {lead} {} ({}; {})",
            v.vector_text,
            ranges.join(", "),
            states.join(", ")
        )));
    }
    out.push(Line::raw(format!("  step {}: {event}", path.len())));
    out
}

/// Most step factors a path probability is written out with.
const MAX_FACTORS: usize = 8;

/// "= 0.5 × 0.9989 × 1 = 0.4994": the path probability as the product of the steps from the
/// node to the Top Event, the longest written with their first and last factors.
pub fn path_product(tree: &ccmt_engine::bpa::Tree, node: u32, path: f64) -> String {
    let steps: Vec<String> = tree
        .path(node)
        .iter()
        .map(|&i| fmt_probability(tree.nodes[i as usize].step_probability))
        .collect();
    if steps.len() < 2 {
        return fmt_probability(path);
    }
    let factors = if steps.len() > MAX_FACTORS {
        let head = &steps[..MAX_FACTORS / 2];
        let tail = &steps[steps.len() - MAX_FACTORS / 2..];
        format!(
            "{} × … ({} more) × {}",
            head.join(" × "),
            steps.len() - MAX_FACTORS,
            tail.join(" × ")
        )
    } else {
        steps.join(" × ")
    };
    format!("= {factors} = {}", fmt_probability(path))
}

/// Component changes from one cell to the next, in words (" Minor Brake Fault,").
fn changes(space: &ccmt_engine::space::CellSpace, from: Cell, to: Cell) -> String {
    let a = space.config_states(from.config);
    let b = space.config_states(to.config);
    let list: Vec<String> = space
        .components
        .iter()
        .enumerate()
        .filter(|(m, _)| a[*m] != b[*m])
        .map(|(m, c)| c.values[b[m] as usize].clone())
        .collect();
    if list.is_empty() {
        String::new()
    } else {
        format!(" {},", list.join(", "))
    }
}

/// Sample points of `cell` that land in regions of the event, and the probability that the
/// next configuration is one the event allows (summed over those arrivals' configurations).
fn into_event(model: &Model, map: &Map, cell: Cell, event: usize) -> (u32, f64) {
    let space = map.space();
    let e = &model.top_events[event];
    let Some(i) = map.index_of(cell.region) else {
        return (0, 0.0);
    };
    let row = map.row(i, cell.config);
    let mut arrivals = 0;
    let mut h_total: f64 = 0.0;
    for (t, count) in row.entries() {
        let region = map.region(t);
        let mut any = false;
        let mut h = 0.0;
        for step in model.transitions.successors(cell.config) {
            if e.contains(
                space,
                Cell {
                    region,
                    config: step.config,
                },
            ) {
                any = true;
                h += step.probability;
            }
        }
        if any {
            arrivals += count;
            h_total = h_total.max(h);
        }
    }
    (arrivals, h_total)
}

fn event_lines<'a>(model: &Model, tree: &ccmt_engine::bpa::Tree, theme: Theme) -> Vec<Line<'a>> {
    let e = &model.top_events[tree.params.event];
    let mut out = vec![Line::styled(
        format!("Top Event: {}", e.name),
        theme.event(),
    )];
    out.push(Line::raw(format!(
        "  {} regular cells, {} sink cells",
        e.regular_cell_count(),
        e.sink_cell_count()
    )));
    if let Some(bounds) = &e.bounds {
        for (v, &(lo, hi)) in model.space.variables.iter().zip(bounds) {
            if lo > v.lower || hi < v.upper {
                out.push(Line::raw(format!(
                    "  {} in [{}, {}] {}",
                    v.label,
                    ccmt_engine::report::fmt_number(lo),
                    ccmt_engine::report::fmt_number(hi),
                    v.unit
                )));
            }
        }
    }
    out.push(Line::raw(""));
    out.push(Line::styled("Coverage of the truncation", theme.title()));
    let c = &tree.coverage;
    out.push(Line::raw(format!(
        "  kept {} of {} ({:.4}%)",
        fmt_probability(c.kept),
        fmt_probability(c.exact),
        100.0 * c.fraction()
    )));
    for d in &c.per_depth {
        out.push(Line::raw(format!(
            "  depth {}: {} nodes, kept {} of {}",
            d.depth,
            d.nodes,
            fmt_probability(d.kept),
            fmt_probability(d.exact)
        )));
    }
    out.push(Line::raw(format!(
        "  {} candidates pruned below ε = {}",
        tree.pruned,
        fmt_probability(tree.params.truncation.threshold())
    )));
    if let Some(stop) = &tree.stop {
        out.push(Line::styled(format!("  {stop}"), theme.warn()));
    }
    out
}

/// Wraps lines to `width` columns at spaces, never inside a cell vector (`[8 1 2]` moves whole
/// to the next row), continued rows indented by two. Done here rather than by the paragraph so
/// that a vector copied from the terminal keeps its plain spaces.
pub fn wrap_lines(lines: Vec<Line<'_>>, width: usize) -> Vec<Line<'static>> {
    let width = width.max(8);
    let mut out = Vec::with_capacity(lines.len());
    for line in lines {
        let line_style = line.style;
        let chars: Vec<(char, Style)> = line
            .spans
            .iter()
            .flat_map(|s| s.content.chars().map(move |c| (c, s.style)))
            .collect();
        if chars.len() <= width {
            out.push(to_line(&chars, line_style));
            continue;
        }
        // Break opportunities: spaces outside brackets.
        let mut depth = 0i32;
        let breakable: Vec<bool> = chars
            .iter()
            .map(|&(c, _)| {
                // A vector closes with `]`, a range `[12, 16)` with `)`.
                match c {
                    '[' => depth += 1,
                    ']' | ')' if depth > 0 => depth -= 1,
                    _ => {}
                }
                c == ' ' && depth <= 0
            })
            .collect();
        let mut start = 0;
        let mut first = true;
        while start < chars.len() {
            let room = if first { width } else { width - 2 };
            let end = if chars.len() - start <= room {
                chars.len()
            } else {
                (start + 1..=start + room)
                    .rev()
                    .find(|&i| breakable[i])
                    .unwrap_or(start + room)
            };
            let mut piece: Vec<(char, Style)> = Vec::new();
            if !first {
                piece.extend([(' ', Style::default()); 2]);
            }
            piece.extend_from_slice(&chars[start..end]);
            out.push(to_line(&piece, line_style));
            start = end;
            while start < chars.len() && chars[start].0 == ' ' {
                start += 1;
            }
            first = false;
        }
    }
    out
}

fn to_line(chars: &[(char, Style)], style: Style) -> Line<'static> {
    let mut spans: Vec<Span<'static>> = Vec::new();
    let mut text = String::new();
    let mut current: Option<Style> = None;
    for &(c, s) in chars {
        if current.is_some_and(|x| x != s) {
            spans.push(Span::styled(
                std::mem::take(&mut text),
                current.unwrap_or_default(),
            ));
        }
        current = Some(s);
        text.push(c);
    }
    if !text.is_empty() {
        spans.push(Span::styled(text, current.unwrap_or_default()));
    }
    Line::from(spans).style(style)
}

#[cfg(test)]
mod tests {
    use super::wrap_lines;
    use ratatui::text::Line;

    fn texts(lines: Vec<Line<'_>>) -> Vec<String> {
        lines.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn a_cell_vector_moves_whole_to_the_next_row() {
        let lines = vec![Line::raw(
            "step 1: to [4 1 1 123 1 1 2] (Fwd Vel. [12, 16) m/s)",
        )];
        let rows = texts(wrap_lines(lines, 20));
        assert_eq!(
            rows,
            vec![
                "step 1: to",
                "  [4 1 1 123 1 1 2]",
                // 20 columns exactly; the range stays whole.
                "  (Fwd Vel. [12, 16)",
                "  m/s)"
            ]
        );
        for r in &rows {
            assert!(r.chars().count() <= 20, "{r}");
        }
    }

    #[test]
    fn short_lines_and_unbreakable_words_stay_whole_or_are_cut_at_the_width() {
        assert_eq!(
            texts(wrap_lines(vec![Line::raw("g = 0.5")], 20)),
            vec!["g = 0.5"]
        );
        let long = "x".repeat(25);
        let rows = texts(wrap_lines(vec![Line::raw(long)], 10));
        assert_eq!(rows[0].len(), 10);
        assert_eq!(rows.concat().replace(' ', "").len(), 25);
    }
}
