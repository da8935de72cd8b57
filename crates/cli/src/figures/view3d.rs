//! The 3-D view of a URDF arm on a scenario's page (animated over its runs) or on the page of a
//! command that reads a log of it (over the log): the robot built from
//! the URDF's visual geometry ([`usde_urdf::view::Scene`]: boxes, cylinders, capsules, spheres,
//! and STL, COLLADA or OBJ meshes where the file names them), each joint moved by the run's `q`
//! (or held where the arm holds it), drawn by three.js 0.187.0 (vendored from npm in
//! `assets/three`, MIT). A file with no visual geometry at all (the repository's models) is drawn
//! as its joints and the segments between them.
//!
//! The library, the view's data and each mesh travel in the page gzip-compressed and in base64
//! (the browser's own `DecompressionStream` inflates them): the view adds about 0.25 MB to a
//! page instead of 0.8 MB.

use std::path::Path;

use serde_json::{json, Value};
use usde_sim::Trace;
use usde_urdf::view::{Motion, Scene, Shape};

use super::encode::{gzip_base64, short};

static THREE_JS: &str = include_str!("../../../../assets/three/three-view.min.js");

/// Frames of the animation per second of run, and at most in all.
const FRAMES_PER_SECOND: f64 = 30.0;
const MAX_FRAMES: usize = 1200;

/// Meshes past this many bytes in all are not embedded: they are left out, and the page names
/// them under the view.
const MAX_MESH_BYTES: u64 = 64 << 20;

/// three.js, compressed once per process.
pub fn three_js() -> &'static str {
    static PACKED: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    PACKED.get_or_init(|| gzip_base64(THREE_JS.as_bytes()))
}

/// `x` to 6 significant digits (the view needs no more), `null` if not finite.
fn r6(x: f64) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    short(x)
        .parse::<f64>()
        .ok()
        .and_then(|v| serde_json::Number::from_f64(v).map(Value::Number))
        .unwrap_or(Value::Null)
}

/// One motion of the arm for the view (a controller's run, a log): its label, times and `q`
/// (one vector per joint).
pub struct Run<'a> {
    pub label: &'a str,
    pub t: &'a [f64],
    pub q: &'a [Vec<f64>],
}

impl<'a> Run<'a> {
    /// A simulated run's motion.
    pub fn of(label: &'a str, trace: &'a Trace) -> Self {
        Self {
            label,
            t: &trace.t,
            q: &trace.q,
        }
    }
}

