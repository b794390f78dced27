//! `ccmt run`: the map, the BPA from the Top Event, and the report of the ranked sequences and
//! the tree as text, JSON, CSV or DOT.

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::model::{self, Model, check_depth, check_truncation};
use ccmt_engine::report::{self, RunContext};

use super::output::write_out;
use super::{AnalysisArgs, Globals, RunArgs, RunFormat, chain_of, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};

pub fn execute(args: RunArgs, globals: &Globals) -> Result<(), ExitError> {
    let model = model::load(&args.scenario)?;
    let params = bpa_params(&model, &args.analysis)?;
    let (map, _) = maps::map_for(&model, globals)?;
    let chain = chain_of(&model, &map)?;
    let tree = bpa::search(&chain, params, Some(&INTERRUPTED));
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    let top = args.top.unwrap_or(if args.format == RunFormat::Text {
        25
    } else {
        0
    });
    let ctx = RunContext {
        model: &model,
        chain: &chain,
        tree: &tree,
        top,
        tree_nodes: args.tree_nodes,
    };
    let format = match args.format {
        RunFormat::Text => report::RunFormat::Text,
        RunFormat::Json => report::RunFormat::Json,
        RunFormat::Csv => report::RunFormat::Csv,
        RunFormat::Dot => report::RunFormat::Dot,
    };
    write_out(args.output.as_deref(), &mut |w| {
        report::write_run(&ctx, format, w)
    })?;
    match &tree.stop {
        None => Ok(()),
        Some(stop) => Err(ExitError::Failure(format!(
            "{stop}; the report holds what was found"
        ))),
    }
}

/// The scenario's analysis settings with the command line's overrides, checked by the same
/// functions that check the scenario's own.
fn bpa_params(model: &Model, args: &AnalysisArgs) -> Result<BpaParams, ExitError> {
    let a = model.analysis;
    let depth = match args.depth {
        None => a.depth,
        Some(d) => check_depth(d).map_err(|e| ExitError::Input(format!("--depth {e}")))?,
    };
    let truncation = match args.truncation {
        None => a.truncation,
        Some(e) => {
            check_truncation(e).map_err(|e| ExitError::Input(format!("--truncation {e}")))?
        }
    };
    let node_cap = match args.node_cap {
        None => a.node_cap,
        Some(0) => return Err(ExitError::Input("--node-cap must be at least 1".into())),
        Some(n) => n,
    };
    let event = match &args.top_event {
        None => 0,
        Some(name) => top_event_index(model, name)?,
    };
    Ok(BpaParams {
        event,
        depth,
        truncation,
        node_cap,
    })
}
