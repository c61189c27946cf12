"""A 3-D replay of a saved episode as one self-contained HTML file, in meshcat's viewer.

`export_replay(trajectory, "replay.html")` draws the shoe, both laces (link by link) and both
grippers (body and fingers) from the poses a Trajectory keeps, as a meshcat animation: orbit
controls, a time slider, play / pause / reset and a playback speed (meshcat's "Animations" panel),
and an overlay with the time, the move under way (its name and stage) and each stage's verdict
once it is judged. The file embeds meshcat's bundled three.js viewer (`main.min.js`, shipped in
the meshcat wheel) and the scene as msgpack commands, so it opens from disk with no network and
no server. Open it at a fixed time with `replay.html#t=SECONDS`.

Why meshcat: it is the visualizer of the Drake ecosystem the thesis worked in, it is maintained,
its wheel bundles its viewer, and its animation format (keyframed transforms) is what a replay
of rigid links needs; the page is meshcat's own static-HTML export (`Visualizer.static_html`),
written here without starting meshcat's ZeroMQ server.
"""
from __future__ import annotations

import base64
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, MissingExtraError
from lacectl.sim import palette
from lacectl.sim.scene import SceneConfig
from lacectl.sim.system import DEFAULT_CAMERA
from lacectl.task.task import STAGES
from lacectl.text import html_text, script_json

ARMS = ("left", "right")
# the renderers' palette (lacectl/sim/palette.py) as three.js colours, 0xRRGGBB; a screenshot test looks for the laces'
LACE_COLORS = {arm: palette.hex_rgb(palette.LACE[arm]) for arm in ARMS}
GRIPPER_COLORS = {arm: palette.hex_rgb(palette.GRIPPER[arm]) for arm in ARMS}
SHOE_COLOR, CONNECTOR_COLOR, FINGER_COLOR = map(palette.hex_rgb, (palette.SHOE, palette.CONNECTOR, palette.FINGER))


def _meshcat():
    try:
        import meshcat.animation as animation
        import meshcat.commands as commands
        import meshcat.geometry as geometry
        from meshcat.path import Path as MPath
        import umsgpack
    except ImportError as e:
        raise MissingExtraError(f"the replay needs meshcat, the extra lacectl[replay] ({e}): "
                                f"pip install 'lacectl[replay]'") from e
    return animation, commands, geometry, MPath, umsgpack


