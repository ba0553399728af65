//! Where mesh URIs point: `package://NAME/...` through a caller's map and the ROS search
//! paths, `file://...`, and paths relative to the description file.

use crate::error::CollisionError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Package names and the folders they live in, for `package://NAME/...` URIs.
///
/// A name missing from the map is looked up, unless [`PackageMap::without_env`] turned that
/// off, the way ROS does: in each folder of `ROS_PACKAGE_PATH` (the folder itself when it
/// is named `NAME`, else a sub-folder `NAME` up to three levels down) and in
/// `PREFIX/share/NAME` for each prefix of `AMENT_PREFIX_PATH`.
///
/// ```
/// use reach_collision::PackageMap;
/// let map = PackageMap::new().with("panda_description", "/opt/robots/panda");
/// assert_eq!(map.find("panda_description").unwrap(), std::path::Path::new("/opt/robots/panda"));
/// assert!(map.without_env().find("no_such_package_anywhere").is_none());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PackageMap {
    packages: BTreeMap<String, PathBuf>,
    search_env: bool,
}

impl Default for PackageMap {
    fn default() -> Self {
        PackageMap {
            packages: BTreeMap::new(),
            search_env: true,
        }
    }
}

impl PackageMap {
    /// An empty map that falls back to `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    ///
    /// ```
    /// assert!(reach_collision::PackageMap::new().get("anything").is_none());
    /// ```
    pub fn new() -> PackageMap {
        PackageMap::default()
    }

    /// Adds (or replaces) package `name` at `folder`.
    ///
    /// ```
    /// let map = reach_collision::PackageMap::new().with("meshes", "robots/panda/meshes");
    /// assert!(map.get("meshes").is_some());
    /// ```
    pub fn with(mut self, name: &str, folder: impl Into<PathBuf>) -> PackageMap {
        self.insert(name, folder);
        self
    }

    /// Adds (or replaces) package `name` at `folder`.
    ///
    /// ```
    /// let mut map = reach_collision::PackageMap::new();
    /// map.insert("ur_description", "/tmp/ur");
    /// assert_eq!(map.get("ur_description").unwrap(), std::path::Path::new("/tmp/ur"));
    /// ```
    pub fn insert(&mut self, name: &str, folder: impl Into<PathBuf>) {
        self.packages.insert(name.to_owned(), folder.into());
    }

    /// The same map without the environment fallback: only the names given resolve.
    ///
    /// ```
    /// let map = reach_collision::PackageMap::new().without_env();
    /// assert!(map.find("rosbash_or_anything").is_none());
    /// ```
    pub fn without_env(mut self) -> PackageMap {
        self.search_env = false;
        self
    }

    /// The folder given for `name`, without looking at the environment.
    ///
    /// ```
    /// let map = reach_collision::PackageMap::new().with("a", "/a");
    /// assert!(map.get("a").is_some() && map.get("b").is_none());
    /// ```
    pub fn get(&self, name: &str) -> Option<&Path> {
        self.packages.get(name).map(PathBuf::as_path)
    }

    /// The folder of package `name`: the map's entry, else (unless turned off) the first
    /// match on `ROS_PACKAGE_PATH`, then on `AMENT_PREFIX_PATH`.
    ///
    /// ```
    /// let map = reach_collision::PackageMap::new().with("a", "/a");
    /// assert_eq!(map.find("a").unwrap(), std::path::Path::new("/a"));
    /// ```
    pub fn find(&self, name: &str) -> Option<PathBuf> {
        if let Some(folder) = self.get(name) {
            return Some(folder.to_owned());
        }
        if !self.search_env || name.is_empty() {
            return None;
        }
        let ros = std::env::var_os("ROS_PACKAGE_PATH").unwrap_or_default();
        let from_ros = std::env::split_paths(&ros).find_map(|root| find_in(&root, name, 3));
        from_ros.or_else(|| {
            let ament = std::env::var_os("AMENT_PREFIX_PATH").unwrap_or_default();
            std::env::split_paths(&ament)
                .map(|prefix| prefix.join("share").join(name))
                .find(|folder| folder.is_dir())
        })
    }
}

/// `root` itself when it is named `name`, else a folder `name` at most `depth` levels below.
fn find_in(root: &Path, name: &str, depth: usize) -> Option<PathBuf> {
    if root.file_name().is_some_and(|n| n == name) && root.is_dir() {
        return Some(root.to_owned());
    }
    let direct = root.join(name);
    if direct.is_dir() {
        return Some(direct);
    }
    if depth == 0 {
        return None;
    }
    let mut children: Vec<PathBuf> = std::fs::read_dir(root)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    children.sort();
    children.iter().find_map(|c| find_in(c, name, depth - 1))
}

/// The file a link's mesh URI names. `base` is the folder of the description file, for
/// relative paths (`None`: the working directory).
pub(crate) fn resolve(
    uri: &str,
    base: Option<&Path>,
    packages: &PackageMap,
    link: &str,
) -> Result<PathBuf, CollisionError> {
    let relative = |p: &str| match base {
        Some(dir) if Path::new(p).is_relative() => dir.join(p),
        _ => PathBuf::from(p),
    };
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let folder = packages
            .find(package)
            .ok_or_else(|| CollisionError::UnknownPackage {
                link: link.to_owned(),
                uri: uri.to_owned(),
                package: package.to_owned(),
            })?;
        return Ok(folder.join(inside));
    }
    if let Some(path) = uri.strip_prefix("file://") {
        return Ok(relative(path));
    }
    if uri.contains("://") {
        return Err(CollisionError::UnsupportedUri {
            link: link.to_owned(),
            uri: uri.to_owned(),
        });
    }
    Ok(relative(uri))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_resolve_by_scheme() {
        let map = PackageMap::new().with("pkg", "/p").without_env();
        let base = Some(Path::new("/robot"));
        let r = |u| resolve(u, base, &map, "l");
        assert_eq!(r("package://pkg/m/a.stl").unwrap(), Path::new("/p/m/a.stl"));
        assert_eq!(r("file:///abs/a.stl").unwrap(), Path::new("/abs/a.stl"));
        assert_eq!(
            r("file://rel/a.stl").unwrap(),
            Path::new("/robot/rel/a.stl")
        );
        assert_eq!(r("meshes/a.stl").unwrap(), Path::new("/robot/meshes/a.stl"));
        assert_eq!(r("/abs/b.stl").unwrap(), Path::new("/abs/b.stl"));
        assert!(matches!(
            r("package://other/a.stl"),
            Err(CollisionError::UnknownPackage { package, .. }) if package == "other"
        ));
        assert!(matches!(
            r("http://host/a.stl"),
            Err(CollisionError::UnsupportedUri { .. })
        ));
    }

    #[test]
    fn ros_folders_are_searched_below_the_root() {
        let root = std::env::temp_dir().join(format!("reach_pkg_{}", std::process::id()));
        let deep = root.join("stack").join("my_robot_description");
        std::fs::create_dir_all(&deep).unwrap();
        assert_eq!(
            find_in(&root, "my_robot_description", 3),
            Some(deep.clone())
        );
        assert_eq!(
            find_in(&deep, "my_robot_description", 0),
            Some(deep.clone())
        );
        assert_eq!(find_in(&root, "missing", 3), None);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
