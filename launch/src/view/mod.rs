//! The 3D replay viewer: one self-contained HTML page (WebGL 2, instanced
//! cubes, plain JavaScript written for Trellis; nothing is fetched when it
//! is opened) with the replayed trace inlined.

pub mod data;

/// The page, with `__TRELLIS_DATA__` where the data goes.
pub const PAGE: &str = include_str!("page.html");

/// The page for `data`.
pub fn page(data: &data::ViewData) -> String {
    // `</` cannot end the script element when escaped this way.
    let json = serde_json::to_string(data).expect("view data serialise").replace("</", "<\\/");
    PAGE.replacen("__TRELLIS_DATA__", &json, 1)
}
