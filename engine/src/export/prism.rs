//! PRISM's explicit files: `.tra` (transitions), `.lab` (labels), `.sta` (state valuations).

use std::io::Write;

use super::ExportedChain;

pub fn write_tra(chain: &ExportedChain, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(out, "{} {}", chain.state_count(), chain.transition_count())?;
    for i in 0..chain.state_count() {
        let (a, b) = (chain.ptr[i] as usize, chain.ptr[i + 1] as usize);
        for k in a..b {
            writeln!(out, "{i} {} {:e}", chain.target[k], chain.probability[k])?;
        }
    }
    Ok(())
}

pub fn write_lab(chain: &ExportedChain, out: &mut dyn Write) -> std::io::Result<()> {
    let mut names = vec!["init".to_string()];
    names.extend(chain.labels.iter().map(|(n, _)| n.clone()));
    let header: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, n)| format!("{i}=\"{n}\""))
        .collect();
    writeln!(out, "{}", header.join(" "))?;
    for i in 0..chain.state_count() {
        let mut held: Vec<String> = Vec::new();
        if chain.initial[i] {
            held.push("0".into());
        }
        for (k, (_, holds)) in chain.labels.iter().enumerate() {
            if holds[i] {
                held.push((k + 1).to_string());
            }
        }
        if !held.is_empty() {
            writeln!(out, "{i}: {}", held.join(" "))?;
        }
    }
    Ok(())
}

pub fn write_sta(chain: &ExportedChain, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(out, "({})", chain.fields.join(","))?;
    for (i, v) in chain.valuations.iter().enumerate() {
        let values: Vec<String> = v.iter().map(ToString::to_string).collect();
        writeln!(out, "{i}:({})", values.join(","))?;
    }
    Ok(())
}
