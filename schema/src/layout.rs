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

use std::fmt::Write as _;
use std::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::*;

use crate::capacity::{MAX_COORDINATE, MAX_HORIZON, MAX_OBSTACLES, MAX_SENSORS, MAX_VERTICES, MAX_WAYPOINTS, TEXT_LEN};
use crate::services::{self, Service, MAX_CLIENTS, WAKE_CONTROL, WAKE_OBSTACLES, WAKE_STATE};
use crate::{
    ControlKind, ControlRequest, ControlResponse, MotionWire, ObjectiveWire, ObstacleSample, PlanSample,
    PlanStatusCode, PolygonWire, ProgressCode, SchemeCode, StateSample, WeightsWire,
};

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

/// The event ids a client notifies on [`Service::Wake`].
pub fn wake_events() -> Vec<(&'static str, usize)> {
    vec![("WAKE_STATE", WAKE_STATE), ("WAKE_OBSTACLES", WAKE_OBSTACLES), ("WAKE_CONTROL", WAKE_CONTROL)]
}

/// The messaging pattern of a service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// Publish-subscribe.
    PublishSubscribe,
    /// Request-response.
    RequestResponse,
    /// Event.
    Event,
}

impl Pattern {
    /// Lowercase name with underscores.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::PublishSubscribe => "publish_subscribe",
            Pattern::RequestResponse => "request_response",
            Pattern::Event => "event",
        }
    }
}

/// One service: its name under the prefix, pattern, payload types and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceLayout {
    /// The name after `<prefix>/` (`plan-ready`).
    pub leaf: String,
    /// The messaging pattern.
    pub pattern: Pattern,
    /// Payload type names (Rust): one for publish-subscribe, request then response for
    /// request-response, none for events.
    pub payloads: Vec<&'static str>,
    /// Every setting a builder can set, as iceoryx2 recorded it in the service's static
    /// configuration, sorted by name (booleans as 0 or 1).
    pub settings: Vec<(&'static str, usize)>,
}

/// Why the service settings could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// The process-local iceoryx2 node could not be created.
    #[error("cannot create a process-local iceoryx2 node")]
    Node(#[source] iceoryx2::node::NodeCreationFailure),
    /// A service could not be opened through `services.rs`.
    #[error(transparent)]
    Service(#[from] services::OpenServiceError),
}

fn leaf(s: Service) -> String {
    s.name("").trim_start_matches('/').to_string()
}

/// Every service, with its settings read back from iceoryx2: each is opened through the
/// functions of `services.rs` (the ones every process uses) on a process-local node under a
/// throwaway prefix, so what is reported is what those functions set, not a copy of it.
pub fn service_layouts() -> Result<Vec<ServiceLayout>, LayoutError> {
    let node = NodeBuilder::new().create::<local::Service>().map_err(LayoutError::Node)?;
    let prefix = format!("cldnav-layout-{}-{}", std::process::id(), crate::now_ns());
    let mut out = Vec::new();
    let pub_sub = |c: &iceoryx2::service::static_config::publish_subscribe::StaticConfig| {
        vec![
            ("history_size", c.history_size()),
            ("max_nodes", c.max_nodes()),
            ("max_publishers", c.max_publishers()),
            ("max_subscribers", c.max_subscribers()),
            ("safe_overflow", usize::from(c.has_safe_overflow())),
            ("subscriber_max_borrowed_samples", c.subscriber_max_borrowed_samples()),
            ("subscriber_max_buffer_size", c.subscriber_max_buffer_size()),
        ]
    };
    let state = services::state(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::State),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["StateSample"],
        settings: pub_sub(state.static_config()),
    });
    let obstacles = services::obstacles(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::Obstacles),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["ObstacleSample"],
        settings: pub_sub(obstacles.static_config()),
    });
    let plan = services::plan(&node, &prefix)?;
    out.push(ServiceLayout {
        leaf: leaf(Service::Plan),
        pattern: Pattern::PublishSubscribe,
        payloads: vec!["PlanSample"],
        settings: pub_sub(plan.static_config()),
    });
    let control = services::control(&node, &prefix)?;
    let c = control.static_config();
    out.push(ServiceLayout {
        leaf: leaf(Service::Control),
        pattern: Pattern::RequestResponse,
        payloads: vec!["ControlRequest", "ControlResponse"],
        settings: vec![
            ("fire_and_forget_requests", usize::from(c.does_support_fire_and_forget_requests())),
            ("max_active_requests_per_client", c.max_active_requests_per_client()),
            ("max_borrowed_responses_per_pending_response", c.max_borrowed_responses_per_pending_response()),
            ("max_clients", c.max_clients()),
            ("max_loaned_requests", c.max_loaned_requests()),
            ("max_nodes", c.max_nodes()),
            ("max_response_buffer_size", c.max_response_buffer_size()),
            ("max_servers", c.max_servers()),
            ("safe_overflow_for_requests", usize::from(c.has_safe_overflow_for_requests())),
            ("safe_overflow_for_responses", usize::from(c.has_safe_overflow_for_responses())),
        ],
    });
    for which in [Service::Wake, Service::PlanReady] {
        let event = services::event(&node, &prefix, which)?;
        let c = event.static_config();
        out.push(ServiceLayout {
            leaf: leaf(which),
            pattern: Pattern::Event,
            payloads: Vec::new(),
            settings: vec![
                ("event_id_max_value", c.event_id_max_value()),
                ("max_listeners", c.max_listeners()),
                ("max_nodes", c.max_nodes()),
                ("max_notifiers", c.max_notifiers()),
            ],
        });
    }
    Ok(out)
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

