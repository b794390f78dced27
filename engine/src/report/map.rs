//! The report of `ccmt map`: the built map in figures (cells, transitions, samples, numerical
//! failures, time, memory), as text or JSON.

use crate::map::Map;
use crate::model::Model;
use crate::resources::human_bytes;

/// What `ccmt map` prints: the map's figures, and whether it came from the cache.
pub fn text(model: &Model, map: &Map, cached: bool) -> String {
    let st = &map.stats;
    format!(
        "Scenario            {}\nFrom the cache      {}\nCells mapped        {}\nTransitions         {}\nRegions in table    {}\nSamples per cell    {}\nSamples             {}\nNumerical failures  {}\nSink arrivals       {}\nBFS levels          {}\nSeconds             {:.3}\nSamples per second  {:.0}\nThreads             {}\nMemory              {}\n",
        model.name,
        if cached {
            "yes (figures of the build that made it)"
        } else {
            "no"
        },
        st.cells_mapped,
        st.transitions,
        map.region_count(),
        map.samples_per_cell(),
        st.samples,
        st.numerical_failures,
        st.sink_arrivals,
        st.levels,
        st.seconds,
        st.samples_per_second(),
        st.threads,
        human_bytes(map.memory_bytes() as u64),
    )
}

/// The same figures as `text`, for scripts.
pub fn json(model: &Model, map: &Map, cached: bool) -> serde_json::Value {
    let st = &map.stats;
    serde_json::json!({
        "scenario": model.name,
        "cached": cached,
        "cells_mapped": st.cells_mapped,
        "transitions": st.transitions,
        "regions": map.region_count(),
        "samples_per_cell": map.samples_per_cell(),
        "samples": st.samples,
        "numerical_failures": st.numerical_failures,
        "sink_arrivals": st.sink_arrivals,
        "levels": st.levels,
        "seconds": st.seconds,
        "samples_per_second": st.samples_per_second(),
        "threads": st.threads,
        "memory_bytes": map.memory_bytes(),
    })
}
