//! UMB, the unified Markov binary format that Storm and PRISM read: a POSIX tar holding
//! `index.json` and little-endian binary arrays (row pointers as CSR, branch targets and
//! probabilities as TO1 mappings, labels as bitsets, valuations as 32-bit fields).

use std::io::Write;

use serde_json::json;

use super::ExportedChain;

/// Bits of each valuation field.
const FIELD_BITS: u32 = 32;

fn u64s(values: &[u64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn f64s(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A bitset in 64-bit little-endian words, bit `i` for entity `i`.
fn bits(values: &[bool]) -> Vec<u8> {
    let mut words = vec![0u64; values.len().div_ceil(64)];
    for (i, &b) in values.iter().enumerate() {
        if b {
            words[i / 64] |= 1 << (i % 64);
        }
    }
    u64s(&words)
}

pub fn index(chain: &ExportedChain, title: &str) -> serde_json::Value {
    let mut aps = serde_json::Map::new();
    for (name, _) in &chain.labels {
        aps.insert(
            name.clone(),
            json!({"alias": name, "applies-to": ["states"], "type": {"type": "bool", "size": 1}}),
        );
    }
    let variables: Vec<serde_json::Value> = chain
        .fields
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let upper = chain.valuations.iter().map(|v| v[k]).max().unwrap_or(0);
            json!({
                "name": name,
                "type": {"type": "uint", "size": FIELD_BITS},
                "lower": 0,
                "upper": upper,
            })
        })
        .collect();
    json!({
        "format-version": 1,
        "format-revision": 0,
        "model-data": {"name": title},
        "file-data": {"tool": "ccmt", "tool-version": env!("CARGO_PKG_VERSION")},
        "transition-system": {
            "time": "discrete",
            "#players": 0,
            "#states": chain.state_count(),
            "#initial-states": chain.initial.iter().filter(|&&b| b).count(),
            "#choices": chain.state_count(),
            "#choice-actions": 0,
            "#branches": chain.transition_count(),
            "#branch-actions": 0,
            "#observations": 0,
            "branch-probability-type": {"type": "double", "size": 64},
        },
        "annotations": {"aps": aps},
        "valuations": {"states": {"unique": true, "classes": [{"variables": variables}]}},
    })
}

pub fn write(chain: &ExportedChain, title: &str, out: &mut dyn Write) -> std::io::Result<()> {
    let mut tar = tar::Builder::new(out);
    let mut add = |path: &str, data: &[u8]| -> std::io::Result<()> {
        let mut header = tar::Header::new_ustar();
        header.set_size(data.len() as u64);
        header.set_mode(0o644);
        header.set_mtime(0);
        header.set_cksum();
        tar.append_data(&mut header, path, data)
    };
    let index = serde_json::to_vec_pretty(&index(chain, title)).map_err(std::io::Error::other)?;
    add("index.json", &index)?;
    add("state-is-initial.bin", &bits(&chain.initial))?;
    add("choice-to-branches.bin", &u64s(&chain.ptr))?;
    add("branch-to-target.bin", &u64s(&chain.target))?;
    add("branch-to-probability.bin", &f64s(&chain.probability))?;
    for (name, holds) in &chain.labels {
        add(
            &format!("annotations/aps/{name}/states/values.bin"),
            &bits(holds),
        )?;
    }
    let valuations: Vec<u8> = chain
        .valuations
        .iter()
        .flat_map(|v| v.iter().flat_map(|&x| (x as u32).to_le_bytes()))
        .collect();
    add("valuations/states/valuations.bin", &valuations)?;
    tar.finish()
}
