//! `ccmt scenarios`: the risk-significant scenarios of a design, P(Top Event within the mission
//! time) split exactly by the last component change into classes (semantics §11), each with its
//! fatality, delay and heaviest member sequences; as a text table ranked by probability, JSON
//! or CSV.

use ccmt_engine::analysis::Pipeline;
use ccmt_engine::classes::{ClassError, MemberSettings};
use ccmt_engine::decompose::DecomposeError;
use ccmt_engine::model;
use ccmt_engine::report::classes::{self as report, ClassContext};

use super::output::{pretty, write_out};
use super::{Globals, ScenariosArgs, TableFormat, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;

pub fn execute(args: ScenariosArgs, globals: &Globals) -> Result<(), ExitError> {
    let model = model::load(&args.scenario)?;
    let mission = super::run::mission_steps(&model, args.mission_time.as_deref())?;
    let event = match &args.top_event {
        None => 0,
        Some(name) => top_event_index(&model, name)?,
    };
    let (map, _) = maps::map_for(&model, globals)?;
    let pipeline = Pipeline::new(&model, &map, model.bpa_params(event), mission)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let top = args.top.unwrap_or(if args.format == TableFormat::Text {
        20
    } else {
        0
    });
    let members = (args.sequences > 0).then(|| MemberSettings {
        per_class: args.sequences,
        classes: if top == 0 { usize::MAX } else { top },
        ..MemberSettings::default()
    });
    let classes = pipeline
        .classes(members, Some(&INTERRUPTED))
        .map_err(|e| match e {
            ClassError::Cancelled | ClassError::Decompose(DecomposeError::Cancelled) => {
                ExitError::Interrupted
            }
            ClassError::Decompose(e @ DecomposeError::TooLarge { .. }) => {
                ExitError::Input(e.to_string())
            }
            e @ ClassError::TooLarge(_) => ExitError::Input(e.to_string()),
            e => ExitError::Failure(e.to_string()),
        })?;
    let ctx = ClassContext {
        model: &model,
        chain: &pipeline.chain,
        report: &classes,
        verdicts: None,
        top,
        sequences: args.sequences,
    };
    write_out(args.output.as_deref(), &mut |w| match args.format {
        TableFormat::Text => w.write_all(report::text(&ctx).as_bytes()),
        TableFormat::Json => w.write_all(pretty(&report::json(&ctx)).as_bytes()),
        TableFormat::Csv => report::csv(&ctx, w),
    })
}
