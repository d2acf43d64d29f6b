//! The wire layout, described from the Rust types themselves: every wire type's size,
//! alignment, iceoryx2 type name and fields (offsets by `core::mem::offset_of!`, element types
//! inferred from the fields), the status, control and scheme codes, the capacities, the event
//! ids and every service's settings as iceoryx2 records them.
//!
//! This is the one description that `cldnav schema layout --json` prints and that
//! [`c_header`] renders as `schema/include/cldnav.h`; the Python client's mirrors are checked
//! against the JSON. Listing a wire type's fields is exhaustive by construction: each listing
//! destructures the struct without `..`, so a field added to a wire type and not listed here
//! does not compile.
//!
//! The service settings are read back in `service_settings`, the header rendered in `header`;
//! both are re-exported here.

use std::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::*;

use crate::capacity::{MAX_COORDINATE, MAX_HORIZON, MAX_OBSTACLES, MAX_SENSORS, MAX_VERTICES, MAX_WAYPOINTS, TEXT_LEN};
use crate::services::{MAX_CLIENTS, WAKE_CONTROL, WAKE_OBSTACLES, WAKE_STATE};
use crate::{
    ControlKind, ControlRequest, ControlResponse, MotionWire, ObjectiveWire, ObstacleSample, PlanSample,
    PlanStatusCode, PolygonWire, ProgressCode, SchemeCode, StateSample, WeightsWire,
};

mod header;
mod service_settings;

pub use header::c_header;
pub use service_settings::{service_layouts, LayoutError, Pattern, ServiceLayout};

/// A scalar element of a wire field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    /// `u8`.
    U8,
    /// `u32`.
    U32,
    /// `u64`.
    U64,
    /// `f64`.
    F64,
}

impl Scalar {
    /// The Rust spelling (`f64`), also iceoryx2's name of the type.
    pub fn rust(self) -> &'static str {
        match self {
            Scalar::U8 => "u8",
            Scalar::U32 => "u32",
            Scalar::U64 => "u64",
            Scalar::F64 => "f64",
        }
    }

    /// The C11 spelling (`<stdint.h>`).
    pub fn c(self) -> &'static str {
        match self {
            Scalar::U8 => "uint8_t",
            Scalar::U32 => "uint32_t",
            Scalar::U64 => "uint64_t",
            Scalar::F64 => "double",
        }
    }
}

/// The element of a field: a scalar or another wire type (by its Rust name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// A scalar.
    Scalar(Scalar),
    /// A wire struct, by its Rust name.
    Struct(&'static str),
}

impl Element {
    /// The Rust name (`f64`, `PolygonWire`).
    pub fn rust(self) -> &'static str {
        match self {
            Element::Scalar(s) => s.rust(),
            Element::Struct(name) => name,
        }
    }

    /// The C name (`double`, `cldnav_PolygonWire`).
    pub fn c(self) -> String {
        match self {
            Element::Scalar(s) => s.c().to_string(),
            Element::Struct(name) => c_struct_name(name),
        }
    }
}

/// A field's type: an element and its array dimensions, outermost first (`[[f64; 2]; 16]` is
/// `f64` with shape `[16, 2]`; a scalar has an empty shape).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    /// The element.
    pub element: Element,
    /// Array dimensions, outermost first.
    pub shape: Vec<usize>,
}

impl FieldType {
    /// The Rust spelling (`[[f64; 2]; 16]`).
    pub fn rust(&self) -> String {
        self.shape.iter().rev().fold(self.element.rust().to_string(), |inner, n| format!("[{inner}; {n}]"))
    }
}

/// A type that can be a field of a wire type.
pub trait Describe {
    /// The field type.
    fn field_type() -> FieldType;
}

macro_rules! scalar {
    ($t:ty, $s:ident) => {
        impl Describe for $t {
            fn field_type() -> FieldType {
                FieldType { element: Element::Scalar(Scalar::$s), shape: Vec::new() }
            }
        }
    };
}
scalar!(u8, U8);
scalar!(u32, U32);
scalar!(u64, U64);
scalar!(f64, F64);

impl<T: Describe, const N: usize> Describe for [T; N] {
    fn field_type() -> FieldType {
        let mut inner = T::field_type();
        inner.shape.insert(0, N);
        inner
    }
}

/// One field of a wire type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Its name.
    pub name: &'static str,
    /// Byte offset in the struct (`offset_of!`).
    pub offset: usize,
    /// Bytes.
    pub size: usize,
    /// Alignment, bytes.
    pub align: usize,
    /// Its type.
    pub ty: FieldType,
}

