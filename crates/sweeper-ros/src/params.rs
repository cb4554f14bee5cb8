//! The ROS parameter server: the master's `getParam` over XML-RPC
//! (wiki.ros.org/ROS/Parameter Server API), and the typed values a node
//! reads from it or from `_key:=value` on its command line.

use std::collections::BTreeMap;

use serde_xmlrpc::Value;

use crate::error::RosError;

/// A scalar parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Int(i64),
    Double(f64),
    Str(String),
}

impl ParamValue {
    /// A command-line value typed as rosparam's YAML would type it:
    /// `true`/`false`, an integer, a float, or else a string.
    pub fn parse(s: &str) -> ParamValue {
        match s {
            "true" | "True" => return ParamValue::Bool(true),
            "false" | "False" => return ParamValue::Bool(false),
            _ => {}
        }
        if let Ok(i) = s.parse::<i64>() {
            ParamValue::Int(i)
        } else if let Ok(f) = s.parse::<f64>() {
            ParamValue::Double(f)
        } else {
            ParamValue::Str(s.trim_matches(|c| c == '"' || c == '\'').to_string())
        }
    }

    fn from_xmlrpc(v: &Value) -> Option<ParamValue> {
        Some(match v {
            Value::Bool(b) => ParamValue::Bool(*b),
            Value::Int(i) => ParamValue::Int(i64::from(*i)),
            Value::Int64(i) => ParamValue::Int(*i),
            Value::Double(d) => ParamValue::Double(*d),
            Value::String(s) => ParamValue::Str(s.clone()),
            _ => return None,
        })
    }

    /// The value as a number (integers widen).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Int(i) => Some(*i as f64),
            ParamValue::Double(d) => Some(*d),
            _ => None,
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            ParamValue::Str(s) => Some(s),
            _ => None,
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d}"),
            ParamValue::Str(s) => write!(f, "{s}"),
        }
    }
}

/// A node's parameters: the private namespace from the server, overlaid
/// with the command line's `_key:=value`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    pub private: BTreeMap<String, ParamValue>,
    /// `/use_sim_time`.
    pub use_sim_time: bool,
}

impl Params {
    /// A number parameter, or `default` when it is not set.
    pub fn f64_or(&self, key: &str, default: f64) -> Result<f64, RosError> {
        match self.private.get(key) {
            None => Ok(default),
            Some(v) => v.as_f64().ok_or_else(|| RosError::Param {
                name: format!("~{key}"),
                problem: format!("expected a number, got {v}"),
            }),
        }
    }

    /// A string parameter, or `default` when it is not set.
    pub fn str_or(&self, key: &str, default: &str) -> Result<String, RosError> {
        match self.private.get(key) {
            None => Ok(default.to_string()),
            Some(ParamValue::Str(s)) => Ok(s.clone()),
            Some(v) => Err(RosError::Param {
                name: format!("~{key}"),
                problem: format!("expected a string, got {v}"),
            }),
        }
    }
}

impl Params {
    /// Private parameters from `(key, value)` pairs (no `/use_sim_time`).
    pub fn from_pairs(kv: &[(&str, ParamValue)]) -> Params {
        Params {
            private: kv.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
            use_sim_time: false,
        }
    }

    /// A whole-number parameter ≥ `min`, or `default` when it is not set.
    pub fn int_or(&self, key: &str, default: i64, min: i64) -> Result<i64, RosError> {
        match self.private.get(key) {
            None => Ok(default),
            Some(ParamValue::Int(i)) if *i >= min => Ok(*i),
            Some(v) => Err(RosError::Param {
                name: format!("~{key}"),
                problem: format!("expected a whole number ≥ {min}, got {v}"),
            }),
        }
    }

    /// A true/false parameter, or `default` when it is not set.
    pub fn bool_or(&self, key: &str, default: bool) -> Result<bool, RosError> {
        match self.private.get(key) {
            None => Ok(default),
            Some(ParamValue::Bool(b)) => Ok(*b),
            Some(v) => Err(RosError::Param {
                name: format!("~{key}"),
                problem: format!("expected true or false, got {v}"),
            }),
        }
    }