/// The view's data: the robot, its meshes, and `q` of every run (and of `reference`, drawn as a
/// ghost) at the frames' times, which span the first run. `urdf` is where the file is, for its
/// meshes.
pub fn data(scene: &Scene, urdf: &Path, runs: &[Run], reference: Option<&Run>) -> Value {
    let mut warnings: Vec<String> = Vec::new();
    let mut meshes: Vec<(String, Value)> = Vec::new();
    let mut total: u64 = 0;
    let mut mesh_id = |filename: &str, warnings: &mut Vec<String>| -> Option<usize> {
        if let Some(k) = meshes.iter().position(|(f, _)| f == filename) {
            return Some(k);
        }
        let format = Path::new(filename)
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        if !["stl", "dae", "obj"].contains(&format.as_str()) {
            warnings.push(format!(
                "mesh `{filename}`: only STL, COLLADA (.dae) and OBJ are drawn"
            ));
            return None;
        }
        let Some(path) = usde_urdf::view::resolve_mesh(urdf, filename) else {
            warnings.push(format!(
                "mesh `{filename}`: not found beside {} (nor in ROS_PACKAGE_PATH)",
                urdf.display()
            ));
            return None;
        };
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) => {
                warnings.push(format!("mesh `{}`: {e}", path.display()));
                return None;
            }
        };
        total += bytes.len() as u64;
        if total > MAX_MESH_BYTES {
            warnings.push(format!(
                "mesh `{filename}`: the meshes pass {} MB; not embedded",
                MAX_MESH_BYTES >> 20
            ));
            return None;
        }
        meshes.push((
            filename.to_string(),
            json!({ "format": format, "gz": gzip_base64(&bytes) }),
        ));
        Some(meshes.len() - 1)
    };
    let links: Vec<Value> = scene
        .links
        .iter()
        .map(|l| {
            let visuals: Vec<Value> = l
                .visuals
                .iter()
                .filter_map(|v| {
                    let shape = match &v.shape {
                        Shape::Box { size } => json!({ "box": size }),
                        Shape::Cylinder { radius, length } => {
                            json!({ "cylinder": [radius, length] })
                        }
                        Shape::Capsule { radius, length } => {
                            json!({ "capsule": [radius, length] })
                        }
                        Shape::Sphere { radius } => json!({ "sphere": radius }),
                        Shape::Mesh { filename, scale } => {
                            json!({ "mesh": mesh_id(filename, &mut warnings)?, "scale": scale })
                        }
                    };
                    Some(json!({
                        "xyz": v.origin.xyz,
                        "quaternion": v.origin.quaternion,
                        "shape": shape,
                        "rgba": v.rgba,
                    }))
                })
                .collect();
            json!({ "name": l.name, "visuals": visuals })
        })
        .collect();
    let joints: Vec<Value> = scene
        .joints
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "parent": j.parent,
                "child": j.child,
                "xyz": j.origin.xyz,
                "quaternion": j.origin.quaternion,
                "axis": j.axis,
                "motion": match j.motion {
                    Motion::Revolute => "revolute",
                    Motion::Prismatic => "prismatic",
                    Motion::Fixed => "fixed",
                },
                "arm_index": j.arm_index,
                "held": j.held,
            })
        })
        .collect();
    // The frames: evenly spaced over the first run's time, each at the nearest sample.
    let t = runs.first().map_or(&[][..], |r| r.t);
    let (start, end) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    );
    let count = (((end - start) * FRAMES_PER_SECOND).ceil() as usize + 1)
        .clamp(1, MAX_FRAMES)
        .min(t.len().max(1));
    let times: Vec<f64> = (0..count)
        .map(|k| {
            if count == 1 {
                start
            } else {
                start + (end - start) * k as f64 / (count - 1) as f64
            }
        })
        .collect();
    let at = |run: &Run| -> Vec<Vec<Value>> {
        let mut i = 0;
        times
            .iter()
            .map(|&time| {
                while i + 1 < run.t.len() && (run.t[i + 1] - time).abs() <= (run.t[i] - time).abs()
                {
                    i += 1;
                }
                run.q
                    .iter()
                    .map(|q| q.get(i).map_or(Value::Null, |&x| r6(x)))
                    .collect()
            })
            .collect()
    };
    let frames: Vec<Value> = runs
        .iter()
        .map(|r| json!({ "label": r.label, "q": at(r) }))
        .collect();
    let reference = reference.map_or(Value::Null, |r| json!(at(r)));
    json!({
        "root": scene.root,
        "has_visuals": scene.has_visuals(),
        "links": links,
        "joints": joints,
        "meshes": meshes.into_iter().map(|(name, m)| {
            let mut m = m;
            m["name"] = json!(name);
            m
        }).collect::<Vec<_>>(),
        "t": times.iter().map(|&x| r6(x)).collect::<Vec<_>>(),
        "runs": frames,
        "reference": reference,
        "warnings": warnings,
    })
}

/// The view's part of the page: its panel (filled by [`SCRIPT`]), its data and the library.
pub fn html(data: &Value) -> String {
    let json = gzip_base64(data.to_string().as_bytes());
    let ghost = if data["reference"].is_null() {
        ""
    } else {
        " The reference q_d is drawn as a ghost."
    };
    format!(
        "<h2>The arm, over the run</h2>\n<p class=\"note\">Drag to turn, scroll to zoom, right-drag \
         to pan. The arm follows the slider, <em>Play</em>, and the cursor over any chart of time.\
         {ghost}</p>\n\
         <div id=\"view-controls\"><button id=\"view-play\" type=\"button\">Play</button> \
         <input id=\"view-time\" type=\"range\" min=\"0\" value=\"0\" step=\"1\"> \
         <span id=\"view-clock\"></span> <select id=\"view-run\"></select> \
         <label><input id=\"view-ghost\" type=\"checkbox\" checked> reference</label></div>\n\
         <div id=\"view\"></div>\n<p class=\"note\" id=\"view-warnings\"></p>\n\
         <script type=\"application/octet-stream\" id=\"view-data\">{json}</script>\n\
         <script type=\"application/octet-stream\" id=\"three-gz\">{}</script>\n",
        three_js()
    )
}

