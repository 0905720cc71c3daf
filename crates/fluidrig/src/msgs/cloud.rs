//! The fluid as `sensor_msgs/PointCloud2` (issue 6): the message's fields as ROS 2
//! defines them, and the packing of particles into one or more clouds.
//!
//! Layout: little-endian float32 fields `x, y, z` then the selected extras (`speed`,
//! `pressure`, `density`) in that order, packed with no padding (point_step = 4 per
//! field), height 1, width = points, row_step = width * point_step, is_dense (no NaN is
//! ever published: the simulation stops before a non-finite state).
//!
//! A frame with more particles than `max_points` is split into consecutive clouds of at
//! most `max_points` (all with the frame's stamp; a subscriber joins them by stamp), or
//! decimated to `max_points` evenly spaced particles.

pub use fluidrig_sim::snapshot::FluidField as Extra;
use fluidrig_sim::snapshot::FluidSnapshot;

/// `sensor_msgs/PointField` datatype FLOAT32.
pub const FLOAT32: u8 = 7;

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Simulated seconds as a ROS time (rounded to the nanosecond; negative clamps to 0).
    pub fn from_secs(t: f64) -> Time {
        Time::from_nanos((t.max(0.0) * 1e9).round() as u64)
    }
    /// Nanoseconds as a ROS time.
    pub fn from_nanos(ns: u64) -> Time {
        Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }
    /// Back to nanoseconds (a negative time reads 0).
    pub fn nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }
    /// Back to seconds.
    pub fn secs(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `sensor_msgs/PointField`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// `sensor_msgs/PointCloud2`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PointCloud2 {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    /// As one CDR byte sequence (serde's default would write it byte by byte).
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
    pub is_dense: bool,
}

/// What to do with frames larger than `max_points`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Oversize {
    Split,
    Decimate,
}

/// How clouds are built.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudLayout {
    pub extras: Vec<Extra>,
    pub frame_id: String,
    pub max_points: usize,
    pub oversize: Oversize,
}

impl CloudLayout {
    /// The fields of every cloud, in order.
    pub fn fields(&self) -> Vec<PointField> {
        let names = ["x", "y", "z"].into_iter().chain(self.extras.iter().map(|e| e.name()));
        names
            .enumerate()
            .map(|(i, n)| PointField { name: n.to_string(), offset: 4 * i as u32, datatype: FLOAT32, count: 1 })
            .collect()
    }

    /// Bytes per point.
    pub fn point_step(&self) -> usize {
        4 * (3 + self.extras.len())
    }

    /// The clouds of one frame: the fluid of a snapshot taken at simulated time `t`
    /// (captured with [`Self::extras`]; a field it lacks reads NaN, and the cloud is then
    /// not dense).
    pub fn clouds(&self, fluid: &FluidSnapshot, t: f64) -> Vec<PointCloud2> {
        let n = fluid.len();
        let max = self.max_points.max(1);
        let picked: Vec<usize> = if n > max && self.oversize == Oversize::Decimate {
            // Evenly spaced over the (cell-sorted) particles, so the sample covers the fluid.
            (0..max).map(|k| k * n / max).collect()
        } else {
            (0..n).collect()
        };
        let header = Header { stamp: Time::from_secs(t), frame_id: self.frame_id.clone() };
        let fields = self.fields();
        let step = self.point_step();
        let extras: Vec<Option<&[f32]>> = self.extras.iter().map(|&e| fluid.field(e)).collect();
        let dense = extras.iter().all(Option::is_some);
        let mut out = Vec::new();
        for chunk in picked.chunks(max) {
            let mut data = Vec::with_capacity(chunk.len() * step);
            for &i in chunk {
                for c in fluid.x[i] {
                    data.extend_from_slice(&c.to_le_bytes());
                }
                for e in &extras {
                    let v = e.map_or(f32::NAN, |v| v[i]);
                    data.extend_from_slice(&v.to_le_bytes());
                }
            }
            out.push(PointCloud2 {
                header: header.clone(),
                height: 1,
                width: chunk.len() as u32,
                fields: fields.clone(),
                is_bigendian: false,
                point_step: step as u32,
                row_step: (chunk.len() * step) as u32,
                data,
                is_dense: dense,
            });
        }
        if out.is_empty() {
            out.push(PointCloud2 {
                header,
                height: 1,
                width: 0,
                fields,
                is_bigendian: false,
                point_step: step as u32,
                row_step: 0,
                data: Vec::new(),
                is_dense: dense,
            });
        }
        out
    }
}

/// Reads field `name` of every point of `cloud` (the inverse of the packing; what a
/// subscriber does).
pub fn read_field(cloud: &PointCloud2, name: &str) -> Option<Vec<f32>> {
    let f = cloud.fields.iter().find(|f| f.name == name && f.datatype == FLOAT32)?;
    let (step, off) = (cloud.point_step as usize, f.offset as usize);
    (0..cloud.width as usize)
        .map(|p| {
            let b = cloud.data.get(p * step + off..p * step + off + 4)?;
            Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        })
        .collect()
}
