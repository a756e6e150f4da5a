//! The live view (feature `live`): the Foxglove websocket server starts on an ephemeral
//! loopback port, accepts a websocket handshake with Foxglove's subprotocol, and advertises
//! the run's topics to the client once samples are published. Only 127.0.0.1 is contacted,
//! with bounded reads (5 s timeouts).
#![cfg(feature = "live")]

mod record_support;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use lwa4_sim::record::live::LiveView;

/// Reads one unmasked server frame: (opcode, payload).
fn frame(stream: &mut TcpStream) -> (u8, Vec<u8>) {
    let mut head = [0u8; 2];
    stream.read_exact(&mut head).unwrap();
    let mut len = (head[1] & 0x7f) as u64;
    if len == 126 {
        let mut b = [0u8; 2];
        stream.read_exact(&mut b).unwrap();
        len = u16::from_be_bytes(b) as u64;
    } else if len == 127 {
        let mut b = [0u8; 8];
        stream.read_exact(&mut b).unwrap();
        len = u64::from_be_bytes(b);
    }
    let mut payload = vec![0u8; len as usize];
    stream.read_exact(&mut payload).unwrap();
    (head[0] & 0x0f, payload)
}

#[test]
fn server_starts_on_an_ephemeral_port_and_advertises_the_topics() {
    let (series, info) = record_support::synthetic(30);
    let mut live = LiveView::start("127.0.0.1", 0, &info).unwrap();
    let port = live.port();
    assert_ne!(port, 0);
    assert!(live.publish(&series, 30).is_err(), "sample 30 of 30 is not recorded");

    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(
        stream,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
         Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
    )
    .unwrap();
    let mut response = Vec::new();
    while !response.ends_with(b"\r\n\r\n") {
        let mut b = [0u8; 1];
        stream.read_exact(&mut b).unwrap();
        response.push(b[0]);
    }
    let response = String::from_utf8(response).unwrap();
    assert!(response.starts_with("HTTP/1.1 101"), "{response}");
    assert!(response.to_ascii_lowercase().contains("sec-websocket-protocol: foxglove.sdk.v1"), "{response}");
    let (op, server_info) = frame(&mut stream);
    assert_eq!(op, 1, "text frame");
    assert!(String::from_utf8_lossy(&server_info).contains("serverInfo"));

    for i in 0..series.len() {
        live.publish(&series, i).unwrap();
    }
    // The channels are advertised (in one or several messages) once they exist.
    let mut advertised = String::new();
    for _ in 0..10 {
        let (op, payload) = frame(&mut stream);
        if op == 1 {
            advertised.push_str(&String::from_utf8_lossy(&payload));
        }
        if ["/tf", "/scene", "/scene/path", "/scene/trace", "/signals"]
            .iter()
            .all(|t| advertised.contains(&format!("\"topic\":\"{t}\"")))
        {
            break;
        }
    }
    for topic in ["/tf", "/scene", "/scene/path", "/scene/trace", "/signals"] {
        assert!(advertised.contains(&format!("\"topic\":\"{topic}\"")), "{topic} not advertised: {advertised}");
    }
    assert!(advertised.contains("foxglove.FrameTransforms") && advertised.contains("lwa4.Signals"));
    drop(stream);
    live.stop();
}
