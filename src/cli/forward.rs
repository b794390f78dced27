//! `ccmt forward`: forward evolution from the initial distribution, the probability in each
//! Top Event and sink by step, as text, JSON or CSV.

use ccmt_engine::model;
use ccmt_engine::report::{self, forward::ForwardContext};

use super::output::{pretty, write_out};
use super::{ForwardArgs, Globals, TableFormat, chain_of, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};

pub fn execute(args: ForwardArgs, globals: &Globals) -> Result<(), ExitError> {
    let ForwardArgs {
        scenario,
        steps,
        every,
        top_event,
        format,
        output,
    } = args;
    let model = model::load(&scenario)?;
    let selected = match top_event.as_deref() {
        None => 0,
        Some(name) => top_event_index(&model, name)?,
    };
    let (map, _) = maps::map_for(&model, globals)?;
    let chain = chain_of(&model, &map)?;
    let evolution = chain.forward_until(&model.initial, steps, Some(&INTERRUPTED));
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    let last = evolution.last().map_or(0, |s| s.k);
    let evolution: Vec<_> = evolution
        .into_iter()
        .filter(|s| (s.k as u64).is_multiple_of(every) || s.k == last)
        .collect();
    let ctx = ForwardContext {
        scenario: &model.name,
        top_events: model.top_events.iter().map(|t| t.name.clone()).collect(),
        selected,
        sink_names: chain.sink_names(),
        dt: model.dt_in_unit(),
        unit: model.time_unit.symbol(),
        steps: &evolution,
    };
    let text = match format {
        TableFormat::Text => report::forward::text(&ctx),
        TableFormat::Json => pretty(&report::forward::json(&ctx)),
        TableFormat::Csv => report::forward::csv(&ctx)
            .map_err(|e| ExitError::Failure(format!("cannot write CSV: {e}")))?,
    };
    write_out(output.as_deref(), &mut |w| w.write_all(text.as_bytes()))
}