fn c_enum(out: &mut String, c_name: &str, prefix: &str, what: &str, codes: &[Code]) {
    let _ = writeln!(out, "/** {what} (one byte on the wire). */");
    let _ = writeln!(out, "typedef enum {c_name} {{");
    for c in codes {
        let _ = writeln!(out, "    {prefix}_{} = {},", upper_snake(&c.name), c.value);
    }
    let _ = writeln!(out, "}} {c_name};\n");
}

/// Renders the C11 header (`schema/include/cldnav.h`): capacities, codes, type names, service
/// names and settings, the structs, and static assertions of every size and offset.
pub fn c_header(layout: &Layout) -> String {
    let mut out = String::new();
    let preamble = [
        "/* cldnav wire types for C11 and C++.",
        " *",
        " * GENERATED by `cldnav schema header` from schema/src/layout.rs: do not edit; regenerate",
        " * with `cargo run -- schema header > schema/include/cldnav.h` (tests/tests/c_header.rs",
        " * compares). Every struct has the layout of the Rust #[repr(C)] type of the same name; the",
        " * static assertions at the end stop a compiler that lays one out differently. Strings are",
        " * UTF-8 with an explicit length, not NUL-terminated. */",
        "#ifndef CLDNAV_H",
        "#define CLDNAV_H",
        "",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "",
        "#ifdef __cplusplus",
        "#define CLDNAV_STATIC_ASSERT(c, m) static_assert(c, m)",
        "#define CLDNAV_ALIGNOF(t) alignof(t)",
        "extern \"C\" {",
        "#else",
        "#define CLDNAV_STATIC_ASSERT(c, m) _Static_assert(c, m)",
        "#define CLDNAV_ALIGNOF(t) _Alignof(t)",
        "#endif",
        "",
    ];
    for line in preamble {
        out.push_str(line);
        out.push('\n');
    }
    out.push_str("/* Capacities. */\n");
    for (name, value) in &layout.capacities {
        match value {
            Constant::Count(v) => {
                let _ = writeln!(out, "#define CLDNAV_{name} {v}u");
            }
            Constant::Real(v) => {
                let _ = writeln!(out, "#define CLDNAV_{name} {v:e}");
            }
        }
    }
    out.push_str("\n/* Event ids a client notifies on the wake service after sending. */\n");
    for (name, value) in &layout.wake_events {
        let _ = writeln!(out, "#define CLDNAV_{name} {value}u");
    }
    out.push_str("\n/* Services: the name is \"<prefix>/<leaf>\" (default prefix \"cldnav\"). Open them with\n * exactly these settings: iceoryx2 refuses, or later processes fail, otherwise. */\n");
    out.push_str("#define CLDNAV_DEFAULT_PREFIX \"cldnav\"\n");
    for s in &layout.services {
        let tag = upper_snake(&s.leaf);
        let _ = writeln!(out, "#define CLDNAV_SERVICE_{tag} \"{}\" /* {} */", s.leaf, s.pattern.name());
        for (k, v) in &s.settings {
            let _ = writeln!(out, "#define CLDNAV_SERVICE_{tag}_{} {v}u", k.to_ascii_uppercase());
        }
    }
    out.push('\n');
    c_enum(&mut out, "cldnav_PlanStatusCode", "CLDNAV_STATUS", "PlanSample.status", &layout.status_codes);
    c_enum(&mut out, "cldnav_ProgressCode", "CLDNAV_PROGRESS", "PlanSample.progress", &layout.progress_codes);
    c_enum(&mut out, "cldnav_ControlKind", "CLDNAV_CONTROL", "ControlRequest.kind", &layout.control_kinds);
    c_enum(&mut out, "cldnav_SchemeCode", "CLDNAV_SCHEME", "ControlRequest.scheme", &layout.scheme_codes);
    for t in &layout.types {
        let c_name = c_struct_name(t.name);
        let _ = writeln!(out, "/** iceoryx2 type name of {c_name}: the payload's type name on every service. */");
        let _ = writeln!(out, "#define CLDNAV_{}_TYPE_NAME \"{}\"", upper_snake(t.name), t.type_name);
        let _ = writeln!(out, "typedef struct {c_name} {{");
        for f in &t.fields {
            let dims: String = f.ty.shape.iter().map(|n| format!("[{n}]")).collect();
            let _ = writeln!(out, "    {} {}{dims}; /* offset {} */", f.ty.element.c(), f.name, f.offset);
        }
        let _ = writeln!(out, "}} {c_name};\n");
    }
    out.push_str("/* The layout, checked by the compiler. */\n");
    for t in &layout.types {
        let c_name = c_struct_name(t.name);
        let _ = writeln!(out, "CLDNAV_STATIC_ASSERT(sizeof({c_name}) == {}, \"size of {c_name}\");", t.size);
        let _ =
            writeln!(out, "CLDNAV_STATIC_ASSERT(CLDNAV_ALIGNOF({c_name}) == {}, \"alignment of {c_name}\");", t.align);
        for f in &t.fields {
            let _ = writeln!(
                out,
                "CLDNAV_STATIC_ASSERT(offsetof({c_name}, {}) == {}, \"offset of {c_name}.{}\");",
                f.name, f.offset, f.name
            );
        }
    }
    out.push_str("\n#ifdef __cplusplus\n} /* extern \"C\" */\n#endif\n\n#endif /* CLDNAV_H */\n");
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
    fn codes_and_services_are_complete() {
        assert_eq!(status_codes().first().map(|c| c.name.as_str()), Some("Ok"));
        assert_eq!(scheme_codes().len(), 5);
        assert_eq!(status_codes().last().map(|c| (c.name.as_str(), c.value)), Some(("Stalled", 7)));
        assert_eq!(progress_codes().len(), 5);
        let services = service_layouts().unwrap();
        assert_eq!(services.len(), 6);
        let state = &services[0];
        assert_eq!(state.leaf, "state");
        assert!(state.settings.contains(&("history_size", 1)));
    }
}
