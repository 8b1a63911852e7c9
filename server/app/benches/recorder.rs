//! The recorder's throughput: encoding a one-second chunk, and the CSV export's
//! decode + format per row (budget: ≥ 200 000 rows/s, DESIGN.md §7), on telemetry of
//! the simulated paper track.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use feedtrack::profile::Profile;
use feedtrack::recorder::codec::{Row, encode};
use feedtrack::recorder::export::format_chunk;
use feedtrack::sim::{Observation, PredictorKindName, RunSettings, run};

fn paper_rows(ticks: usize) -> Vec<Row> {
    let profile = Profile::default_sim();
    let plant = profile.plant_config().unwrap();
    let settings = RunSettings {
        observation: Observation {
            declination_deg: 30.0,
            hour_angle_start_deg: -8.0,
            hour_angle_end_deg: -7.8,
            feed_speed_mm_s: Some(5.0),
        },
        wind_m_s: plant.wind.mean_speed_m_per_s,
        seed: 7,
        predictor: PredictorKindName::from_name(&profile.control.predictor).unwrap(),
        supervisor: true,
        settle_s: 1.0,
    };
    let mut rows = Vec::with_capacity(ticks);
    run(
        profile.site(),
        &profile.controller_config().unwrap(),
        &plant,
        &settings,
        |s| {
            if rows.len() < ticks {
                rows.push(s.values());
            }
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    rows
}

fn bench(c: &mut Criterion) {
    let rows = paper_rows(10_000);
    let blobs: Vec<Vec<u8>> = rows.chunks(1000).map(encode).collect();
    let bytes: usize = blobs.iter().map(Vec::len).sum();
    eprintln!(
        "paper track, {} ticks: {:.1} bytes per tick",
        rows.len(),
        bytes as f64 / rows.len() as f64
    );

    let mut g = c.benchmark_group("recorder");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("encode one 1000-tick chunk", |b| {
        b.iter(|| encode(std::hint::black_box(&rows[..1000])))
    });
    let mut scratch = Vec::new();
    let mut out = Vec::with_capacity(1_200_000);
    let mut buffer = ryu::Buffer::new();
    let mut k = 0;
    g.bench_function("csv export, decode + format per 1000-tick chunk", |b| {
        b.iter(|| {
            out.clear();
            k = (k + 1) % blobs.len();
            format_chunk(&blobs[k], &mut scratch, &mut out, &mut buffer).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
