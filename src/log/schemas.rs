//! JSON schemas of the logged messages, written from Foxglove's documented message fields
//! (FrameTransforms, SceneUpdate, Log) and for our own `rafsmc.ArmState` / `rafsmc.Metrics`.
use serde_json::{json, Value};

fn time() -> Value {
    json!({"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}})
}

fn vec3() -> Value {
    json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3})
}

fn xyz() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

fn quaternion() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}})
}

fn pose() -> Value {
    json!({"type": "object", "properties": {"position": xyz(), "orientation": quaternion()}})
}

fn color() -> Value {
    json!({"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}})
}

/// `rafsmc.ArmState`.
pub fn arm_state() -> Value {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time());
    props.insert("t".into(), json!({"type": "number", "description": "simulated time [s]"}));
    for (k, d) in [
        ("q", "joint angles [rad]"),
        ("qd", "joint rates [rad/s]"),
        ("q_ref", "reference angles [rad]"),
        ("qd_ref", "reference rates [rad/s]"),
        ("e", "tracking error q - q_ref [rad]"),
        ("s", "sliding surface [rad/s]"),
        ("u", "joint torque [N m]"),
        ("k", "gain in force"),
        ("lam", "surface slope in force [1/s]"),
        ("d_est", "perturbation estimate [rad/s^2]"),
    ] {
        let mut v = vec3();
        v["description"] = json!(d);
        props.insert(k.into(), v);
    }
    json!({"title": "rafsmc.ArmState", "type": "object", "properties": props})
}

/// `rafsmc.Metrics`.
pub fn metrics() -> Value {
    let mut props = serde_json::Map::new();
    for k in ["iae", "itae", "iae_sum", "itae_sum", "ise", "max_abs_e", "rms_u", "chattering"] {
        props.insert(k.into(), vec3());
    }
    props.insert("outcome".into(), json!({"type": "object"}));
    json!({"title": "rafsmc.Metrics", "type": "object", "properties": props})
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms() -> Value {
    json!({
        "title": "foxglove.FrameTransforms",
        "type": "object",
        "properties": {"transforms": {"type": "array", "items": {
            "type": "object",
            "properties": {
                "timestamp": time(),
                "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"},
                "translation": xyz(),
                "rotation": quaternion()
            }
        }}}
    })
}

/// `foxglove.SceneUpdate` (the primitives used here: cubes; the other arrays are present and empty).
pub fn scene_update() -> Value {
    let cube = json!({"type": "object", "properties": {"pose": pose(), "size": xyz(), "color": color()}});
    let any_array = json!({"type": "array", "items": {"type": "object"}});
    json!({
        "title": "foxglove.SceneUpdate",
        "type": "object",
        "properties": {
            "deletions": any_array,
            "entities": {"type": "array", "items": {
                "type": "object",
                "properties": {
                    "timestamp": time(),
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": time(),
                    "frame_locked": {"type": "boolean"},
                    "metadata": any_array,
                    "arrows": any_array,
                    "cubes": {"type": "array", "items": cube},
                    "spheres": any_array,
                    "cylinders": any_array,
                    "lines": any_array,
                    "triangles": any_array,
                    "texts": any_array,
                    "models": any_array
                }
            }}
        }
    })
}

/// `foxglove.Log`.
pub fn log() -> Value {
    json!({
        "title": "foxglove.Log",
        "type": "object",
        "properties": {
            "timestamp": time(),
            "level": {"type": "integer", "description": "0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer"}
        }
    })
}