    /// A finite number parameter ≥ 0, or `default` when it is not set.
    pub fn non_negative_or(&self, key: &str, default: f64) -> Result<f64, RosError> {
        let v = self.f64_or(key, default)?;
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(RosError::Param {
                name: format!("~{key}"),
                problem: format!("expected a number ≥ 0, got {v}"),
            })
        }
    }

    /// The keys set that are not in `known` (to warn about: a misspelt
    /// parameter is otherwise silently the default).
    pub fn unknown_keys<'a>(&'a self, known: &'a [&str]) -> impl Iterator<Item = &'a str> + 'a {
        self.private
            .keys()
            .map(String::as_str)
            .filter(move |k| !known.contains(k))
    }
}

/// A client for the master's parameter API.
pub struct ParamClient {
    http: reqwest::Client,
    master_uri: String,
    caller_id: String,
}

impl ParamClient {
    pub fn new(master_uri: &str, caller_id: &str) -> ParamClient {
        ParamClient {
            http: reqwest::Client::new(),
            master_uri: master_uri.to_string(),
            caller_id: caller_id.to_string(),
        }
    }

    fn master_err(&self, problem: impl std::fmt::Display) -> RosError {
        RosError::Master {
            uri: self.master_uri.clone(),
            problem: problem.to_string(),
        }
    }

    /// `getParam(key)`: the value, or None when the key is not set.
    pub async fn get(&self, key: &str) -> Result<Option<Value>, RosError> {
        let body = serde_xmlrpc::request_to_string(
            "getParam",
            vec![self.caller_id.clone().into(), key.to_string().into()],
        )
        .map_err(|e| self.master_err(e))?;
        let text = self
            .http
            .post(&self.master_uri)
            .body(body)
            .send()
            .await
            .map_err(|e| self.master_err(e))?
            .text()
            .await
            .map_err(|e| self.master_err(e))?;
        let (code, _msg, value): (i32, String, Value) =
            serde_xmlrpc::response_from_str(&text).map_err(|e| self.master_err(e))?;
        Ok((code == 1).then_some(value))
    }

    /// The node's parameters: everything under its private namespace
    /// `node_name` (one level; nested dictionaries are skipped with a
    /// warning), `/use_sim_time`, then `overrides` on top.
    pub async fn node_params(
        &self,
        node_name: &str,
        overrides: &[(String, ParamValue)],
    ) -> Result<Params, RosError> {
        let mut out = Params::default();
        if let Some(Value::Struct(m)) = self.get(node_name).await? {
            for (k, v) in &m {
                match ParamValue::from_xmlrpc(v) {
                    Some(p) => {
                        out.private.insert(k.clone(), p);
                    }
                    None => {
                        eprintln!("warning: parameter {node_name}/{k} is not a scalar; ignored")
                    }
                }
            }
        }
        if let Some(v) = self.get("/use_sim_time").await? {
            out.use_sim_time = matches!(ParamValue::from_xmlrpc(&v), Some(ParamValue::Bool(true)));
        }
        for (k, v) in overrides {
            out.private.insert(k.clone(), v.clone());
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_values_are_typed_like_rosparam() {
        assert_eq!(ParamValue::parse("30"), ParamValue::Int(30));
        assert_eq!(ParamValue::parse("0.05"), ParamValue::Double(0.05));
        assert_eq!(ParamValue::parse("true"), ParamValue::Bool(true));
        assert_eq!(ParamValue::parse("odom"), ParamValue::Str("odom".into()));
        assert_eq!(ParamValue::parse("'map'"), ParamValue::Str("map".into()));
        assert_eq!(ParamValue::Int(3).as_f64(), Some(3.0));
    }

    #[test]
    fn a_wrong_type_names_the_parameter() {
        let mut p = Params::default();
        p.private
            .insert("delta".into(), ParamValue::Str("fine".into()));
        let e = p.f64_or("delta", 0.05).unwrap_err().to_string();
        assert!(e.contains("~delta") && e.contains("fine"), "{e}");
        assert_eq!(p.f64_or("maxUrange", 80.0).unwrap(), 80.0);
    }
}
