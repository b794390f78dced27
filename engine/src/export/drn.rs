//! Storm's DRN text format: a header, then each state with its labels, its valuation as a
//! comment (as Storm writes it) and its one action's transitions.

use std::io::Write;

use super::ExportedChain;

pub fn write(chain: &ExportedChain, title: &str, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        out,
        "// Exported by ccmt {}: {title}",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(out, "@type: DTMC")?;
    writeln!(out, "@value_type: double")?;
    writeln!(out, "@parameters")?;
    writeln!(out)?;
    writeln!(out, "@reward_models")?;
    writeln!(out)?;
    writeln!(out, "@nr_states")?;
    writeln!(out, "{}", chain.state_count())?;
    writeln!(out, "@nr_choices")?;
    writeln!(out, "{}", chain.state_count())?;
    writeln!(out, "@model")?;
    for i in 0..chain.state_count() {
        write!(out, "state {i}")?;
        if chain.initial[i] {
            write!(out, " init")?;
        }
        for (name, holds) in &chain.labels {
            if holds[i] {
                write!(out, " {name}")?;
            }
        }
        writeln!(out)?;
        let values: Vec<String> = chain
            .fields
            .iter()
            .zip(&chain.valuations[i])
            .map(|(f, v)| format!("{f}={v}"))
            .collect();
        writeln!(out, "//[{}]", values.join(", "))?;
        writeln!(out, "\taction 0")?;
        let (a, b) = (chain.ptr[i] as usize, chain.ptr[i + 1] as usize);
        for k in a..b {
            writeln!(out, "\t\t{} : {:e}", chain.target[k], chain.probability[k])?;
        }
    }
    Ok(())
}