/// The view's behaviour (after the charts' script, which calls `usdeViewTime(t)` on the cursor).
pub const SCRIPT: &str = r#"
"use strict";
async function usdeView() {
  const V = JSON.parse(new TextDecoder().decode(await gunzip(document.getElementById("view-data").textContent)));
  const code = new TextDecoder().decode(await gunzip(document.getElementById("three-gz").textContent));
  const lib = document.createElement("script");
  lib.textContent = code;
  document.head.appendChild(lib);
  const T = window.THREE;
  const el = document.getElementById("view");
  const width = Math.max(320, el.clientWidth), height = 480;
  const renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(width, height);
  el.appendChild(renderer.domElement);
  const scene = new T.Scene();
  scene.background = new T.Color(0xf4f5f7);
  scene.add(new T.AmbientLight(0xffffff, 1.2));
  const sun = new T.DirectionalLight(0xffffff, 2.0);
  sun.position.set(2, -3, 4);
  scene.add(sun);
  const camera = new T.PerspectiveCamera(40, width / height, 0.01, 100);
  camera.up.set(0, 0, 1);
  const controls = new T.OrbitControls(camera, renderer.domElement);
  const meshes = [];
  for (const m of V.meshes) {
    const bytes = await gunzip(m.gz);
    let object;
    if (m.format === "stl") {
      const geometry = new T.STLLoader().parse(bytes.buffer);
      object = new T.Mesh(geometry, new T.MeshStandardMaterial({ color: 0xb0b4bb }));
      object.userData.plain = true;
    } else if (m.format === "obj") {
      object = new T.OBJLoader().parse(new TextDecoder().decode(bytes));
      object.userData.plain = true;
    } else {
      // COLLADA: three turns a Z_UP file to Y_UP; the URDF's frames are the file's own (as
      // RViz draws it), so the file is read as it is and a Y_UP one turned to Z up. Images are
      // dropped (the page opens from disk and fetches nothing): the materials' colours stay.
      let text = new TextDecoder().decode(bytes);
      const yUp = !/<up_axis>\s*Z_UP\s*<\/up_axis>/.test(text);
      text = text.replace(/<up_axis>\s*Z_UP\s*<\/up_axis>/, "<up_axis>Y_UP</up_axis>")
                 .replace(/<init_from>[^<]*\.(png|jpe?g|tga|bmp|tiff?)\s*<\/init_from>/gi, "<init_from></init_from>");
      object = new T.ColladaLoader().parse(text, "").scene;
      object.rotation.set(yUp ? Math.PI / 2 : 0, 0, 0);
      const wrap = new T.Group();
      wrap.add(object);
      object = wrap;
    }
    meshes.push(object);
  }
  const pose = (o, p) => { o.position.set(...p.xyz); o.quaternion.set(...p.quaternion); };
  const material = (rgba, ghost) => new T.MeshStandardMaterial({
    color: rgba ? new T.Color(rgba[0], rgba[1], rgba[2]) : new T.Color(0x9aa3ad),
    transparent: ghost || (rgba && rgba[3] < 1), opacity: ghost ? 0.18 : (rgba ? rgba[3] : 1),
    depthWrite: !ghost, metalness: 0.1, roughness: 0.6 });
  const alongZ = (g) => { g.rotateX(Math.PI / 2); return g; };
  function shape(v, ghost) {
    const s = v.shape;
    if (s.box) return new T.Mesh(new T.BoxGeometry(...s.box), material(v.rgba, ghost));
    if (s.cylinder) return new T.Mesh(alongZ(new T.CylinderGeometry(s.cylinder[0], s.cylinder[0], s.cylinder[1], 32)), material(v.rgba, ghost));
    if (s.capsule) return new T.Mesh(alongZ(new T.CapsuleGeometry(s.capsule[0], s.capsule[1], 8, 24)), material(v.rgba, ghost));
    if (s.sphere !== undefined) return new T.Mesh(new T.SphereGeometry(s.sphere, 32, 16), material(v.rgba, ghost));
    const o = meshes[s.mesh].clone(true);
    o.scale.set(...s.scale);
    if (ghost || (o.userData.plain && v.rgba))
      o.traverse(c => { if (c.isMesh) c.material = material(v.rgba, ghost); });
    return o;
  }
  // The robot as a tree of frames: link -> joint origin -> joint motion -> child link.
  function build(ghost) {
    const links = new Map(V.links.map(l => [l.name, new T.Group()]));
    const movers = [];
    for (const j of V.joints) {
      const origin = new T.Group(), motion = new T.Group();
      pose(origin, j);
      links.get(j.parent).add(origin);
      origin.add(motion);
      motion.add(links.get(j.child));
      movers.push([j, motion, new T.Vector3(...j.axis)]);
    }
    for (const l of V.links) for (const v of l.visuals) {
      const o = shape(v, ghost), frame = new T.Group();
      pose(frame, v);
      frame.add(o);
      links.get(l.name).add(frame);
    }
    if (!V.has_visuals) {
      // No visual geometry in the file: a sphere at every joint, a rod to the next one.
      const grey = [0.55, 0.6, 0.66, 1], accent = [0.12, 0.47, 0.71, 1];
      for (const j of V.joints) {
        const a = new T.Vector3(0, 0, 0), b = new T.Vector3(...j.xyz), length = a.distanceTo(b);
        const parent = links.get(j.parent);
        if (length > 1e-6) {
          const rod = new T.Mesh(new T.CylinderGeometry(0.02, 0.02, length, 16), material(grey, ghost));
          rod.position.copy(b).multiplyScalar(0.5);
          rod.quaternion.setFromUnitVectors(new T.Vector3(0, 1, 0), b.clone().normalize());
          parent.add(rod);
        }
        const ball = new T.Mesh(new T.SphereGeometry(0.035, 24, 12), material(j.arm_index === null ? grey : accent, ghost));
        ball.position.copy(b);
        parent.add(ball);
      }
    }
    const root = links.get(V.root);
    scene.add(root);
    return { root, links, movers };
  }
  const robot = build(false), ghost = build(true);
  function setPose(r, q) {
    for (const [j, motion, axis] of r.movers) {
      const x = j.arm_index === null ? j.held : (q[j.arm_index] ?? 0);
      if (j.motion === "revolute") motion.quaternion.setFromAxisAngle(axis, x);
      else if (j.motion === "prismatic") motion.position.copy(axis).multiplyScalar(x);
    }
    r.root.updateMatrixWorld(true);
  }
  const slider = document.getElementById("view-time"), clock = document.getElementById("view-clock");
  const select = document.getElementById("view-run"), ghostBox = document.getElementById("view-ghost");
  slider.max = String(V.t.length - 1);
  if (!V.reference) ghostBox.parentNode.style.display = "none";
  V.runs.forEach((r, i) => { const o = document.createElement("option"); o.value = i; o.textContent = r.label; select.appendChild(o); });
  let frame = 0;
  function show(k) {
    frame = Math.max(0, Math.min(V.t.length - 1, k));
    setPose(robot, V.runs[Number(select.value) || 0].q[frame]);
    if (V.reference) setPose(ghost, V.reference[frame]);
    ghost.root.visible = ghostBox.checked && !!V.reference;
    slider.value = String(frame);
    clock.textContent = "t = " + V.t[frame].toFixed(3) + " s";
    renderer.render(scene, camera);
  }
  // Frame the arm: its bounds over the run (ten frames), with the root frame's origin.
  const box = new T.Box3().setFromPoints([new T.Vector3(0, 0, 0)]);
  for (let i = 0; i < 10; i++) {
    show(Math.round(i * (V.t.length - 1) / 9));
    box.union(new T.Box3().setFromObject(robot.root));
  }
  show(0);
  const centre = box.getCenter(new T.Vector3());
  const size = Math.max(0.3, box.getSize(new T.Vector3()).length());
  camera.position.set(centre.x + 0.75 * size, centre.y - 0.95 * size, centre.z + 0.55 * size);
  // The floor of the root frame (z = 0), a 10 cm grid.
  const cells = Math.max(4, Math.ceil(2 * size / 0.1));
  const grid = new T.GridHelper(cells * 0.1, cells, 0xc8ccd2, 0xdde0e4);
  grid.rotateX(Math.PI / 2);
  scene.add(grid);
  scene.add(new T.AxesHelper(0.15));
  controls.target.copy(centre);
  controls.update();
  renderer.render(scene, camera);
  controls.addEventListener("change", () => renderer.render(scene, camera));
  slider.addEventListener("input", () => show(Number(slider.value)));
  select.addEventListener("change", () => show(frame));
  ghostBox.addEventListener("change", () => show(frame));
  let playing = null;
  document.getElementById("view-play").addEventListener("click", e => {
    if (playing) { cancelAnimationFrame(playing); playing = null; e.target.textContent = "Play"; return; }
    e.target.textContent = "Pause";
    const t0 = performance.now() / 1000 - V.t[frame] + V.t[0];
    const tick = () => {
      const now = performance.now() / 1000 - t0 + V.t[0];
      let k = frame;
      while (k + 1 < V.t.length && V.t[k + 1] <= now) k++;
      show(k);
      if (k + 1 >= V.t.length) { playing = null; e.target.textContent = "Play"; return; }
      playing = requestAnimationFrame(tick);
    };
    playing = requestAnimationFrame(tick);
  });
  document.getElementById("view-warnings").textContent = V.warnings.join(" ");
  window.usdeViewTime = (t) => {
    let k = 0;
    while (k + 1 < V.t.length && Math.abs(V.t[k + 1] - t) <= Math.abs(V.t[k] - t)) k++;
    show(k);
  };
  // For tests and the curious: where a link's frame is at a frame of a run.
  const arm = V.joints.filter(j => j.arm_index !== null).sort((a, b) => a.arm_index - b.arm_index);
  window.usdeView = {
    armJoints: arm.map(j => j.name), tip: arm.length ? arm[arm.length - 1].child : V.root,
    frames: V.t.length, show, frame: () => frame, renderer, scene, camera,
    q: (k, run) => V.runs[run || 0].q[k],
    time: (k) => V.t[k],
    linkPosition: (name) => robot.links.get(name).getWorldPosition(new T.Vector3()).toArray(),
    linkQuaternion: (name) => robot.links.get(name).getWorldQuaternion(new T.Quaternion()).toArray(),
  };
}
if (document.getElementById("view-data")) {
  window.usdeViewReady = usdeView().then(() => true, (e) => {
    document.getElementById("view").textContent = "The 3-D view could not start: " + e.message;
    console.error(e);
    return false;
  });
}
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use base64::Engine as _;
    use flate2::read::GzDecoder;
    use std::io::Read as _;

    fn gunzip(b64: &str) -> Vec<u8> {
        let packed = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        let mut out = Vec::new();
        GzDecoder::new(&packed[..]).read_to_end(&mut out).unwrap();
        out
    }

    /// A trace of `n` samples every `dt` with q_j = j + t and q_d = -q.
    fn trace(n: usize, dt: f64) -> Trace {
        let mut t = Trace::with_capacity(2, n);
        for i in 0..n {
            let time = i as f64 * dt;
            t.t.push(time);
            for j in 0..2 {
                t.q[j].push(j as f64 + time);
                t.q_d[j].push(-(j as f64 + time));
            }
        }
        t
    }

    const URDF: &str = r#"<robot name="r">
      <link name="base"><visual><geometry><mesh filename="package://pkg/meshes/base.stl"/></geometry></visual>
        <visual><geometry><mesh filename="missing.stl"/></geometry></visual>
        <visual><geometry><mesh filename="part.3ds"/></geometry></visual></link>
      <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><geometry><mesh filename="package://pkg/meshes/base.stl" scale="2 2 2"/></geometry></visual></link>
      <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
    </robot>"#;

    #[test]
    fn frames_sample_every_run_at_the_nearest_time_and_meshes_are_embedded_once() {
        let root = std::env::temp_dir().join(format!("usde-view3d-{}", std::process::id()));
        std::fs::create_dir_all(root.join("pkg/urdf")).unwrap();
        std::fs::create_dir_all(root.join("pkg/meshes")).unwrap();
        let stl = b"solid s\nendsolid s\n";
        std::fs::write(root.join("pkg/meshes/base.stl"), stl).unwrap();
        let urdf = root.join("pkg/urdf/r.urdf");
        let arm = usde_urdf::UrdfArm::from_urdf("r.urdf", URDF).unwrap();
        // 2 s at 1 kHz: 61 frames at 30 per second, each at its sample.
        let (a, b) = (trace(2001, 1e-3), trace(2001, 1e-3));
        let runs = [Run::of("PD", &a), Run::of("USDE", &b)];
        let reference = Run {
            label: "q_d",
            t: &a.t,
            q: &a.q_d,
        };
        let v = data(&arm.scene, &urdf, &runs, Some(&reference));
        let t = v["t"].as_array().unwrap();
        assert_eq!(t.len(), 61);
        assert_eq!(v["runs"].as_array().unwrap().len(), 2);
        assert_eq!(v["runs"][1]["label"], "USDE");
        for (k, time) in t.iter().enumerate() {
            let time = time.as_f64().unwrap();
            assert!((time - k as f64 / 30.0).abs() < 1e-5, "{k} {time}");
            for j in 0..2 {
                let q = v["runs"][0]["q"][k][j].as_f64().unwrap();
                // The nearest sample (1 ms apart), to 6 digits.
                assert!(
                    (q - (j as f64 + time)).abs() < 5e-4 + 1e-5 * q.abs(),
                    "{k} {j} {q}"
                );
                let r = v["reference"][k][j].as_f64().unwrap();
                assert!((r + q).abs() < 1e-12 + 1e-5 * q.abs(), "{r} {q}");
            }
        }
        // One mesh, embedded once for two visuals, byte for byte; the missing file and the
        // unknown format are named and left out.
        let meshes = v["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 1);
        assert_eq!(meshes[0]["format"], "stl");
        assert_eq!(gunzip(meshes[0]["gz"].as_str().unwrap()), stl);
        assert_eq!(v["links"][0]["visuals"].as_array().unwrap().len(), 1);
        assert_eq!(v["links"][1]["visuals"][0]["shape"]["mesh"], 0);
        assert_eq!(
            v["links"][1]["visuals"][0]["shape"]["scale"],
            json!([2.0, 2.0, 2.0])
        );
        let warnings: Vec<&str> = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].contains("missing.stl") && warnings[0].contains("not found"));
        assert!(warnings[1].contains("part.3ds") && warnings[1].contains("STL"));
        assert_eq!(v["joints"][1]["arm_index"], 1);
        assert_eq!(v["joints"][1]["xyz"], json!([1.0, 0.0, 0.0]));
        // The page carries it compressed, whole.
        let page = html(&v);
        let packed = page
            .split("id=\"view-data\">")
            .nth(1)
            .and_then(|s| s.split("</script>").next())
            .unwrap();
        let back: Value = serde_json::from_slice(&gunzip(packed)).unwrap();
        assert_eq!(back, v);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_short_run_has_a_frame_per_sample_and_a_long_one_at_most_the_cap() {
        let arm = usde_urdf::UrdfArm::from_urdf("r.urdf", URDF).unwrap();
        let short = trace(5, 0.1);
        let v = data(
            &arm.scene,
            Path::new("r.urdf"),
            &[Run::of("PD", &short)],
            None,
        );
        assert_eq!(v["t"].as_array().unwrap().len(), 5);
        let long = trace(200_001, 1e-3);
        let v = data(
            &arm.scene,
            Path::new("r.urdf"),
            &[Run::of("PD", &long)],
            None,
        );
        let t = v["t"].as_array().unwrap();
        assert_eq!(t.len(), MAX_FRAMES);
        assert_eq!(t.last().unwrap().as_f64(), Some(200.0));
    }

    #[test]
    fn the_library_is_embedded_whole_and_smaller() {
        let packed = base64::engine::general_purpose::STANDARD
            .decode(three_js())
            .unwrap();
        let mut text = String::new();
        GzDecoder::new(&packed[..])
            .read_to_string(&mut text)
            .unwrap();
        assert_eq!(text, THREE_JS);
        assert!(
            three_js().len() < THREE_JS.len() / 2,
            "{}",
            three_js().len()
        );
    }
}