def _viewer_js() -> str:
    import meshcat
    js = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not js.is_file():
        raise MissingExtraError(f"meshcat's viewer bundle {js} is missing; reinstall it: pip install 'lacectl[replay]'")
    return js.read_text(encoding="utf-8")


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) as three.js quaternions (x, y, z, w)."""
    from scipy.spatial.transform import Rotation
    shape = R.shape[:-2]
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat().reshape(*shape, 4)


# three.js cylinders run along their local y; a lace link runs along its z, the shoe along world x
_Y_TO_Z = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])       # rotation about x by +90 deg: y -> z
_Y_TO_X = np.array([[0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]])       # rotation about z by -90 deg: y -> x


def _matrix(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def replay_timeline(traj) -> dict:
    """What the overlay shows, as plain data: per pose sample its time and the moves done; the move names
    and per stage its name, when it is judged (moves done), its verdict and why it failed."""
    poses = traj.frames or traj.links
    t0 = poses[0].time
    ends = {int(k): int(v) for k, v in traj.meta.get("stage_ends", {}).items()}
    names = list(traj.move_names) or [""] * len(traj.moves)
    stages = []
    for s, end in sorted(ends.items(), key=lambda kv: kv[1]):
        why = next((f.split(": ", 1)[1] for f in traj.failures if f.startswith(f"stage {s}:")), "")
        stages.append({"stage": s, "name": STAGES[s].name if s in STAGES else f"stage {s}", "end": end,
                       "ok": traj.success.get(s), "why": why})
    stage_of_move = []
    for m in range(len(names)):
        later = [st["stage"] for st in stages if st["end"] > m]
        stage_of_move.append(later[0] if later else None)
    other = [f for f in traj.failures if not f.startswith("stage ")]
    return {"times": [round(p.time - t0, 4) for p in poses], "moves_done": [int(p.move) for p in poses],
            "move_names": names, "move_stage": stage_of_move, "stages": stages, "failures": other,
            "duration": round(poses[-1].time - t0, 4), "backend": traj.meta.get("backend", ""),
            "condition": traj.meta.get("condition", ""), "succeeded": traj.succeeded}


def export_replay(traj, path, *, title: str | None = None, progress=None) -> Path:
    """Write `traj` (a Trajectory with its poses: Trajectory.load, or rollout(..., pose_every=...)) as a
    self-contained HTML replay at `path`; returns the path. progress(done, total, sim_s) per pose sample."""
    animation, commands, geometry, MPath, umsgpack = _meshcat()
    poses = traj.frames or traj.links
    if not poses:
        raise ConfigError("trajectory: it has no lace poses to replay (saved before lacectl kept them, or empty)")
    scene = SceneConfig.from_dict(traj.meta.get("scene"))
    n_links = poses[0].link_starts.shape[1]
    lengths = np.asarray(scene.lace.link_lengths, dtype=float)
    if len(lengths) != n_links:
        raise ConfigError(f"trajectory: {n_links} links per lace, but its scene has {len(lengths)} link lengths")
    # the camera: lacectl's default yaw and pitch, aimed at the middle of everything the replay shows
    every = np.concatenate([np.array([p.link_starts for p in poses]).reshape(-1, 3),
                            np.array([p.gripper_positions for p in poses]).reshape(-1, 3),
                            [np.asarray(scene.shoe.center) + [d * 0.5 * scene.shoe.length, 0, 0] for d in (-1, 1)]])
    every = every[np.isfinite(every).all(axis=1)]
    lo, hi = every.min(axis=0), every.max(axis=0)
    target = 0.5 * (lo + hi)
    distance = max(0.8 * float(np.linalg.norm(hi - lo)), 0.5)
    root = MPath(("lacectl",))
    cmds = []

    def put(path, geom, color, opacity=1.0):
        material = geometry.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1)
        cmds.append(commands.SetObject(geom, material, path))

    # the scene's static parts, in world coordinates under a root shifted so the camera's target is the origin
    cmds.append(commands.SetTransform(_matrix(np.eye(3), -target), root))
    cmds.append(commands.SetProperty("visible", False, MPath(("Grid",))))     # the scene has no floor
    cmds.append(commands.SetProperty("visible", False, MPath(("Axes",))))
    cmds.append(commands.SetProperty("visible", False, MPath(("Background",))))   # the page's own shows through
    sh = scene.shoe
    put(root.append("shoe"), geometry.Cylinder(sh.length, sh.radius), SHOE_COLOR)
    cmds.append(commands.SetTransform(_matrix(_Y_TO_X, sh.center), root.append("shoe")))
    a, b = poses[0].link_starts[0, 0], poses[0].link_starts[1, 0]
    span = float(np.linalg.norm(b - a))
    if span > 0:
        put(root.append("connector"), geometry.Cylinder(span, scene.connector.radius), CONNECTOR_COLOR)
        y = (b - a) / span
        x = np.cross(y, [0, 0, 1.0]) if abs(y[2]) < 0.99 else np.array([1.0, 0, 0])
        x /= np.linalg.norm(x)
        cmds.append(commands.SetTransform(_matrix(np.column_stack([x, y, np.cross(x, y)]), 0.5 * (a + b)),
                                          root.append("connector")))
    g = scene.gripper
    bx, by, _ = (0.5 * v for v in g.body_size)
    fx, fy, _ = (0.5 * v for v in g.finger_size)
    for arm in ARMS:
        for i, L in enumerate(lengths):
            link = root.append("laces").append(arm).append(f"link{i:02d}")
            put(link.append("shape"), geometry.Cylinder(float(L), scene.lace.radius), LACE_COLORS[arm])
            cmds.append(commands.SetTransform(_matrix(_Y_TO_Z, [0, 0, 0.5 * L]), link.append("shape")))
        grip = root.append("grippers").append(arm)
        put(grip.append("body"), geometry.Box(list(g.body_size)), GRIPPER_COLORS[arm])
        for k in (0, 1):
            put(grip.append(f"finger{k}").append("shape"), geometry.Box(list(g.finger_size)), FINGER_COLOR)

    # the motion: one keyframe per pose sample for every link, gripper and finger
    times = np.array([p.time for p in poses]) - poses[0].time
    starts = np.array([p.link_starts for p in poses])                  # (F, 2, n, 3)
    quats = _quat_xyzw(np.array([p.link_rotations for p in poses]))    # (F, 2, n, 4)
    gpos = np.array([p.gripper_positions for p in poses])
    gquat = _quat_xyzw(np.array([p.gripper_rotations for p in poses]))
    widths = np.array([p.widths for p in poses])
    anim = animation.Animation(default_framerate=1)
    t_list = times.tolist()

    def track(path, position, quaternion=None):
        clip = animation.AnimationClip(fps=1)
        clip.tracks["position"] = animation.AnimationTrack("position", "vector3", list(t_list), position.tolist())
        if quaternion is not None:
            clip.tracks["quaternion"] = animation.AnimationTrack("quaternion", "quaternion", list(t_list),
                                                                 quaternion.tolist())
        anim.clips[path] = clip

    total = len(ARMS) * (n_links + 1)
    done = 0
    for a_i, arm in enumerate(ARMS):
        for i in range(n_links):
            track(root.append("laces").append(arm).append(f"link{i:02d}"), starts[:, a_i, i], quats[:, a_i, i])
            done += 1
            if progress:
                progress(done, total, f"{arm} link {i}")
        grip = root.append("grippers").append(arm)
        track(grip, gpos[:, a_i], gquat[:, a_i])
        for k, sign in enumerate((-1.0, 1.0)):
            offset = np.zeros((len(poses), 3))
            offset[:, 0] = sign * (fx + 0.5 * widths[:, a_i])
            offset[:, 1] = by + fy
            track(grip.append(f"finger{k}"), offset)
        done += 1
        if progress:
            progress(done, total, f"{arm} gripper")
    cmds.append(commands.SetAnimation(anim, play=True, repetitions=1))
    blobs = [base64.b64encode(umsgpack.packb(c.lower())).decode("ascii") for c in cmds]
    timeline = replay_timeline(traj)
    eye = _camera_position(distance)
    # every string from the file is data: HTML-escaped in the <title>, \u-escaped JSON in the <script>
    # (docs/security.md); the overlay escapes it again as it writes it into its HTML
    page = _PAGE.format(title=html_text(title or _title(timeline)), viewer=_viewer_js(),
                        commands=script_json(blobs), timeline=script_json(timeline), camera=script_json(eye))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out


def _title(tl: dict) -> str:
    verdict = "succeeded" if tl["succeeded"] else "failed"
    return f"lacectl replay: {tl['backend']}, {tl['condition']}, {verdict}"


def _camera_position(d: float) -> list:
    """The eye of lacectl's default camera at distance `d` from its target, relative to the target, in
    meshcat's y-up camera frame."""
    yaw, pitch = np.radians(DEFAULT_CAMERA["yaw"]), np.radians(DEFAULT_CAMERA["pitch"])
    # the camera looks along (cos p sin y, -cos p cos y, sin p) in the world; its eye is behind the target
    look = np.array([np.cos(pitch) * np.sin(yaw), -np.cos(pitch) * np.cos(yaw), np.sin(pitch)])
    eye = -d * look
    eye[:2] *= -1          # from the other side than the render camera: the left lace on the picture's left
    return [float(eye[0]), float(eye[2]), float(-eye[1])]     # world (x, y, z) -> meshcat camera (x, z, -y)


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; background: linear-gradient(#fbfbfb, #c9cdd3); }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#lacectl-overlay {{ position: absolute; left: 10px; top: 10px; padding: 8px 12px; max-width: 48vw;
  font: 14px/1.45 system-ui, sans-serif; color: #111; background: rgba(255, 255, 255, 0.85);
  border-radius: 6px; pointer-events: none; }}
