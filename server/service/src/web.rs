//! The dashboard at `/`: the files of `web/dist` (built by `make web`), served as they
//! are. When they are missing, `/` says how to build them instead of a bare 404, and
//! the API goes on working.

use std::path::{Path, PathBuf};

use axum::Router;
use axum::http::StatusCode;
use axum::response::Html;
use tower_http::services::ServeDir;

/// The built dashboard's directory.
pub struct Dashboard {
    dir: PathBuf,
}

impl Dashboard {
    /// The dashboard in `dir` (the output of the web build).
    pub fn new(dir: &Path) -> Self {
        Dashboard {
            dir: dir.to_path_buf(),
        }
    }

    /// Whether the build's entry page is there.
    pub fn is_built(&self) -> bool {
        self.dir.join("index.html").is_file()
    }

    /// Routes for everything outside `/api/v1` and `/metrics`.
    pub fn router(&self) -> Router {
        if self.is_built() {
            Router::new().fallback_service(ServeDir::new(&self.dir))
        } else {
            let page = not_built_page(&self.dir);
            Router::new().fallback(move || {
                let page = page.clone();
                async move { (StatusCode::NOT_FOUND, Html(page)) }
            })
        }
    }
}

fn not_built_page(dir: &Path) -> String {
    format!(
        "<!doctype html><meta charset=utf-8><title>feedtrack</title>\
         <h1>feedtrack</h1><p>The dashboard is not built: no <code>{}</code>.\
         Run <code>make web</code> (or <code>make run</code>), or pass <code>--web-dir</code>.\
         The API is at <a href=/api/v1/openapi.json>/api/v1</a>.</p>",
        dir.join("index.html").display()
    )
}
