//! ROS time: the wall clock, or `/clock` when `/use_sim_time` is set (so
//! `rosbag play --clock` drives the node).

use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

/// The node's clock; clones share the simulated time.
#[derive(Clone, Debug)]
pub struct RosClock {
    sim: Option<Arc<Mutex<Option<f64>>>>,
}

impl RosClock {
    pub fn wall() -> RosClock {
        RosClock { sim: None }
    }

    /// A clock that stands still until [`RosClock::set`] is called from
    /// `/clock` messages.
    pub fn simulated() -> RosClock {
        RosClock {
            sim: Some(Arc::new(Mutex::new(None))),
        }
    }

    pub fn is_simulated(&self) -> bool {
        self.sim.is_some()
    }

    /// The latest simulated time (from `/clock`).
    pub fn set(&self, t_s: f64) {
        if let Some(s) = &self.sim {
            *s.lock().unwrap_or_else(|p| p.into_inner()) = Some(t_s);
        }
    }

    /// Now in seconds: wall time, or the last `/clock` (None before the
    /// first one arrives, as ROS's time is zero then).
    pub fn now_s(&self) -> Option<f64> {
        match &self.sim {
            None => Some(
                SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64()),
            ),
            Some(s) => *s.lock().unwrap_or_else(|p| p.into_inner()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_time_follows_clock_messages_only() {
        let c = RosClock::simulated();
        assert_eq!(c.now_s(), None);
        c.clone().set(12.5);
        assert_eq!(c.now_s(), Some(12.5));
        assert!(RosClock::wall().now_s().unwrap() > 1.0e9);
    }
}
