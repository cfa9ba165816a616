//! CDR as ROS 2 puts it on the wire and into bags: a 4-byte encapsulation header
//! (`CDR_LE`: 0x00 0x01, options 0x00 0x00), then the message in little-endian CDR with
//! each primitive aligned to its size from the end of that header (OMG CDR; `cdr-encoding`
//! serialises, we add the header).

use byteorder::LittleEndian;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a message could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// The serialiser refused.
    #[error("CDR: {0}")]
    Encoding(#[from] cdr_encoding::Error),
    /// The bytes do not start with the little-endian CDR header.
    #[error("not little-endian CDR (encapsulation header {0:02x?})")]
    Encapsulation(Vec<u8>),
}

/// `message` as a bag's message data: the header, then its CDR.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, CdrError> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(message)?;
    let mut out = Vec::with_capacity(CDR_LE.len() + body.len());
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&body);
    Ok(out)
}

/// The message in a bag's message `data` (the header, then its CDR).
pub fn decode<T: DeserializeOwned>(data: &[u8]) -> Result<T, CdrError> {
    let (head, body) = data.split_at(data.len().min(CDR_LE.len()));
    if head != CDR_LE {
        return Err(CdrError::Encapsulation(head.to_vec()));
    }
    let (message, _) = cdr_encoding::from_bytes::<T, LittleEndian>(body)?;
    Ok(message)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::{Header, Pose, PoseStamped, Time, Vector3};

    #[test]
    fn a_header_encodes_as_ros2_writes_it() {
        let h = Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "ab".into(),
        };
        let bytes = encode(&h).unwrap();
        let expected = [
            0, 1, 0, 0, // CDR_LE
            1, 0, 0, 0, // sec
            2, 0, 0, 0, // nanosec
            3, 0, 0, 0, b'a', b'b', 0, // "ab" with its terminator, length 3
        ];
        assert_eq!(bytes, expected);
    }

    #[test]
    fn doubles_align_to_eight_from_the_end_of_the_encapsulation_header() {
        let p = PoseStamped {
            header: Header::new(0.0, "a"),
            pose: Pose {
                position: Vector3 {
                    x: 1.0,
                    y: 0.0,
                    z: 0.0,
                },
                ..Pose::default()
            },
        };
        let bytes = encode(&p).unwrap();
        // Header: 4 + 4 + 4 + "a\0" = 14 bytes, padded to 16; x follows.
        let body = &bytes[4..];
        assert_eq!(&body[14..16], &[0, 0]);
        assert_eq!(&body[16..24], &1.0f64.to_le_bytes());
        assert_eq!(body.len(), 16 + 7 * 8);
        let back: PoseStamped = decode(&bytes).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn bytes_without_the_header_are_refused() {
        let e = decode::<Header>(&[0, 0, 0, 0, 1]).unwrap_err();
        assert!(matches!(e, CdrError::Encapsulation(_)), "{e}");
    }
}
