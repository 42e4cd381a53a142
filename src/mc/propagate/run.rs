//! The propagation itself: sample in chunks until the precision is met,
//! then the bands and the notes.

use std::sync::Mutex;

use super::super::CHUNK;
use super::*;

/// Runs the propagation. `progress(done, total)` is called as chunks finish.
///
/// # Errors
/// [`McError`] if an input distribution is invalid, the law cannot be
/// prepared, no speed is given, a percentile or the precision is out of
/// range, or the samples would not fit in memory.
pub fn propagate(
    inputs: &McInputs,
    options: &McOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<McResult, McError> {
    check_request(inputs)?;
    let g = inputs.speeds.len();
    let mut samples = options.samples.max(CHUNK);
    memory(g, samples.div_ceil(CHUNK) * CHUNK)?;
    let prep = prepare(inputs)?;
    let mut notes = Vec::new();
    // The output columns, one per grid speed, chunk after chunk (NaN where a
    // draw fell outside the domain). A chunk's draws depend only on the seed and
    // the chunk's index, so when `--precision` doubles the count the chunks
    // already run are kept and only the new ones are sampled.
    let mut columns = Columns {
        depth: vec![Vec::new(); g],
        time: vec![Vec::new(); g],
    };
    let mut counts: Vec<ChunkCounts> = Vec::new();
    loop {
        let chunks = samples.div_ceil(CHUNK);
        samples = chunks * CHUNK;
        sample_chunks(inputs, &prep, options, &mut columns, &mut counts, chunks, progress);
        let bands: Vec<Band> = (0..g)
            .map(|k| band_at(inputs, &prep, options, &mut columns, &counts, k, samples))
            .collect();
        let worst = bands
            .iter()
            .flat_map(|b| b.depth.iter().map(|e| e.mc_se))
            .fold(0.0, f64::max);
        match options.precision {
            Some(p) if worst > p && samples * 2 <= options.max_samples && memory(g, samples * 2).is_ok() => {
                samples *= 2;
                continue;
            }
            Some(p) if worst > p => notes.push(format!(
                "the requested precision {:.4} mm was not reached within {} samples, the most the sample and memory limits allow (worst band-edge MC error {:.4} mm)",
                p * 1e3,
                samples,
                worst * 1e3
            )),
            Some(p) => notes.push(format!("every Lf band edge is known to {:.4} mm or better (asked {:.4} mm) with {samples} samples", worst * 1e3, p * 1e3)),
            None => {}
        }
        notes.extend(bands.iter().flat_map(band_notes));
        return Ok(McResult {
            bands,
            seed: options.seed,
            samples,
            notes,
        });
    }
}

/// Refuses a request that cannot give bands: no speeds or an invalid
/// distribution (the options were checked as they were set).
fn check_request(inputs: &McInputs) -> Result<(), McError> {
    if inputs.speeds.is_empty() {
        return Err(McError::Request("no impact speeds to propagate at".into()));
    }
    for (input, d) in inputs.dists() {
        d.validate().map_err(|source| McError::Input { input, source })?;
    }
    Ok(())
}

/// Whether `n` samples at each of `g` speeds fit in memory: the Lf and tf
/// columns at every speed, and the copies the statistics sort.
fn memory(g: usize, n: usize) -> Result<(), crate::error::MemoryError> {
    crate::error::check_memory(
        || format!("{n} samples at each of {g} speeds"),
        (2.0 * g as f64 + 2.0) * n as f64 * 8.0,
    )
}

/// The raw Lf (m) and tf (s) columns, one per grid speed.
struct Columns {
    depth: Vec<Vec<f64>>,
    time: Vec<Vec<f64>>,
}

/// Grows the columns to `chunks` chunks and samples the chunks not yet run,
/// on the workers; their counts are appended to `counts` in chunk order.
fn sample_chunks(
    inputs: &McInputs,
    prep: &Prepared,
    options: &McOptions,
    columns: &mut Columns,
    counts: &mut Vec<ChunkCounts>,
    chunks: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) {
    let g = inputs.speeds.len();
    let samples = chunks * CHUNK;
    let first = counts.len();
    for col in columns.depth.iter_mut().chain(columns.time.iter_mut()) {
        if col.is_empty() {
            // Zeroed pages from the allocator: the workers touch them first,
            // so the page faults are shared between the threads.
            *col = vec![0.0; samples];
        } else {
            col.resize(samples, 0.0);
        }
    }
    let mut shares: Vec<ChunkOut> = (first..chunks)
        .map(|_| ChunkOut {
            depth: Vec::with_capacity(g),
            time: Vec::with_capacity(g),
        })
        .collect();
    for (d, t) in columns.depth.iter_mut().zip(columns.time.iter_mut()) {
        let new_slots = d[first * CHUNK..]
            .chunks_mut(CHUNK)
            .zip(t[first * CHUNK..].chunks_mut(CHUNK));
        for (share, (ds, ts)) in shares.iter_mut().zip(new_slots) {
            share.depth.push(ds);
            share.time.push(ts);
        }
    }
    // Each chunk's share is taken by the one worker that runs it.
    let shares: Vec<Mutex<Option<ChunkOut>>> = shares.into_iter().map(|s| Mutex::new(Some(s))).collect();
    let run = |k: usize, scratch: &mut Scratch| {
        let mut share = shares[k]
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .expect("each chunk runs once");
        run_chunk(inputs, prep, options.seed, first + k, CHUNK, scratch, &mut share)
    };
    counts.extend(crate::threads::pull(
        chunks - first,
        options.threads,
        Scratch::default,
        run,
        |done| progress(first + done, chunks),
    ));
}

/// The band at grid speed k from its columns: edges, mean and sd of Lf and
/// tf, and the delta method's sd beside the Monte Carlo's.
fn band_at(
    inputs: &McInputs,
    prep: &Prepared,
    options: &McOptions,
    columns: &mut Columns,
    counts: &[ChunkCounts],
    k: usize,
    samples: usize,
) -> Band {
    let invalid: usize = counts.iter().map(|c| c.invalid[k]).sum();
    let never: usize = counts.iter().map(|c| c.never[k]).sum();
    // The statistics reorder their data: with `--precision` the columns
    // may grow again, so they work on a copy; otherwise on the column.
    let column = |raw: &mut Vec<f64>| {
        let mut v = if options.precision.is_some() {
            raw.clone()
        } else {
            std::mem::take(raw)
        };
        if invalid > 0 {
            v.retain(|x| !x.is_nan());
        }
        v
    };
    let (mut depth, mut time) = (column(&mut columns.depth[k]), column(&mut columns.time[k]));
    // Depth and time statistics side by side: after sampling, this is the
    // largest cost, and it would otherwise leave a core idle.
    let ((dm, dsd, depth_edges), (tm, tsd, time_edges)) = crate::threads::join(
        || {
            let (m, sd) = mean_sd(&depth);
            (m, sd, edges(&mut depth, &options.percentiles))
        },
        || {
            let (m, sd) = mean_sd(&time);
            (m, sd, edges(&mut time, &options.percentiles))
        },
    );
    let (nominal, delta_sd) = delta(inputs, prep, inputs.speeds[k]);
    let n = (samples - invalid).max(1) as f64;
    let agrees = if delta_sd == 0.0 {
        dsd < 1e-12 * dm.abs().max(1e-300)
    } else {
        (dsd / delta_sd - 1.0).abs() <= 0.1 + 3.0 / (2.0 * n).sqrt()
    };
    Band {
        v0: inputs.speeds[k],
        depth: depth_edges,
        time: time_edges,
        depth_mean: dm,
        depth_sd: dsd,
        time_mean: tm,
        time_sd: tsd,
        depth_nominal: nominal,
        delta_sd,
        delta_agrees: agrees,
        samples,
        invalid,
        never_stop: never,
    }
}

/// What a reader of band `b` should know: the delta method disagreeing, draws
/// outside the model's domain, samples that never stop.
fn band_notes(b: &Band) -> Vec<String> {
    let mut notes = Vec::new();
    if !b.delta_agrees {
        notes.push(format!(
            "at v0 = {:.3} km/s first-order propagation gives sd {:.3} mm against Monte Carlo {:.3} mm: the model is too nonlinear over the input spread for the delta method",
            b.v0 / 1e3,
            b.delta_sd * 1e3,
            b.depth_sd * 1e3
        ));
    }
    if b.invalid > 0 {
        notes.push(format!(
            "at v0 = {:.3} km/s, {} draws fell outside the model's domain and were left out",
            b.v0 / 1e3,
            b.invalid
        ));
    }
    if b.never_stop > 0 {
        notes.push(format!(
            "at v0 = {:.3} km/s, {} samples never stop (no strength); they count as infinitely deep",
            b.v0 / 1e3,
            b.never_stop
        ));
    }
    notes
}
