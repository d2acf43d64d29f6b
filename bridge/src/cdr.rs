//! The bytes a message is sent as: what the publisher puts in a DDS sample's payload (the
//! encapsulation header `00 01 00 00`, little-endian CDR, then the body), through the very
//! serializer ros2-client's publishers use. The golden tests compare them with rclpy's.

use ros2_client::dds::rustdds::no_key::SerializerAdapter;
use ros2_client::dds::rustdds::CDRSerializerAdapter;

/// The payload `message` is published as; `None` when serde refuses it.
pub fn payload<M: serde::Serialize>(message: &M) -> Option<Vec<u8>> {
    let body = <CDRSerializerAdapter<M> as SerializerAdapter<M>>::to_bytes(message).ok()?;
    let mut out = Vec::with_capacity(4 + body.len());
    out.extend_from_slice(&<CDRSerializerAdapter<M> as SerializerAdapter<M>>::output_encoding().to_bytes());
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&body);
    Some(out)
}
