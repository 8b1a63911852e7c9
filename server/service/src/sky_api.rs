//! `GET /api/v1/sources/{name}`, `GET /api/v1/sources?query=…` and
//! `GET /api/v1/visibility?…`: the source catalogue of `feedtrack-sky` and when a source
//! is inside the workspace of the machine the profile describes.

use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use feedtrack_sky::{
    Catalogue, CatalogueEntry, Crossing, EarthOrientation, IcrsSource, Observer, visibility,
};

/// Milliarcseconds per radian.
const MAS_PER_RAD: f64 = 180.0 / std::f64::consts::PI * 3.6e6;

/// A catalogue source.
#[derive(Debug, Serialize, ToSchema)]
pub struct SourceView {
    /// The name it is listed under.
    pub name: String,
    /// Other names it is found by.
    pub aliases: Vec<String>,
    /// ICRS right ascension at epoch J2000.0, deg.
    pub ra_deg: f64,
    /// ICRS declination at epoch J2000.0, deg.
    pub dec_deg: f64,
    /// Proper motion μα* = μα cos δ, mas per Julian year.
    pub pm_ra_cosdec_mas_per_yr: f64,
    /// Proper motion μδ, mas per Julian year.
    pub pm_dec_mas_per_yr: f64,
    /// Parallax, mas (0: none given).
    pub parallax_mas: f64,
    /// The key of the reference its position comes from (`server/sky/catalogue.csv`
    /// lists them).
    pub reference: String,
}

impl SourceView {
    fn of(e: &CatalogueEntry) -> Self {
        SourceView {
            name: e.name.clone(),
            aliases: e.aliases.clone(),
            ra_deg: e.source.ra_deg(),
            dec_deg: e.source.dec_deg(),
            pm_ra_cosdec_mas_per_yr: e.source.pm_ra_cosdec_rad_per_yr * MAS_PER_RAD,
            pm_dec_mas_per_yr: e.source.pm_dec_rad_per_yr * MAS_PER_RAD,
            parallax_mas: e.source.parallax_rad * MAS_PER_RAD,
            reference: e.reference.clone(),
        }
    }
}

/// A name the catalogue does not hold.
#[derive(Debug, Serialize, ToSchema)]
pub struct UnknownSourceBody {
    /// What went wrong, for a person (it lists the nearest names too).
    pub error: String,
    /// The nearest catalogue names, nearest first.
    pub near: Vec<String>,
}

fn unknown(e: feedtrack_sky::UnknownSource) -> Response {
    let body = UnknownSourceBody {
        error: e.to_string(),
        near: e.near,
    };
    (StatusCode::NOT_FOUND, Json(body)).into_response()
}

/// One catalogue source by its name or an alias (case, spaces and a `PSR` prefix
/// aside).
#[utoipa::path(get, path = "/sources/{name}", tag = "sky",
    params(("name" = String, Path, description = "A source's name or alias, e.g. `3C 286`, `3C286`, `J1331+3030`")),
    responses((status = OK, description = "The source", body = SourceView),
        (status = 404, description = "No such source; the nearest names", body = UnknownSourceBody)))]
async fn source(Path(name): Path<String>) -> Response {
    match Catalogue::builtin().lookup(&name) {
        Ok(e) => Json(SourceView::of(e)).into_response(),
        Err(e) => unknown(e),
    }
}

/// Catalogue search.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct SourcesQuery {
    /// Part of a name or alias; absent: every source. When nothing contains it, the
    /// nearest names by edit distance.
    pub query: Option<String>,
    /// At most this many, 1–100 (default 100).
    #[param(minimum = 1, maximum = 100)]
    pub limit: Option<i64>,
}

/// The catalogue, or the sources a query matches, in the catalogue's order.
#[utoipa::path(get, path = "/sources", tag = "sky", params(SourcesQuery),
    responses((status = OK, description = "The matching sources", body = Vec<SourceView>),
        (status = 400, description = "a malformed limit or an unknown parameter")))]