#lacectl-overlay .ok {{ color: #137a2a; font-weight: 600; }}
#lacectl-overlay .bad {{ color: #b3141e; font-weight: 600; }}
#lacectl-overlay .pending {{ color: #777; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="lacectl-overlay"></div>
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // the scene as meshcat commands (msgpack, base64), decoded and applied in order, no fetch
  var blobs = {commands};
  for (var i = 0; i < blobs.length; i++) {{
    var s = atob(blobs[i]), bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) bytes[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  viewer.set_property(["Cameras", "default", "rotated", "<object>"], "position", {camera});
  viewer.gui.open();
}})();
var lacectlTimeline = {timeline};
(function () {{
  var R = lacectlTimeline, overlay = document.getElementById("lacectl-overlay"), a = viewer.animator;
  var ENTITIES = {{"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}};
  function esc(t) {{ return String(t).replace(/[&<>"']/g, function (c) {{ return ENTITIES[c]; }}); }}
  function sample(t) {{
    var lo = 0, hi = R.times.length - 1;
    while (lo < hi) {{ var mid = (lo + hi + 1) >> 1; if (R.times[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }}
    return lo;
  }}
  function show(t) {{
    var done = R.moves_done[sample(t)], n = R.move_names.length, lines = [];
    lines.push("<b>" + esc(R.backend) + "</b>, " + esc(R.condition) + " &middot; t = " + t.toFixed(2) + " / " +
               R.duration.toFixed(2) + " s");
    if (done < n) {{
      var st = R.move_stage[done];
      // moves numbered from 0, as `lacectl demo` prints them and a failure text names them ("move 3: ...")
      lines.push("move " + done + " of 0-" + (n - 1) + (st === null ? "" : " [stage " + st + "]") + ": "
                 + esc(R.move_names[done] || "(unnamed)"));
    }} else {{
      lines.push("all " + n + " moves done");
    }}
    R.stages.forEach(function (s) {{
      var head = "stage " + s.stage + " (" + esc(s.name) + "): ";
      if (done < s.end) lines.push('<span class="pending">' + head + "judged after move " + (s.end - 1) + "</span>");
      else if (s.ok) lines.push('<span class="ok">' + head + "SUCCESS</span>");
      else lines.push('<span class="bad">' + head + "failed" + (s.why ? ": " + esc(s.why) : "") + "</span>");
    }});
    if (done >= n) R.failures.forEach(function (f) {{ lines.push('<span class="bad">' + esc(f) + "</span>"); }});
    overlay.innerHTML = lines.join("<br>");
    overlay.dataset.moves = String(done);
  }}
  var m = location.hash.match(/t=([0-9.]+)/);
  if (m) {{       // #t=SECONDS: hold the replay at that time
    var t = Math.min(parseFloat(m[1]), R.duration);
    a.pause(); a.seek(t); a.display_progress(t);
    document.body.dataset.replay = "held";
  }} else {{
    document.body.dataset.replay = "playing";
  }}
  var seen = false;
  function tick() {{
    if (a.playing) seen = true;
    else if (seen && document.body.dataset.replay === "playing") {{
      document.body.dataset.replay = "ended"; a.display_progress(R.duration);
    }}
    show(a.time);
    requestAnimationFrame(tick);
  }}
  show(a.time);
  tick();
}})();
</script>
</body>
</html>
"""
