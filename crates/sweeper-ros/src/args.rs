//! The ROS 1 command-line conventions a node started by `rosrun` or
//! `roslaunch` receives: remappings `from:=to`, special keys `__name:=`,
//! `__ns:=`, `__master:=`, `__ip:=`, `__hostname:=` (and `__log:=`, which
//! roslaunch passes and a node may ignore), and private parameters
//! `_key:=value`; plus the environment (`ROS_MASTER_URI`,
//! `ROS_NAMESPACE`). Names resolve as ROS's graph-resource-name rules say
//! (wiki.ros.org/Names): `/global`, `relative` (in the node's namespace) and
//! `~private` (under the node's name), then through the remappings.

use crate::error::RosError;
use crate::params::ParamValue;

/// The default master when `ROS_MASTER_URI` is unset (ROS's own default).
pub const DEFAULT_MASTER_URI: &str = "http://localhost:11311";

/// A node's identity and the arguments it was started with.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeArgs {
    /// The node's global name, e.g. `/slam_gmapping`.
    pub name: String,
    /// The node's namespace (`/` at the root), without a trailing slash
    /// unless it is the root.
    pub namespace: String,
    pub master_uri: String,
    /// Remappings, both sides resolved to global names.
    pub remaps: Vec<(String, String)>,
    /// Private parameters given as `_key:=value` (they override the
    /// parameter server's).
    pub params: Vec<(String, ParamValue)>,
    /// `__ip:=` / `__hostname:=`, which stand for `ROS_IP` / `ROS_HOSTNAME`.
    pub ip: Option<String>,
    pub hostname: Option<String>,
}

fn is_valid_base(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic())
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn is_valid_name(s: &str) -> bool {
    let body = s
        .strip_prefix('/')
        .or_else(|| s.strip_prefix('~'))
        .unwrap_or(s);
    body.is_empty() || body.split('/').all(is_valid_base)
}

fn join(ns: &str, rel: &str) -> String {
    if ns == "/" {
        format!("/{rel}")
    } else {
        format!("{ns}/{rel}")
    }
}

fn clean_namespace(ns: &str) -> String {
    let ns = ns.trim_end_matches('/');
    if ns.is_empty() {
        "/".into()
    } else if ns.starts_with('/') {
        ns.into()
    } else {
        format!("/{ns}")
    }
}

impl NodeArgs {
    /// Parses `args` (what follows the subcommand) for a node whose name is
    /// `default_name` unless `__name:=` says otherwise. `env` reads an
    /// environment variable (`std::env::var` in the binary).
    pub fn parse(
        default_name: &str,
        args: &[String],
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<NodeArgs, RosError> {
        let mut name = default_name.to_string();
        let mut namespace = clean_namespace(&env("ROS_NAMESPACE").unwrap_or_default());
        let mut master_uri = env("ROS_MASTER_URI")
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| DEFAULT_MASTER_URI.into());
        let mut raw_remaps = Vec::new();
        let mut params = Vec::new();
        let (mut ip, mut hostname) = (None, None);
        for a in args {
            let Some((k, v)) = a.split_once(":=") else {
                return Err(RosError::Args(format!(
                    "{a:?}: not a ROS argument (expected from:=to, __name:=NAME or _param:=value)"
                )));
            };
            match k {
                "__name" => name = v.to_string(),
                "__ns" => namespace = clean_namespace(v),
                "__master" => master_uri = v.to_string(),
                "__ip" => ip = Some(v.to_string()),
                "__hostname" => hostname = Some(v.to_string()),
                "__log" => {}
                _ if k.starts_with("__") => {
                    return Err(RosError::Args(format!("{a:?}: unknown special key {k}")))
                }
                _ if k.starts_with('_') => params.push((k[1..].to_string(), ParamValue::parse(v))),
                _ => {
                    if !is_valid_name(k) || !is_valid_name(v) {
                        return Err(RosError::Args(format!(
                            "{a:?}: a remapping needs two valid ROS names"
                        )));
                    }
                    raw_remaps.push((k.to_string(), v.to_string()));
                }
            }
        }
        if !is_valid_base(&name) {
            return Err(RosError::Args(format!(
                "{name:?}: not a valid node name (a letter, then letters, digits or _)"
            )));
        }
        let mut out = NodeArgs {
            name: join(&namespace, &name),
            namespace,
            master_uri,
            remaps: Vec::new(),
            params,
            ip,
            hostname,
        };
        out.remaps = raw_remaps
            .iter()
            .map(|(f, t)| (out.resolve_unmapped(f), out.resolve_unmapped(t)))
            .collect();
        Ok(out)
    }

    /// A name resolved to a global one, before remapping.
    fn resolve_unmapped(&self, name: &str) -> String {
        if let Some(g) = name.strip_prefix('/') {
            format!("/{g}")
        } else if let Some(p) = name.strip_prefix('~') {
            join(&self.name, p.trim_start_matches('/'))
        } else if name.is_empty() {
            self.namespace.clone()
        } else {
            join(&self.namespace, name)
        }
    }

    /// `name` (global, relative or `~private`) resolved to the global name
    /// the node uses, remappings applied.
    pub fn resolve(&self, name: &str) -> String {
        let g = self.resolve_unmapped(name);
        self.remaps
            .iter()
            .find(|(f, _)| *f == g)
            .map_or(g, |(_, t)| t.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str], ns: Option<&str>) -> Result<NodeArgs, RosError> {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        NodeArgs::parse("slam_gmapping", &args, |k| match k {
            "ROS_NAMESPACE" => ns.map(String::from),
            _ => None,
        })
    }

    #[test]
    fn names_resolve_as_ros_does() {
        let a = parse(&[], None).unwrap();
        assert_eq!(a.name, "/slam_gmapping");
        assert_eq!(a.master_uri, DEFAULT_MASTER_URI);
        assert_eq!(a.resolve("scan"), "/scan");
        assert_eq!(a.resolve("/tf"), "/tf");
        assert_eq!(a.resolve("~entropy"), "/slam_gmapping/entropy");
        let a = parse(&["__ns:=robot1"], None).unwrap();
        assert_eq!(a.name, "/robot1/slam_gmapping");
        assert_eq!(a.resolve("scan"), "/robot1/scan");
        assert_eq!(a.resolve("/clock"), "/clock");
        let a = parse(&[], Some("/r2/")).unwrap();
        assert_eq!(a.resolve("map"), "/r2/map");
    }

    #[test]
    fn remaps_names_and_private_parameters() {
        let a = parse(
            &[
                "scan:=/base_scan",
                "__name:=gm",
                "_particles:=30",
                "_base_frame:=base_footprint",
                "__log:=/tmp/x.log",
                "__master:=http://127.0.0.1:11411",
            ],
            None,
        )
        .unwrap();
        assert_eq!(a.name, "/gm");
        assert_eq!(a.resolve("scan"), "/base_scan");
        assert_eq!(a.resolve("map"), "/map");
        assert_eq!(a.master_uri, "http://127.0.0.1:11411");
        assert_eq!(
            a.params,
            vec![
                ("particles".to_string(), ParamValue::Int(30)),
                (
                    "base_frame".to_string(),
                    ParamValue::Str("base_footprint".into())
                ),
            ]
        );
    }

    #[test]
    fn bad_arguments_are_refused_with_the_argument_named() {
        for bad in ["--particles", "__bogus:=1", "sc an:=x", "__name:=9x"] {
            let e = parse(&[bad], None).unwrap_err().to_string();
            assert!(
                e.contains(bad.split(":=").last().unwrap()) || e.contains(bad),
                "{e}"
            );
        }
    }
}
