//! The site's known static obstacles, from a JSON file: the perception front drops the returns
//! they explain, and they reach the daemon as static obstacles with every set.
//!
//! ```json
//! { "frame_id": "map", "polygons": [ [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]] ] }
//! ```
//!
//! ROS sites keep maps as occupancy grids; turning one into convex polygons is a tool of its own
//! and not the bridge's job (costmap_converter does it, then publish its output on the obstacle
//! topic).

use std::path::{Path, PathBuf};

use cldnav_schema::capacity::MAX_OBSTACLES;
use serde::Deserialize;
use thiserror::Error;

/// The file's content.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// The frame its polygons are in: the bridge's fixed frame.
    pub frame_id: String,
    /// Convex polygons, counter-clockwise or clockwise, at most 16 vertices each.
    pub polygons: Vec<Vec<[f64; 2]>>,
}

/// Why a map file is refused.
#[derive(Debug, Error)]
pub enum MapFileError {
    /// It cannot be read.
    #[error("cannot read map file {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// It is not the JSON above.
    #[error("map file {path} is not a map (`{{\"frame_id\": ..., \"polygons\": [[[x, y], ...], ...]}}`)")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// Its frame is not the bridge's.
    #[error("map file {path} is in frame `{got}`, the bridge works in `{want}`")]
    Frame {
        /// The file.
        path: PathBuf,
        /// Its frame.
        got: String,
        /// The bridge's.
        want: String,
    },
    /// A polygon is one the daemon would refuse, or there are more than the wire holds.
    #[error("map file {path}: {what}")]
    Polygon {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// Reads and checks the map at `path` for a bridge working in `frame`.
pub fn load(path: &Path, frame: &str) -> Result<MapFile, MapFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| MapFileError::Read { path: path.into(), source })?;
    let map: MapFile =
        serde_json::from_str(&text).map_err(|source| MapFileError::Parse { path: path.into(), source })?;
    if map.frame_id != frame {
        return Err(MapFileError::Frame { path: path.into(), got: map.frame_id, want: frame.into() });
    }
    let polygon_error = |what: String| MapFileError::Polygon { path: path.into(), what };
    if map.polygons.len() > MAX_OBSTACLES {
        return Err(polygon_error(format!("{} polygons, the wire holds {MAX_OBSTACLES}", map.polygons.len())));
    }
    for (i, p) in map.polygons.iter().enumerate() {
        if let Err(e) = cldnav_schema::validate::check_convex(p) {
            return Err(polygon_error(format!("polygon {i}: {e}")));
        }
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("cldnav-bridge-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_map_loads_and_broken_ones_say_why() {
        let good = write("good.json", r#"{"frame_id": "map", "polygons": [[[0,0],[1,0],[1,1]]]}"#);
        assert_eq!(load(&good, "map").unwrap().polygons.len(), 1);
        assert!(matches!(load(&good, "odom"), Err(MapFileError::Frame { .. })));
        assert!(matches!(load(&write("x.json", "{"), "map"), Err(MapFileError::Parse { .. })));
        assert!(matches!(load(Path::new("/nonexistent/map.json"), "map"), Err(MapFileError::Read { .. })));
        let bent = write("bent.json", r#"{"frame_id": "map", "polygons": [[[0,0],[2,0],[1,0.2],[2,2],[0,2]]]}"#);
        let e = load(&bent, "map").unwrap_err();
        assert!(matches!(e, MapFileError::Polygon { .. }) && e.to_string().contains("polygon 0"), "{e}");
    }
}
