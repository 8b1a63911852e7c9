//! `GET /runs/{id}/series`: a run's telemetry decimated for plots — per bucket of
//! consecutive ticks the smallest and largest value of each asked column, so a plot of a
//! whole run still sees every tick's extremes without downloading its CSV.

use std::collections::BTreeMap;

use axum::Json;
use axum::extract::{Query, State};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::run_id::RunId;
use super::{ApiError, AppState};
use feedtrack_recorder::series::{column_index, read_series};
use feedtrack_recorder::store::StoreError;

/// Buckets asked for when `points` is absent.
const DEFAULT_POINTS: usize = 2000;
/// The range of `points`.
const POINTS: std::ops::RangeInclusive<usize> = 10..=10_000;

/// What to read.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct SeriesQuery {
    /// Telemetry columns by their CSV names (docs/TELEMETRY.md), comma-separated, each once,
    /// e.g. `feed_meas_pos_err_mm,cabin_meas_pos_err_mm`.
    pub columns: String,
    /// Most buckets to return, 10–10000 (default 2000); a run with fewer ticks gets one
    /// bucket per tick.
    #[param(minimum = 10, maximum = 10000)]
    pub points: Option<usize>,
}

/// Per bucket, the smallest and largest value of one column (`null`: every value in the
/// bucket unknown).
#[derive(Debug, Serialize, ToSchema)]
pub struct EnvelopeBody {
    /// Smallest value per bucket, in the column's unit.
    pub min: Vec<Option<f64>>,
    /// Largest value per bucket, in the column's unit.
    pub max: Vec<Option<f64>>,
}

/// A decimated run.
#[derive(Debug, Serialize, ToSchema)]
pub struct SeriesBody {
    /// The run.
    pub run_id: i64,
    /// Ticks the buckets cover (the ticks stored when the request came).
    pub ticks: u64,
    /// Buckets returned: `min(points, ticks)`.
    pub points: usize,
    /// `t_s` of each bucket's first tick, s (the loop's clock: 0 where the track starts).
    pub t_s: Vec<f64>,
    /// Index of each bucket's first tick among the run's stored ticks (0 the first):
    /// over the control rate, the time from the run's first stored tick, which runs on
    /// evenly even where `t_s` does not.
    pub first_tick: Vec<u64>,
    /// One envelope per asked column, by name.
    pub columns: BTreeMap<String, EnvelopeBody>,
}

/// Parses and checks `columns`: every name known, none twice.
fn parse_columns(list: &str) -> Result<Vec<(String, usize)>, ApiError> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for name in list.split(',').map(str::trim) {
        if name.is_empty() {
            return Err(ApiError::BadRequest(
                "columns: an empty name (expected comma-separated telemetry column names)".into(),
            ));
        }
        let index = column_index(name)
            .ok_or_else(|| ApiError::BadRequest(format!("unknown column {name:?}")))?;
        if index == feedtrack_sim::csv::UTC_COLUMN {
            return Err(ApiError::BadRequest(
                "utc is an instant, not a series to reduce: t_s is the run's time, and the CSV and Parquet give each tick's utc".into(),
            ));
        }
        if out.iter().any(|(n, _)| n == name) {
            return Err(ApiError::BadRequest(format!("column {name:?} asked twice")));
        }
        out.push((name.to_string(), index));
    }
    Ok(out)
}

/// A run's telemetry in at most `points` buckets of consecutive ticks, with each
/// asked column's minimum and maximum per bucket.
#[utoipa::path(get, path = "/runs/{id}/series", tag = "runs",
    params(("id" = i64, Path, description = "Run id (a 64-bit integer, else 400)"), SeriesQuery),
    responses((status = OK, description = "Per-point min–max envelopes of the columns asked for", body = SeriesBody),
        (status = 400, description = "a malformed id, an unknown or repeated column, points outside 10–10000, an unknown parameter"),
        (status = 404, description = "no such run")))]
async fn series(
    State(state): State<AppState>,
    RunId(id): RunId,
    query: Result<Query<SeriesQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<SeriesBody>, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let columns = parse_columns(&q.columns)?;
    let points = q.points.unwrap_or(DEFAULT_POINTS);
    if !POINTS.contains(&points) {
        return Err(ApiError::BadRequest(format!(
            "points must be within 10–10000, not {points}"
        )));
    }
    let indices: Vec<usize> = columns.iter().map(|(_, i)| *i).collect();
    let s = read_series(&state.store, id, &indices, points)
        .await
        .map_err(|e| match e {
            StoreError::NoRun(id) => ApiError::NotFound(format!("no run {id}")),
            other => ApiError::Internal(other.into()),
        })?;
    Ok(Json(SeriesBody {
        run_id: id,
        ticks: s.ticks,
        points: s.t_s.len(),
        t_s: s.t_s,
        first_tick: s.first_tick,
        columns: columns
            .into_iter()
            .zip(s.columns)
            .map(|((name, _), (_, env))| {
                (
                    name,
                    EnvelopeBody {
                        min: env.min,
                        max: env.max,
                    },
                )
            })
            .collect(),
    }))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(series))
}
