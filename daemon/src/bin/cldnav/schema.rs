//! `cldnav schema`: the wire layout for other languages (`layout --json`, the C header), from
//! the one description in the schema crate (`cldnav_schema::layout`).

use std::io::Write;

use anyhow::Result;
use clap::Subcommand;
use cldnav_schema::layout::{self, Constant, Layout};
use serde_json::{json, Map, Value};

/// `cldnav schema` subcommands.
#[derive(Subcommand)]
pub enum SchemaCommand {
    /// Every wire type's size, alignment, iceoryx2 type name and fields (offset, size, type),
    /// the status, control and scheme codes, capacities, wake events and service settings.
    Layout {
        /// JSON (the only format; the flag says so in scripts).
        #[arg(long)]
        json: bool,
    },
    /// The C11 header of the wire types (committed as schema/include/cldnav.h).
    Header,
}

/// Runs one schema subcommand.
pub fn schema(what: SchemaCommand, out: &mut dyn Write) -> Result<bool> {
    let layout = layout::layout()?;
    match what {
        SchemaCommand::Layout { json: _ } => {
            serde_json::to_writer_pretty(&mut *out, &to_json(&layout))?;
            writeln!(out)?;
        }
        SchemaCommand::Header => write!(out, "{}", layout::c_header(&layout))?,
    }
    Ok(true)
}

fn codes(codes: &[layout::Code]) -> Value {
    Value::Array(codes.iter().map(|c| json!({"name": c.name, "value": c.value})).collect())
}

/// The layout as JSON.
pub fn to_json(l: &Layout) -> Value {
    let types: Vec<Value> = l
        .types
        .iter()
        .map(|t| {
            let fields: Vec<Value> = t
                .fields
                .iter()
                .map(|f| {
                    json!({
                        "name": f.name,
                        "offset": f.offset,
                        "size": f.size,
                        "align": f.align,
                        "type": f.ty.rust(),
                        "element": f.ty.element.rust(),
                        "shape": f.ty.shape,
                        "c_type": f.ty.element.c(),
                    })
                })
                .collect();
            json!({
                "name": t.name,
                "type_name": t.type_name,
                "c_name": layout::c_struct_name(t.name),
                "size": t.size,
                "align": t.align,
                "fields": fields,
            })
        })
        .collect();
    let capacities: Map<String, Value> = l
        .capacities
        .iter()
        .map(|(name, v)| {
            let v = match v {
                Constant::Count(n) => json!(n),
                Constant::Real(x) => json!(x),
            };
            (name.to_string(), v)
        })
        .collect();
    let wake: Map<String, Value> = l.wake_events.iter().map(|(n, v)| (n.to_string(), json!(v))).collect();
    let services: Vec<Value> = l
        .services
        .iter()
        .map(|s| {
            let settings: Map<String, Value> = s.settings.iter().map(|(k, v)| (k.to_string(), json!(v))).collect();
            json!({
                "leaf": s.leaf,
                "pattern": s.pattern.name(),
                "payloads": s.payloads,
                "settings": settings,
            })
        })
        .collect();
    json!({
        "format": "cldnav-layout/1",
        "user_header": "()",
        "types": types,
        "status_codes": codes(&l.status_codes),
        "progress_codes": codes(&l.progress_codes),
        "control_kinds": codes(&l.control_kinds),
        "scheme_codes": codes(&l.scheme_codes),
        "capacities": capacities,
        "wake_events": wake,
        "default_prefix": cldnav_schema::DEFAULT_PREFIX,
        "services": services,
    })
}
