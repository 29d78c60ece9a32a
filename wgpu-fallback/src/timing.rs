//! Device time of a render: timestamp queries around every compute pass where the adapter
//! has TIMESTAMP_QUERY, else wall time around each submit + wait (which also counts the
//! submission and the driver's overhead, so it is an upper bound).

use std::time::Duration;

use crate::device::Gpu;
use crate::error::WgpuError;
use crate::mapping::Mapping;

/// Pairs of queries (begin, end of one pass) per query set; a full set is resolved and
/// read at the next submission, so any number of passes can be timed.
const PAIRS: u32 = 512;

pub struct Timer {
    queries: Option<Queries>,
    total: Duration,
    /// Per stage (pass label), in first-seen order: timestamps only.
    stages: Vec<(&'static str, Duration)>,
}

struct Queries {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    used: u32,
    /// The label of each pair's pass.
    labels: Vec<&'static str>,
    period_ns: f64,
}

impl Timer {
    pub fn new(gpu: &Gpu) -> Result<Timer, WgpuError> {
        let queries = if gpu.timestamps {
            let bytes = PAIRS as u64 * 2 * 8;
            Some(Queries {
                set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("stage timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: PAIRS * 2,
                }),
                resolve: gpu.buffer(
                    "timestamp resolve",
                    bytes,
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                )?,
                read: gpu.buffer(
                    "timestamp readback",
                    bytes,
                    wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                )?,
                used: 0,
                labels: Vec::with_capacity(PAIRS as usize),
                period_ns: gpu.queue.get_timestamp_period() as f64,
            })
        } else {
            None
        };
        Ok(Timer {
            queries,
            total: Duration::ZERO,
            stages: Vec::new(),
        })
    }

    /// What the figures measure.
    pub fn source(&self) -> &'static str {
        if self.queries.is_some() {
            "timestamp queries"
        } else {
            "wall time around submit + wait"
        }
    }

    pub fn reset(&mut self) {
        self.total = Duration::ZERO;
        self.stages.clear();
    }

    /// Device time per stage since the last reset (empty without timestamp queries).
    pub fn stages(&self) -> &[(&'static str, Duration)] {
        &self.stages
    }

    pub fn total(&self) -> Duration {
        self.total
    }

    /// Whether the query set is full (the caller submits before the next pass).
    pub fn full(&self) -> bool {
        self.queries.as_ref().is_some_and(|q| q.used == PAIRS)
    }

    /// The timestamp writes of the next pass (None without timestamps).
    pub fn next_pass(
        &mut self,
        label: &'static str,
    ) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let q = self.queries.as_mut()?;
        let i = q.used;
        q.used += 1;
        q.labels.push(label);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &q.set,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    /// Adds the resolve of this submission's queries to `encoder`.
    pub fn before_submit(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(q) = &self.queries {
            if q.used > 0 {
                encoder.resolve_query_set(&q.set, 0..2 * q.used, &q.resolve, 0);
                encoder.copy_buffer_to_buffer(&q.resolve, 0, &q.read, 0, 2 * 8 * q.used as u64);
            }
        }
    }

    /// Once the submission is made: asks for the map of its timestamps (None when it
    /// timed no pass, or without timestamp queries).
    pub fn request_map(&self) -> Option<Mapping<'_>> {
        let q = self.queries.as_ref().filter(|q| q.used > 0)?;
        Some(Mapping::request(
            &q.read,
            2 * 8 * q.used as u64,
            "timestamp readback",
        ))
    }

    /// After the submission finished: adds its pass times (`ticks`, read from
    /// [`Timer::request_map`]'s map) or, without timestamp queries, `wall` to the total.
    pub fn record(&mut self, ticks: Option<&[u64]>, wall: Duration) {
        let Some(q) = &mut self.queries else {
            self.total += wall;
            return;
        };
        let Some(ticks) = ticks else {
            return;
        };
        for (pair, label) in ticks.chunks_exact(2).zip(&q.labels) {
            let d =
                Duration::from_nanos((pair[1].saturating_sub(pair[0]) as f64 * q.period_ns) as u64);
            self.total += d;
            match self.stages.iter_mut().find(|(l, _)| l == label) {
                Some((_, t)) => *t += d,
                None => self.stages.push((label, d)),
            }
        }
        q.used = 0;
        q.labels.clear();
    }
}
