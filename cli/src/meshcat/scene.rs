//! The MeshCat scene of a flight: vehicle, reference and actual paths, gates, and the
//! recorded animation.

use super::msgpack::Mp;
use mission::flight::Sample;
use mission::scenario::Gate;

/// Column-major 4×4 transform from a position and a quaternion (w, x, y, z).
pub fn transform(p: [f64; 3], q: [f64; 4]) -> [f64; 16] {
    let [w, x, y, z] = q;
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut m = [0.0; 16];
    for c in 0..3 {
        for rr in 0..3 {
            m[4 * c + rr] = r[rr][c];
        }
    }
    m[12..15].copy_from_slice(&p);
    m[15] = 1.0;
    m
}

/// A three.js object of one geometry and one material, placed by `matrix`.
fn object(n: &mut u32, kind: &str, geometry: Mp, material: Mp, matrix: [f64; 16]) -> Mp {
    *n += 1;
    let (g, m, o) = (
        format!("rfr-g{n}"),
        format!("rfr-m{n}"),
        format!("rfr-o{n}"),
    );
    let with_uuid = |v: Mp, id: &str| match v {
        Mp::Map(mut kv) => {
            kv.insert(0, ("uuid".into(), Mp::s(id)));
            Mp::Map(kv)
        }
        other => other,
    };
    Mp::map([
        (
            "metadata",
            Mp::map([("version", Mp::F64(4.5)), ("type", Mp::s("Object"))]),
        ),
        ("geometries", Mp::Arr(vec![with_uuid(geometry, &g)])),
        ("materials", Mp::Arr(vec![with_uuid(material, &m)])),
        (
            "object",
            Mp::map([
                ("uuid", Mp::s(&o)),
                ("type", Mp::s(kind)),
                ("geometry", Mp::s(&g)),
                ("material", Mp::s(&m)),
                ("matrix", Mp::floats(&matrix)),
            ]),
        ),
    ])
}

fn lambert(color: u32) -> Mp {
    Mp::map([
        ("type", Mp::s("MeshLambertMaterial")),
        ("color", Mp::Int(i64::from(color))),
        ("reflectivity", Mp::F64(0.5)),
        ("side", Mp::Int(2)),
        ("transparent", Mp::Bool(false)),
        ("opacity", Mp::F64(1.0)),
    ])
}

fn boxg(size: [f64; 3]) -> Mp {
    Mp::map([
        ("type", Mp::s("BoxGeometry")),
        ("width", Mp::F64(size[0])),
        ("height", Mp::F64(size[1])),
        ("depth", Mp::F64(size[2])),
    ])
}

fn set_object(path: &str, object: Mp) -> Mp {
    Mp::map([
        ("type", Mp::s("set_object")),
        ("object", object),
        ("path", Mp::s(path)),
    ])
}