async fn sources(
    query: Result<Query<SourcesQuery>, QueryRejection>,
) -> Result<Json<Vec<SourceView>>, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let limit = q.limit.unwrap_or(100);
    if !(1..=100).contains(&limit) {
        return Err(ApiError::BadRequest("limit must lie within 1–100".into()));
    }
    let catalogue = Catalogue::builtin();
    let found: Vec<SourceView> = match q.query.as_deref() {
        None | Some("") => catalogue
            .entries()
            .iter()
            .take(limit as usize)
            .map(SourceView::of)
            .collect(),
        Some(text) => catalogue
            .search(text, limit as usize)
            .into_iter()
            .map(SourceView::of)
            .collect(),
    };
    Ok(Json(found))
}

/// Which source and which day.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct VisibilityQuery {
    /// ICRS right ascension at J2000.0, deg, in [0, 360); with `dec_deg`, instead of `name`.
    pub ra_deg: Option<f64>,
    /// ICRS declination at J2000.0, deg, in [−90, 90].
    pub dec_deg: Option<f64>,
    /// A catalogue name, instead of `ra_deg` and `dec_deg`.
    pub name: Option<String>,
    /// The UTC day, `YYYY-MM-DD` (1972–2100).
    pub date: String,
}

/// A crossing of the zenith-angle limit.
#[derive(Debug, Serialize, ToSchema)]
pub struct CrossingView {
    /// `rise` (comes within the limit) or `set` (leaves it).
    pub kind: &'static str,
    /// When, ISO 8601 UTC.
    pub utc: String,
}

/// An interval in which the feed's position is inside the workspace.
#[derive(Debug, Serialize, ToSchema)]
pub struct IntervalView {
    /// Its start, ISO 8601 UTC (the day's start if already inside).
    pub start_utc: String,
    /// Its end, ISO 8601 UTC (the next day's start if still inside).
    pub end_utc: String,
    /// The workspace limit that fails just before the start; absent at the day's start.
    pub limit_before: Option<&'static str>,
    /// The workspace limit that fails just after the end; absent at the day's end.
    pub limit_after: Option<&'static str>,
}

/// A source's visibility over one UTC day.
#[derive(Debug, Serialize, ToSchema)]
pub struct VisibilityView {
    /// The catalogue name, when asked by name.
    pub name: Option<String>,
    /// ICRS right ascension, deg.
    pub ra_deg: f64,
    /// ICRS declination, deg.
    pub dec_deg: f64,
    /// The day asked for.
    pub date: String,
    /// 00:00 UTC of the day.
    pub day_start_utc: String,
    /// 00:00 UTC of the next day.
    pub day_end_utc: String,
    /// The profile's zenith-angle limit (`workspace.max_zenith_deg`), deg.
    pub max_zenith_deg: f64,
    /// Where the source crosses that limit in the day, in order (its rise and set for
    /// this telescope).
    pub crossings: Vec<CrossingView>,
    /// The intervals in which the feed's planned pose passes every workspace limit.
    pub intervals: Vec<IntervalView>,
}

fn parse_date(date: &str) -> Result<(i32, i32, i32), ApiError> {
    let bad = || ApiError::BadRequest(format!("date must be YYYY-MM-DD (1972–2100), is {date:?}"));
    let f: Vec<&str> = date.split('-').collect();
    let [y, m, d] = f[..] else { return Err(bad()) };
    if y.len() != 4
        || m.len() != 2
        || d.len() != 2
        || !date.bytes().all(|b| b.is_ascii_digit() || b == b'-')
    {
        return Err(bad());
    }
    let n = |s: &str| s.parse::<i32>().map_err(|_| bad());
    let (y, m, d) = (n(y)?, n(m)?, n(d)?);
    feedtrack_sky::UtcInstant::from_utc(y, m, d, 0, 0, 0.0).map_err(|_| bad())?;
    Ok((y, m, d))
}

/// `source`'s visibility on the UTC day `day` for the profile's machine, with UT1 − UTC
/// and polar motion taken as 0.
fn day_visibility(
    profile: &feedtrack_profile::Profile,
    source: IcrsSource,
    day: (i32, i32, i32),
) -> anyhow::Result<feedtrack_sky::Visibility> {
    let s = &profile.site;
    let observer = Observer::from_deg(s.longitude_deg, s.latitude_deg, s.height_m)?;
    let config = profile.controller_config()?;
    Ok(visibility(
        source,
        observer,
        EarthOrientation::default(),
        &profile.site(),
        &config,
        day,
    )?)
}

