//! `trajectory.csv`: one row per agent per observed step,
//! `t,agent,group,x,y,heading,v,omega`, written as the run goes.
//!
//! Units: s, m, rad, m/s, rad/s; precision [`PRECISION`](super::PRECISION)
//! (positions 0.1 mm, heading 1 mrad, v 0.1 mm/s, ω 1 mrad/s).

use super::{PRECISION, push_fixed};
use crate::sim::Simulation;
use std::io::{self, Write};

/// The CSV header line (without the newline).
pub const HEADER: &str = "t,agent,group,x,y,heading,v,omega";

/// Writes `trajectory.csv` rows to `W` as the simulation is observed.
pub struct TrajectoryWriter<W: Write> {
    out: W,
    line: String,
    group_of: Vec<u32>,
}

impl<W: Write> TrajectoryWriter<W> {
    /// A writer for `sim`'s agents (their groups from `sim.groups()`);
    /// writes the header line.
    pub fn new(mut out: W, sim: &Simulation) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        let mut group_of = vec![0u32; sim.poses().len()];
        for (gi, g) in sim.groups().iter().enumerate() {
            for a in g.agents.clone() {
                if let Some(slot) = group_of.get_mut(a) {
                    *slot = gi as u32;
                }
            }
        }
        Ok(Self {
            out,
            line: String::with_capacity(64),
            group_of,
        })
    }

    /// Writes one row per agent for the simulation's current state.
    pub fn write_step(&mut self, sim: &Simulation) -> io::Result<()> {
        let p = PRECISION;
        let mut t = String::new();
        push_fixed(&mut t, sim.time(), p.time, "");
        for (i, ((pose, &v), &om)) in sim
            .poses()
            .iter()
            .zip(sim.speeds())
            .zip(sim.turn_rates())
            .enumerate()
        {
            let l = &mut self.line;
            l.clear();
            l.push_str(&t);
            l.push(',');
            l.push_str(itoa(i as u64).as_str());
            l.push(',');
            l.push_str(itoa(self.group_of.get(i).copied().unwrap_or(0) as u64).as_str());
            for (x, d) in [
                (pose.p.x, p.position),
                (pose.p.y, p.position),
                (pose.theta, p.angle),
                (v, p.speed),
                (om, p.turn_rate),
            ] {
                l.push(',');
                push_fixed(l, x, d, "");
            }
            l.push('\n');
            self.out.write_all(l.as_bytes())?;
        }
        Ok(())
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Decimal text of `n` on the stack.
fn itoa(n: u64) -> Digits {
    let mut d = Digits {
        buf: [0; 20],
        start: 20,
    };
    let mut n = n;
    loop {
        d.start -= 1;
        d.buf[d.start] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    d
}

struct Digits {
    buf: [u8; 20],
    start: usize,
}

impl Digits {
    fn as_str(&self) -> &str {
        // Only ASCII digits are written.
        std::str::from_utf8(&self.buf[self.start..]).unwrap_or("0")
    }
}