/// The commands that draw a flight: `(command, path, payload)`.
pub fn scene(samples: &[Sample], gates: &[Gate], scale: f64) -> Vec<(String, String, Mp)> {
    let mut n = 0;
    let mut cmds = Vec::new();
    let mut push = |cmd: &str, path: &str, payload: Mp| {
        cmds.push((cmd.to_string(), path.to_string(), payload));
    };
    push(
        "delete",
        "/meshcat/rfr",
        Mp::map([("type", Mp::s("delete")), ("path", Mp::s("/meshcat/rfr"))]),
    );
    // The Crazyflie: 92 mm motor to motor; body, four arms, four rotor discs.
    let s = scale;
    let quad = "/meshcat/rfr/quad";
    let body = object(
        &mut n,
        "Mesh",
        boxg([0.035 * s, 0.06 * s, 0.012 * s]),
        lambert(0x30_30_30),
        transform([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
    );
    push(
        "set_object",
        &format!("{quad}/body"),
        set_object(&format!("{quad}/body"), body),
    );
    let arm = 0.0325 * s;
    for (i, (x, y)) in [(arm, -arm), (-arm, -arm), (-arm, arm), (arm, arm)]
        .into_iter()
        .enumerate()
    {
        // three.js cylinders stand on y: turn them onto z (90° about x).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let disc = object(
            &mut n,
            "Mesh",
            Mp::map([
                ("type", Mp::s("CylinderGeometry")),
                ("radiusTop", Mp::F64(0.023 * s)),
                ("radiusBottom", Mp::F64(0.023 * s)),
                ("height", Mp::F64(0.004 * s)),
                ("radialSegments", Mp::Int(32)),
            ]),
            // M1 and M2 (front-right, back-right) red, the others blue, like the LEDs.
            lambert(if i < 2 { 0xd6_27_28 } else { 0x1f_77_b4 }),
            transform([x, y, 0.012 * s], [h, h, 0.0, 0.0]),
        );
        let p = format!("{quad}/rotor{}", i + 1);
        push("set_object", &p, set_object(&p, disc));
        let yaw = y.atan2(x) / 2.0;
        let arm_obj = object(
            &mut n,
            "Mesh",
            boxg([0.046 * s, 0.006 * s, 0.004 * s]),
            lambert(0x60_60_60),
            transform([x / 2.0, y / 2.0, 0.0], [yaw.cos(), 0.0, 0.0, yaw.sin()]),
        );
        let p = format!("{quad}/arm{}", i + 1);
        push("set_object", &p, set_object(&p, arm_obj));
    }
    // Paths.
    for (name, color, pts) in [
        (
            "reference",
            0x1f_77_b4u32,
            samples.iter().map(|x| x.p_ref).collect::<Vec<_>>(),
        ),
        (
            "actual",
            0xd6_27_28,
            samples.iter().map(|x| x.x.position).collect(),
        ),
    ] {
        let every = (pts.len() / 2000).max(1);
        let flat: Vec<f32> = pts
            .iter()
            .step_by(every)
            .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect();
        let line = object(
            &mut n,
            "Line",
            Mp::map([
                ("type", Mp::s("BufferGeometry")),
                (
                    "data",
                    Mp::map([(
                        "attributes",
                        Mp::map([(
                            "position",
                            Mp::map([
                                ("itemSize", Mp::Int(3)),
                                ("type", Mp::s("Float32Array")),
                                ("array", Mp::f32_array(&flat)),
                                ("normalized", Mp::Bool(false)),
                            ]),
                        )]),
                    )]),
                ),
            ]),
            Mp::map([
                ("type", Mp::s("LineBasicMaterial")),
                ("color", Mp::Int(i64::from(color))),
                ("linewidth", Mp::F64(2.0)),
            ]),
            transform([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
        );
        let p = format!("/meshcat/rfr/{name}");
        push("set_object", &p, set_object(&p, line));
    }
    // Gates: a square frame of four bars in the plane normal to the gate's heading.
    for (k, g) in gates.iter().enumerate() {
        let (half, bar) = (g.size / 2.0, 0.03);
        let q = [(g.yaw / 2.0).cos(), 0.0, 0.0, (g.yaw / 2.0).sin()];
        let (sy, cy) = g.yaw.sin_cos();
        for (j, (dy, dz, w, h)) in [
            (0.0, half + bar / 2.0, g.size + 2.0 * bar, bar),
            (0.0, -half - bar / 2.0, g.size + 2.0 * bar, bar),
            (half + bar / 2.0, 0.0, bar, g.size),
            (-half - bar / 2.0, 0.0, bar, g.size),
        ]
        .into_iter()
        .enumerate()
        {
            // Offset dy along the gate's lateral axis (heading rotated by +90°).
            let c = [
                g.center[0] - dy * sy,
                g.center[1] + dy * cy,
                g.center[2] + dz,
            ];
            let o = object(
                &mut n,
                "Mesh",
                boxg([bar, w, h]),
                lambert(0xff_7f_0e),
                transform(c, q),
            );
            let p = format!("/meshcat/rfr/gates/gate{k}/bar{j}");
            push("set_object", &p, set_object(&p, o));
        }
    }
    // Camera: looking from behind-left-above at a distance that fits the paths.
    // MeshCat's camera lives in a y-up frame under /Cameras/default/rotated: world
    // (x, y, z) is (x, z, −y) there.
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for x in samples {
        for p in [x.p_ref, x.x.position] {
            for i in 0..3 {
                if p[i].is_finite() {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
    }
    if lo[0] <= hi[0] {
        let c = [0, 1, 2].map(|i| (lo[i] + hi[i]) / 2.0);
        let r = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max) / 2.0 + 0.3;
        let d = 1.5 * r + 0.5;
        let dir = [-0.35, -0.85, 0.4];
        // The orbit target is the world origin: shift the drawing horizontally so its
        // centre is there (heights stay true above the grid).
        push(
            "set_transform",
            "/meshcat/rfr",
            Mp::map([
                ("type", Mp::s("set_transform")),
                ("path", Mp::s("/meshcat/rfr")),
                (
                    "matrix",
                    Mp::floats(&transform([-c[0], -c[1], 0.0], [1.0, 0.0, 0.0, 0.0])),
                ),
            ]),
        );
        let cam = "/Cameras/default/rotated/<object>";
        push(
            "set_property",
            cam,
            Mp::map([
                ("type", Mp::s("set_property")),
                ("path", Mp::s(cam)),
                ("property", Mp::s("position")),
                (
                    "value",
                    Mp::floats(&[d * dir[0], c[2] + d * dir[2], -d * dir[1]]),
                ),
            ]),
        );
    }
    // The vehicle at its start, then the recorded flight as a 30 fps animation.
    let pose = |x: &Sample| {
        let a = &x.x.attitude;
        (
            [x.x.position[0], x.x.position[1], x.x.position[2]],
            [a.w, a.x, a.y, a.z],
        )
    };
    if let Some(first) = samples.first() {
        let (p, q) = pose(first);
        push(
            "set_transform",
            quad,
            Mp::map([
                ("type", Mp::s("set_transform")),
                ("path", Mp::s(quad)),
                ("matrix", Mp::floats(&transform(p, q))),
            ]),
        );
    }
    let fps = 30.0;
    let mut pos_keys = Vec::new();
    let mut att_keys = Vec::new();
    let mut next = 0.0;
    for x in samples {
        if x.t + 1e-9 < next {
            continue;
        }
        next += 1.0 / fps;
        let (p, q) = pose(x);
        let frame = (x.t * fps).round();
        pos_keys.push(Mp::map([
            ("time", Mp::F64(frame)),
            ("value", Mp::floats(&p)),
        ]));
        // three.js quaternions are (x, y, z, w).
        att_keys.push(Mp::map([
            ("time", Mp::F64(frame)),
            ("value", Mp::floats(&[q[1], q[2], q[3], q[0]])),
        ]));
    }
    push(
        "set_animation",
        "",
        Mp::map([
            ("type", Mp::s("set_animation")),
            (
                "animations",
                Mp::Arr(vec![Mp::map([
                    ("path", Mp::s(quad)),
                    (
                        "clip",
                        Mp::map([
                            ("fps", Mp::F64(fps)),
                            ("name", Mp::s("default")),
                            (
                                "tracks",
                                Mp::Arr(vec![
                                    Mp::map([
                                        ("name", Mp::s(".position")),
                                        ("type", Mp::s("vector3")),
                                        ("keys", Mp::Arr(pos_keys)),
                                    ]),
                                    Mp::map([
                                        ("name", Mp::s(".quaternion")),
                                        ("type", Mp::s("quaternion")),
                                        ("keys", Mp::Arr(att_keys)),
                                    ]),
                                ]),
                            ),
                        ]),
                    ),
                ])]),
            ),
            (
                "options",
                Mp::map([("play", Mp::Bool(true)), ("repetitions", Mp::Int(1))]),
            ),
        ]),
    );
    cmds
}
