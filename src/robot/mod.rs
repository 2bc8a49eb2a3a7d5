//! The simulated robots: the Khepera I of the paper's Sec. 4 (body, IR
//! sensors and their profile, differential drive, odometry, Braitenberg
//! avoidance) and the sonar robot of its Sec. 3 (Table 1).
//!
//! Files in dependency order: [`khepera`] → [`sonar`] (which places its
//! robot with the Khepera's pose type).

pub mod khepera;
pub mod sonar;