/// One wire type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeLayout {
    /// The Rust name (`StateSample`).
    pub name: &'static str,
    /// The iceoryx2 type name (`#[type_name]`), which every language's mirror must carry.
    pub type_name: &'static str,
    /// `size_of`.
    pub size: usize,
    /// `align_of`.
    pub align: usize,
    /// The fields in declaration order.
    pub fields: Vec<Field>,
}

fn field<S, T: Describe>(name: &'static str, offset: usize, _access: fn(&S) -> &T) -> Field {
    Field { name, offset, size: size_of::<T>(), align: align_of::<T>(), ty: T::field_type() }
}

/// Lists a wire type: `wire_type!(StateSample { epoch, sequence, .. every field })`. The
/// destructuring in `exhaustive` makes the list complete: a field left out does not compile.
macro_rules! wire_type {
    ($t:ident { $($f:ident),* $(,)? }) => {{
        #[allow(dead_code)]
        fn exhaustive(v: &$t) {
            let $t { $($f: _),* } = v;
        }
        TypeLayout {
            name: stringify!($t),
            // SAFETY: reading the name has no precondition; the unsafety of `type_name` is the
            // promise that every mirror carrying this name has this layout, which is what this
            // description is for (the mirrors are tested against it).
            type_name: unsafe { <$t as ZeroCopySend>::type_name() },
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: vec![$(field(stringify!($f), offset_of!($t, $f), |v: &$t| &v.$f)),*],
        }
    }};
}

macro_rules! nested {
    ($($t:ident),*) => {
        $(impl Describe for $t {
            fn field_type() -> FieldType {
                FieldType { element: Element::Struct(stringify!($t)), shape: Vec::new() }
            }
        })*
    };
}
nested!(MotionWire, PolygonWire, ObjectiveWire, WeightsWire);

/// Every wire type, nested types before the types that contain them.
pub fn wire_types() -> Vec<TypeLayout> {
    vec![
        wire_type!(StateSample { epoch, sequence, stamp_ns, pose, control }),
        wire_type!(MotionWire { vx, vy, yaw_rate, growth }),
        wire_type!(PolygonWire { vertex_count, reserved, vertices, motion }),
        wire_type!(ObstacleSample { epoch, sequence, stamp_ns, count, reserved, polygons }),
        wire_type!(ObjectiveWire { c0, c1, c2, c3, speed, smoothness, total }),
        wire_type!(PlanSample {
            epoch,
            sequence,
            state_epoch,
            state_sequence,
            stamp_ns,
            received_ns,
            config_version,
            solve_us,
            status,
            progress,
            deadline,
            reserved,
            mm_iterations,
            horizon,
            sensors,
            reason_len,
            reason,
            objective,
            states,
            controls,
            clearance,
            rates,
        }),
        wire_type!(WeightsWire { tracking, heading, speed, smoothness, rate, learning, safety }),
        wire_type!(ControlRequest {
            kind,
            scheme,
            reserved,
            waypoint_count,
            sensor_index,
            deadline_us,
            sensor_position,
            sensor_power_w,
            weights,
            waypoints,
        }),
        wire_type!(ControlResponse { accepted, reserved, message_len, config_version, message }),
    ]
}

/// One code of a one-byte enumeration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Code {
    /// The Rust variant name (`BadInput`).
    pub name: String,
    /// The byte on the wire.
    pub value: u8,
}

fn codes<T: std::fmt::Debug + Copy>(decode: fn(u8) -> Option<T>, byte: fn(T) -> u8) -> Vec<Code> {
    (0..=u8::MAX).filter_map(decode).map(|c| Code { name: format!("{c:?}"), value: byte(c) }).collect()
}

/// Every plan status code (`PlanSample::status`), found by decoding every byte.
pub fn status_codes() -> Vec<Code> {
    codes(PlanStatusCode::from_u8, |c| c as u8)
}

/// Every progress code (`PlanSample::progress`).
pub fn progress_codes() -> Vec<Code> {
    codes(ProgressCode::from_u8, |c| c as u8)
}

/// Every control kind (`ControlRequest::kind`).
pub fn control_kinds() -> Vec<Code> {
    codes(ControlKind::from_u8, |c| c as u8)
}

/// Every scheme code (`ControlRequest::scheme`).
pub fn scheme_codes() -> Vec<Code> {
    codes(SchemeCode::from_u8, |c| c as u8)
}