/// The first stretch of time from `after` on in which `source` stays inside the
/// workspace for `lasting_s`, looked for over `after`'s UTC day and the next (a window
/// across midnight is one), off the async runtime's threads (it samples two days):
/// `Ok(None)` when there is none.
pub(super) fn next_window(
    profile: &feedtrack_profile::Profile,
    source: IcrsSource,
    after: feedtrack_sky::UtcInstant,
    lasting_s: f64,
) -> anyhow::Result<Option<(feedtrack_sky::UtcInstant, feedtrack_sky::UtcInstant)>> {
    let (y, m, d, ..) = after.to_utc()?;
    let mut windows: Vec<(feedtrack_sky::UtcInstant, feedtrack_sky::UtcInstant)> = Vec::new();
    let mut day = (y, m, d);
    for _ in 0..2 {
        let v = day_visibility(profile, source, day)?;
        for i in &v.intervals {
            match windows.last_mut() {
                // Inside at midnight on both sides: one window.
                Some(last) if i.limit_before.is_none() && last.1 == i.start => last.1 = i.end,
                _ => windows.push((i.start, i.end)),
            }
        }
        let (y2, m2, d2, ..) = v.day_end.to_utc()?;
        day = (y2, m2, d2);
    }
    Ok(windows.into_iter().find_map(|(start, end)| {
        let from = if start.seconds_since(after) > 0.0 {
            start
        } else {
            after
        };
        (end.seconds_since(from) >= lasting_s).then_some((from, end))
    }))
}

/// When a source is inside the machine's workspace on a UTC day, and where it crosses
/// the zenith-angle limit, with UT1 − UTC and polar motion taken as 0 (`docs/SKY.md`
/// gives what that costs).
#[utoipa::path(get, path = "/visibility", tag = "sky", params(VisibilityQuery),
    responses((status = OK, description = "The day's crossings and workspace intervals", body = VisibilityView),
        (status = 400, description = "a parameter is missing, malformed or out of range (named in the message)", body = super::error::ErrorBody),
        (status = 404, description = "no source of that name; the nearest names", body = UnknownSourceBody)))]
async fn visibility_of(
    State(state): State<AppState>,
    query: Result<Query<VisibilityQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let day = parse_date(&q.date)?;
    let (name, source) = match (&q.name, q.ra_deg, q.dec_deg) {
        (Some(name), None, None) => match Catalogue::builtin().lookup(name) {
            Ok(e) => (Some(e.name.clone()), e.source),
            Err(e) => return Ok(unknown(e)),
        },
        (None, Some(ra), Some(dec)) => (
            None,
            IcrsSource::from_deg(ra, dec).map_err(|e| ApiError::BadRequest(e.to_string()))?,
        ),
        _ => {
            return Err(ApiError::BadRequest(
                "give either name, or ra_deg and dec_deg".into(),
            ));
        }
    };
    let profile = state.profile.clone();
    let date = q.date.clone();
    let view = tokio::task::spawn_blocking(move || {
        let config = profile.controller_config()?;
        let v = day_visibility(&profile, source, day)?;
        anyhow::Ok(VisibilityView {
            name,
            ra_deg: source.ra_deg(),
            dec_deg: source.dec_deg(),
            date,
            day_start_utc: v.day_start.to_iso(),
            day_end_utc: v.day_end.to_iso(),
            max_zenith_deg: config.workspace.max_zenith_rad.to_degrees(),
            crossings: v
                .crossings
                .iter()
                .map(|c| match c {
                    Crossing::Rise(t) => CrossingView {
                        kind: "rise",
                        utc: t.to_iso(),
                    },
                    Crossing::Set(t) => CrossingView {
                        kind: "set",
                        utc: t.to_iso(),
                    },
                })
                .collect(),
            intervals: v
                .intervals
                .iter()
                .map(|i| IntervalView {
                    start_utc: i.start.to_iso(),
                    end_utc: i.end.to_iso(),
                    limit_before: i.limit_before,
                    limit_after: i.limit_after,
                })
                .collect(),
        })
    })
    .await
    .map_err(|e| ApiError::Internal(anyhow::anyhow!("visibility: {e}")))?
    .map_err(ApiError::Internal)?;
    Ok(Json(view).into_response())
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(source))
        .routes(routes!(sources))
        .routes(routes!(visibility_of))
}
