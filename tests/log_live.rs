//! The live view (root `log::live`): a real WebSocket client speaks the Foxglove protocol to
//! `rafsmc run --live`, subscribes to `/arm/state` and `/tf`, and gets what the log of the same
//! run holds, byte for byte; bad addresses and busy ports are clear errors; a client that leaves
//! mid-run does not stop it.
#![cfg(feature = "live")]
use std::collections::{BTreeMap, HashMap};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rafsmc::log::topics;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

const BIN: &str = env!("CARGO_BIN_EXE_rafsmc");

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rafsmc-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
}

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

/// Connects (retrying while the server starts) with the Foxglove subprotocol.
fn connect(port: u16) -> Ws {
    let t0 = Instant::now();
    loop {
        let mut req = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        match tungstenite::connect(req) {
            Ok((ws, resp)) => {
                assert_eq!(resp.headers()["sec-websocket-protocol"], "foxglove.sdk.v1");
                if let MaybeTlsStream::Plain(s) = ws.get_ref() {
                    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
                }
                return ws;
            }
            Err(_) if t0.elapsed() < Duration::from_secs(20) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("no live server on port {port}: {e}"),
        }
    }
}

/// Reads until the advertisement; returns channel id by topic.
fn advertised(ws: &mut Ws) -> HashMap<String, u64> {
    let mut channels = HashMap::new();
    while channels.len() < 5 {
        if let Message::Text(t) = ws.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    assert_eq!(c["encoding"], "json");
                    assert_eq!(c["schemaEncoding"], "jsonschema");
                    channels.insert(c["topic"].as_str().unwrap().to_string(), c["id"].as_u64().unwrap());
                }
            }
        }
    }
    channels
}

fn subscribe(ws: &mut Ws, channels: &HashMap<String, u64>, topics: &[&str]) {
    let subs: Vec<_> = topics
        .iter()
        .enumerate()
        .map(|(i, t)| serde_json::json!({"id": i as u64 + 1, "channelId": channels[*t]}))
        .collect();
    let msg = serde_json::json!({"op": "subscribe", "subscriptions": subs}).to_string();
    ws.send(Message::Text(msg.into())).unwrap();
}

#[test]
fn a_websocket_client_receives_what_the_log_holds() {
    let port = free_port();
    let path = tmp("live.mcap");
    let addr = format!("127.0.0.1:{port}");
    // 1.5 s of simulated time at real time: the client joins while it runs.
    let child = spawn(&["run", "--duration", "1.5", "--live", &addr, "--log", path.to_str().unwrap()]);
    let mut ws = connect(port);
    let channels = advertised(&mut ws);
    for t in [topics::STATE, topics::TF, topics::GEOMETRY, topics::EVENTS, topics::METRICS] {
        assert!(channels.contains_key(t), "{t} advertised");
    }
    subscribe(&mut ws, &channels, &[topics::STATE, topics::TF]);
    let mut got: Vec<(u32, u64, Vec<u8>)> = Vec::new();
    let mut clock = Vec::new();
    // Until the server closes at the end of the run.
    while let Ok(m) = ws.read() {
        if let Message::Binary(b) = m {
            match b[0] {
                1 => got.push((
                    u32::from_le_bytes(b[1..5].try_into().unwrap()),
                    u64::from_le_bytes(b[5..13].try_into().unwrap()),
                    b[13..].to_vec(),
                )),
                2 => clock.push(u64::from_le_bytes(b[1..9].try_into().unwrap())),
                _ => {}
            }
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // Every received message is the logged message of the same topic and log_time, byte for byte.
    let bytes = std::fs::read(&path).unwrap();
    let mut logged: BTreeMap<(String, u64), Vec<u8>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        logged.insert((m.channel.topic.clone(), m.log_time), m.data.to_vec());
    }
    let (mut states, mut tfs) = (0, 0);
    for (sub, ns, data) in &got {
        let topic = if *sub == 1 { topics::STATE } else { topics::TF };
        assert_eq!(logged.get(&(topic.to_string(), *ns)), Some(data), "{topic} at {ns}");
        if *sub == 1 {
            states += 1;
        } else {
            tfs += 1;
        }
    }
    assert!(states >= 500 && tfs >= 500, "received {states} /arm/state and {tfs} /tf messages");
    // The simulated clock is broadcast and moves forward.
    assert!(clock.len() >= 500 && clock.windows(2).all(|w| w[1] >= w[0]));
    // It reaches the end of the run; the server may drop a few of a slow client's queued messages
    // (seen once on a loaded machine: the very last clock), so the last one seen is within 0.1 s.
    let last = *clock.last().unwrap();
    assert!(
        last <= rafsmc::log::log_time(1.5) && last >= rafsmc::log::log_time(1.4),
        "last clock {last} ns, run ends at {} ns",
        rafsmc::log::log_time(1.5)
    );
}

#[test]
fn a_client_that_leaves_mid_run_does_not_stop_or_slow_it() {
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let t0 = Instant::now();
    let child = spawn(&["run", "--duration", "4", "--rate", "2", "--live", &addr]);
    let mut ws = connect(port);
    let channels = advertised(&mut ws);
    subscribe(&mut ws, &channels, &[topics::STATE, topics::TF]);
    let mut n = 0;
    while n < 100 {
        if let Message::Binary(_) = ws.read().unwrap() {
            n += 1;
        }
    }
    drop(ws); // gone without a close frame
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let wall = t0.elapsed().as_secs_f64();
    // Paced to 2 s of wall time; a stalled run would take far longer.
    assert!((1.9..8.0).contains(&wall), "took {wall} s");
}

#[test]
fn a_busy_port_or_a_bad_address_is_a_clear_error() {
    let busy = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = busy.local_addr().unwrap().port();
    let out = Command::new(BIN)
        .args(["run", "--duration", "0.1", "--live", &format!("127.0.0.1:{port}")])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("live view on 127.0.0.1:{port}")) && err.to_lowercase().contains("in use"),
        "{err}"
    );
    for bad in ["nonsense", "127.0.0.1:99999", ":8765"] {
        let out = Command::new(BIN).args(["run", "--duration", "0.1", "--live", bad]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(&format!("live view on {bad}")), "{bad}: {err}");
    }
    drop(busy);
}