/// A named constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Constant {
    /// A count.
    Count(u64),
    /// A real number.
    Real(f64),
}

/// The capacities (`capacity.rs`), [`MAX_CLIENTS`] and the bits of `PlanSample::deadline`.
pub fn capacities() -> Vec<(&'static str, Constant)> {
    let n = |v: usize| Constant::Count(v as u64);
    vec![
        ("MAX_OBSTACLES", n(MAX_OBSTACLES)),
        ("MAX_VERTICES", n(MAX_VERTICES)),
        ("MAX_HORIZON", n(MAX_HORIZON)),
        ("MAX_SENSORS", n(MAX_SENSORS)),
        ("MAX_WAYPOINTS", n(MAX_WAYPOINTS)),
        ("TEXT_LEN", n(TEXT_LEN)),
        ("MAX_CLIENTS", n(MAX_CLIENTS)),
        ("MAX_COORDINATE", Constant::Real(MAX_COORDINATE)),
        ("DEADLINE_CUT_SHORT", Constant::Count(u64::from(crate::plan::DEADLINE_CUT_SHORT))),
        ("DEADLINE_OVERRAN", Constant::Count(u64::from(crate::plan::DEADLINE_OVERRAN))),
    ]
}

/// The event ids a client notifies on [`Service::Wake`](crate::Service::Wake).
pub fn wake_events() -> Vec<(&'static str, usize)> {
    vec![("WAKE_STATE", WAKE_STATE), ("WAKE_OBSTACLES", WAKE_OBSTACLES), ("WAKE_CONTROL", WAKE_CONTROL)]
}

/// The whole description.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Every wire type, nested types first.
    pub types: Vec<TypeLayout>,
    /// Plan status codes.
    pub status_codes: Vec<Code>,
    /// Progress codes.
    pub progress_codes: Vec<Code>,
    /// Control kinds.
    pub control_kinds: Vec<Code>,
    /// Scheme codes.
    pub scheme_codes: Vec<Code>,
    /// Capacities.
    pub capacities: Vec<(&'static str, Constant)>,
    /// Wake event ids.
    pub wake_events: Vec<(&'static str, usize)>,
    /// Services and their settings.
    pub services: Vec<ServiceLayout>,
}

/// Collects the whole description.
pub fn layout() -> Result<Layout, LayoutError> {
    Ok(Layout {
        types: wire_types(),
        status_codes: status_codes(),
        progress_codes: progress_codes(),
        control_kinds: control_kinds(),
        scheme_codes: scheme_codes(),
        capacities: capacities(),
        wake_events: wake_events(),
        services: service_layouts()?,
    })
}

/// The C name of a wire struct (`cldnav_StateSample`).
pub fn c_struct_name(rust: &str) -> String {
    format!("cldnav_{rust}")
}

/// `BadInput` -> `BAD_INPUT`, `plan-ready` -> `PLAN_READY`.
pub fn upper_snake(name: &str) -> String {
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch == '-' {
            out.push('_');
        } else if ch.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(ch);
        } else {
            out.push(ch.to_ascii_uppercase());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_tile_each_type_in_order() {
        for t in wire_types() {
            let mut end = 0;
            for f in &t.fields {
                assert!(f.offset >= end, "{}.{} overlaps the field before it", t.name, f.name);
                assert_eq!(f.offset % f.align, 0, "{}.{} is misaligned", t.name, f.name);
                end = f.offset + f.size;
            }
            assert_eq!(end.next_multiple_of(t.align), t.size, "{} has bytes no field covers", t.name);
            assert!(t.type_name.starts_with("cldnav::"), "{} has no stable type name", t.name);
        }
    }

    #[test]
    fn nested_arrays_are_outermost_first() {
        let t = <[[f64; 2]; 16]>::field_type();
        assert_eq!(t.shape, vec![16, 2]);
        assert_eq!(t.rust(), "[[f64; 2]; 16]");
        assert_eq!(upper_snake("BadInput"), "BAD_INPUT");
        assert_eq!(upper_snake("plan-ready"), "PLAN_READY");
    }

    #[test]
    fn codes_are_complete() {
        assert_eq!(status_codes().first().map(|c| c.name.as_str()), Some("Ok"));
        assert_eq!(scheme_codes().len(), 5);
        assert_eq!(status_codes().last().map(|c| (c.name.as_str(), c.value)), Some(("Escape", 8)));
        assert_eq!(progress_codes().len(), 5);
    }
}
