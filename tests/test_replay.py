"""The 3-D replay: one self-contained HTML file in meshcat's viewer, checked as data and in a real headless
Chromium (Debian's package; .ci/run installs it), driven over the DevTools protocol on a pipe (stdlib only)."""
import base64
import html as html_text
import io
import json
import os
import re
import select
import shutil
import subprocess
import time

import numpy as np
import pytest
from PIL import Image

from lacectl.cli import main
from lacectl.errors import ConfigError
from lacectl.replay import ARMS, LACE_COLORS, export_replay, replay_timeline
from lacectl.run.trajectory import Trajectory

umsgpack = pytest.importorskip("umsgpack", reason="the replay extra (meshcat) is not installed")


@pytest.fixture(scope="module")
def page(stage1, tmp_path_factory):
    return export_replay(stage1, tmp_path_factory.mktemp("replay") / "stage1.html")


def _commands(html: str) -> list:
    blobs = json.loads(re.search(r"var blobs = (\[.*?\]);", html, flags=re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _bundle() -> str:
    """meshcat's three.js viewer, as the page embeds it."""
    import meshcat
    from pathlib import Path
    return (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()


def test_the_page_is_self_contained(page):
    html = page.read_text()
    bundle = _bundle()
    assert bundle[:2000] in html                       # meshcat's three.js viewer, embedded
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html)   # nothing loaded from elsewhere
    assert "fetch(" not in html.replace(bundle, "")


def test_the_scene_holds_shoe_laces_grippers_and_their_motion(stage1, page):
    cmds = _commands(page.read_text())
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    for arm in ("left", "right"):
        assert {f"/lacectl/laces/{arm}/link{i:02d}/shape" for i in range(19)} <= objects
        assert {f"/lacectl/grippers/{arm}/body", f"/lacectl/grippers/{arm}/finger0/shape"} <= objects
    assert "/lacectl/shoe" in objects
    anim = next(c for c in cmds if c["type"] == "set_animation")
    tracks = {a["path"]: a["clip"]["tracks"] for a in anim["animations"]}
    link = tracks["/lacectl/laces/left/link05"]
    times = [k["time"] for k in link[0]["keys"]]
    assert len(times) == len(stage1.frames) and times[0] == 0
    assert times[-1] == pytest.approx(stage1.frames[-1].time - stage1.frames[0].time)
    start, end = link[0]["keys"][0]["value"], link[0]["keys"][-1]["value"]
    np.testing.assert_allclose(start, stage1.frames[0].link_starts[0, 5])
    np.testing.assert_allclose(end, stage1.frames[-1].link_starts[0, 5])
    assert link[1]["name"] == ".quaternion" and len(link[1]["keys"][0]["value"]) == 4


def test_the_page_and_the_renderers_share_one_palette(page, system):
    """The PNG frames (each backend's renderer) and the replay page colour the laces, grippers, fingers, shoe and
    connector alike: the one palette of lacectl/sim/palette.py."""
    import mujoco
    from lacectl.sim import palette
    from lacectl.sim.scene import SceneConfig
    from lacectl_mujoco.system import engine_settings, scene_xml
    want = {"shoe": palette.SHOE, "connector": palette.CONNECTOR, "fingers": palette.FINGER,
            **{f"{arm} lace": palette.LACE[arm] for arm in ARMS},
            **{f"{arm} gripper": palette.GRIPPER[arm] for arm in ARMS}}
    shown = {c["path"]: c["object"]["materials"][0]["color"] for c in _commands(page.read_text())
             if c["type"] == "set_object"}
    on_page = {"shoe": shown["/lacectl/shoe"], "connector": shown["/lacectl/connector"],
               "fingers": shown["/lacectl/grippers/left/finger0/shape"],
               **{f"{arm} lace": shown[f"/lacectl/laces/{arm}/link07/shape"] for arm in ARMS},
               **{f"{arm} gripper": shown[f"/lacectl/grippers/{arm}/body"] for arm in ARMS}}
    assert on_page == {k: palette.hex_rgb(v) for k, v in want.items()}
    rgba = lambda body: {tuple(np.round(v[7], 6)) for v in system.client.getVisualShapeData(body)}   # noqa: E731
    pybullet = {"shoe": rgba(system.shoe), "connector": rgba(system.connector),
                **{f"{arm} lace": rgba(lace) for arm, lace in zip(ARMS, system.laces)},
                **{f"{arm} gripper": rgba(g.body) - {palette.FINGER} for arm, g in zip(ARMS, system.grippers)},
                "fingers": {palette.FINGER} & rgba(system.grippers[1].body)}
    assert pybullet == {k: {v} for k, v in want.items()}
    model = mujoco.MjModel.from_xml_string(scene_xml(SceneConfig(), engine_settings(SceneConfig())))
    mj = {}
    for i in range(model.ngeom):       # the shoe, connector and lace links are named geoms; a gripper's, its bodies'
        part = model.geom(i).name or model.body(model.geom_bodyid[i]).name
        key = ("fingers" if "_finger" in part else part.replace("_gripper", " gripper") if part.endswith("_gripper")
               else part.split("_")[0] + " lace" if "_lace" in part else part)
        mj.setdefault(key, set()).add(tuple(np.round(model.geom_rgba[i].astype(float), 6)))
    assert mj == {k: {v} for k, v in want.items()}


def test_the_timeline_names_moves_and_verdicts(stage1):
    tl = replay_timeline(stage1)
    assert tl["move_names"] == stage1.move_names and tl["move_stage"] == [1, 1, 1, 1]
    assert tl["stages"] == [{"stage": 1, "name": "lift both laces", "end": 4, "ok": True, "why": ""}]
    assert tl["moves_done"][0] == 0 and tl["moves_done"][-1] == 4 and tl["duration"] > 5


def test_a_failed_stage_shows_why(stage1):
    failed = Trajectory(**{**stage1.__dict__, "success": {1: False},
                           "failures": ["stage 1: left gripper does not touch the left lace"]})
    tl = replay_timeline(failed)
    assert tl["stages"][0]["ok"] is False and tl["stages"][0]["why"] == "left gripper does not touch the left lace"


def test_no_poses_is_a_clear_error(stage1, tmp_path):
    bare = Trajectory(**{**stage1.__dict__, "links": [], "frames": []})
    with pytest.raises(ConfigError, match="no lace poses to replay"):
        export_replay(bare, tmp_path / "x.html")


# --- strings from a file are data -----------------------------------------------------------------------
# script in every way a string can end a <script>, open a tag, or break a JavaScript string literal
HOSTILE = ["</script><script>document.title='pwned';window.PWNED=1</script>", "<img src=x onerror=window.PWNED=1>",
           "a\u2028b\u2029c", "<!--<script>", "</SCRIPT >", "line\nbreak", "&lt;b&gt; &amp; \"'\\ {0}"]


def _hostile(field: str) -> str:
    return f"{field}: " + " ".join(HOSTILE)


@pytest.fixture(scope="module")
def hostile(stage1, tmp_path_factory):
    """The stage-1 episode's file with script in every string the page shows, as anyone could write it."""
    path = stage1.save(tmp_path_factory.mktemp("hostile") / "hostile.npz")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(str(arrays.pop("header")))
    header["move_names"] = [_hostile(f"move {i}") for i in range(len(header["move_names"]))]
    header["success"], header["failures"] = {"1": False}, ["stage 1: " + _hostile("why"), _hostile("failure")]
    header["meta"].update(backend=_hostile("backend"), condition=_hostile("condition"))
    np.savez_compressed(path, header=np.array(json.dumps(header)), **arrays)
    return Trajectory.load(path)


def test_strings_from_the_file_stay_data_in_the_page(hostile, tmp_path):
    """Checked on the page's text, so it holds on a machine without a browser too."""
    page = export_replay(hostile, tmp_path / "h.html", title=_hostile("title")).read_text(encoding="utf-8")
    ours = page.replace(_bundle(), "")
    assert ours.lower().count("</script") == 2 and ours.lower().count("<script") == 2   # the page's own, no more
    assert "<img" not in ours and "<!--" not in ours                                   # no tag, no comment
    scripts = ours.split("</title>", 1)[1]
    assert "\u2028" not in scripts and "\u2029" not in scripts      # nor a line separator that ends a JS string
    assert f"<title>{html_text.escape(_hostile('title'))}</title>" in ours
    embedded = json.loads(re.search(r"var lacectlTimeline = (.*?);\n", ours).group(1))
    assert embedded == json.loads(json.dumps(replay_timeline(hostile)))               # every string, as it was
    assert embedded["backend"] == _hostile("backend") and embedded["move_names"][2] == _hostile("move 2")


def test_the_command_prints_the_file_s_strings_as_text(hostile, tmp_path, capsys):
    """`lacectl replay` names the backend and condition on the terminal: a line break or escape in them is shown
    escaped, not obeyed."""
    saved = hostile.save(tmp_path / "hostile.npz")
    assert main(["replay", str(saved), "--html", str(tmp_path / "h.html")]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("wrote ") and "\u2028" not in out
    assert "line\\nbreak" in out and "a\\u2028b" in out


def test_the_command_writes_the_page_and_refuses_a_bad_file(stage1, tmp_path, capsys):
    saved = stage1.save(tmp_path / "ep.npz")
    assert main(["replay", str(saved), "--html", str(tmp_path / "ep.html")]) == 0
    out = capsys.readouterr()
    assert "wrote" in out.out and (tmp_path / "ep.html").stat().st_size > 500_000
    assert "40/40" in out.err                        # the export's progress, plain lines off a terminal
    (tmp_path / "bad.npz").write_bytes(b"not a trajectory")
    assert main(["replay", str(tmp_path / "bad.npz")]) == 2
    assert "lacectl: error: trajectory" in capsys.readouterr().err


# --- in a real browser -----------------------------------------------------------------------------------
BROWSER = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)


def _onto_3_and_4(read_end, write_end):
    """In the child: the pipe ends as fds 3 and 4, inheritable (dup first: either may already be 3 or 4)."""
    r, w = os.dup(read_end), os.dup(write_end)
    os.dup2(r, 3)
    os.dup2(w, 4)


class Chromium:
    """Headless Chromium over --remote-debugging-pipe: JSON messages, NUL-terminated, on fds 3 and 4."""

    def __init__(self, profile, size=(1000, 700)):
        to_r, self._to_w = os.pipe()
        self._from_r, from_w = os.pipe()
        self.proc = subprocess.Popen(
            [BROWSER, "--headless", "--no-sandbox", "--remote-debugging-pipe", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--hide-scrollbars", f"--window-size={size[0]},{size[1]}",
             f"--user-data-dir={profile}", "--no-first-run", "about:blank"],
            close_fds=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,    # fds 3 and 4 survive exec
            preexec_fn=lambda: _onto_3_and_4(to_r, from_w))
        os.close(to_r)
        os.close(from_w)
        self._buf, self._id, self.events = b"", 0, []
        target = next(t for t in self.call("Target.getTargets")["targetInfos"] if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=target["targetId"], flatten=True)["sessionId"]
        self.call("Page.enable", session=True)

    def call(self, method, session=False, **params):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._to_w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read()
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def _read(self, deadline_s=60):
        while b"\0" not in self._buf:
            if not select.select([self._from_r], [], [], deadline_s)[0]:       # never hang the suite
                raise RuntimeError(f"chromium sent nothing for {deadline_s} s")
            chunk = os.read(self._from_r, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed its DevTools pipe")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def open(self, url):
        """Load `url` afresh (by way of about:blank: a change of fragment alone would not reload the page)."""
        self.call("Page.navigate", session=True, url="about:blank")
        self.call("Page.navigate", session=True, url=url)
        self.wait_for(f"location.href === {json.dumps(url)} && document.readyState === 'complete'", f"load {url}")
        self.events.clear()

    def js(self, expression):
        reply = self.call("Runtime.evaluate", session=True, expression=expression, returnByValue=True)
        return reply["result"].get("value")

    def wait_for(self, expression, what, deadline_s=120):
        """Poll until `expression` is true; a deadline only so a broken page cannot hang the suite."""
        end = time.monotonic() + deadline_s
        while not self.js(expression):
            if time.monotonic() > end:
                raise AssertionError(f"the replay never got to {what}")
            time.sleep(0.1)

    def screenshot(self) -> np.ndarray:
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB")).astype(int)

    def close(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


def _lace_mask(img, color):
    """Pixels of a lace's colour under lighting: the same dominant channel, the others well below it."""
    want = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255])
    main = int(np.argmax(want))
    others = [c for c in range(3) if c != main]
    return (img[..., main] > 60) & np.all(img[..., others] < 0.55 * img[..., [main]], axis=-1)


@pytest.mark.slow
@pytest.mark.skipif(BROWSER is None, reason="no Chromium on this machine (apt-get install chromium; .ci/run "
                                            "installs it where apt-get is available)")
def test_it_plays_to_the_end_in_a_real_browser(stage1, page, tmp_path):
    browser = Chromium(tmp_path / "profile")
    try:
        browser.open(page.as_uri())
        assert browser.js("document.body.dataset.replay") == "playing"
        assert browser.js("viewer.animator.duration") == pytest.approx(8.355, abs=0.1)
        browser.js("viewer.animator.mixer.timeScale = 4")         # meshcat's playback speed, to save time
        browser.wait_for("document.body.dataset.replay === 'ended'", "its end")
        overlay = browser.js("document.getElementById('lacectl-overlay').innerText")
        assert "all 4 moves done" in overlay and "stage 1 (lift both laces): SUCCESS" in overlay
        end = browser.screenshot()
        # the scene left of meshcat's controls, whose blue checkmarks and time slider are the right lace's hue
        scene = slice(0, int(browser.js("document.querySelector('.dg.main').getBoundingClientRect().left")))
        browser.open(page.as_uri() + "#t=0")
        assert browser.js("document.body.dataset.replay") == "held"
        overlay = browser.js("document.getElementById('lacectl-overlay').innerText")
        # moves numbered from 0, as `lacectl demo` prints them and a failure names them ("move 3: ...")
        assert "move 0 of 0-3 [stage 1]: tilt up and align" in overlay
        assert "stage 1 (lift both laces): judged after move 3" in overlay
        start = browser.screenshot()
        tl = replay_timeline(stage1)
        browser.open(page.as_uri() + f"#t={tl['times'][tl['moves_done'].index(2)]}")
        assert f"move 2 of 0-3 [stage 1]: {stage1.move_names[2]}" in browser.js(
            "document.getElementById('lacectl-overlay').innerText")
    finally:
        browser.close()
    Image.fromarray(end.astype(np.uint8)).save(tmp_path / "end.png")
    for arm, color in LACE_COLORS.items():
        m0, m1 = _lace_mask(start[:, scene], color), _lace_mask(end[:, scene], color)
        assert m0.sum() > 500 and m1.sum() > 500, f"the {arm} lace is not drawn ({m0.sum()}, {m1.sum()} px)"
        overlap = (m0 & m1).sum() / min(m0.sum(), m1.sum())
        top0, top1 = np.argwhere(m0)[:, 0].min(), np.argwhere(m1)[:, 0].min()
        assert overlap < 0.8, f"the {arm} lace did not move between t = 0 and the end (overlap {overlap:.2f})"
        assert top1 < top0 - 20, f"the {arm} lace was not lifted on screen (top row {top0} -> {top1})"


# elements or handlers a file could add: any img/iframe/object/embed, scripts beyond the page's two, an on*
# attribute anywhere, and in the overlay any element but the <b>, <span> and <br> it draws itself
INJECTED = """[...document.querySelectorAll('img, iframe, object, embed'), ...[...document.scripts].slice(2)]
  .map(e => e.outerHTML.slice(0, 60))
  .concat([...document.querySelectorAll('*')].filter(e => [...e.attributes].some(a => a.name.startsWith('on')))
          .map(e => e.tagName + ' with a handler'))
  .concat([...document.getElementById('lacectl-overlay').querySelectorAll('*')]
          .filter(e => !['B', 'SPAN', 'BR'].includes(e.tagName)).map(e => e.tagName + ' in the overlay'))"""


@pytest.mark.slow
@pytest.mark.skipif(BROWSER is None, reason="no Chromium on this machine (apt-get install chromium)")
def test_a_file_with_script_in_every_string_runs_nothing_in_a_real_browser(hostile, tmp_path):
    page = export_replay(hostile, tmp_path / "hostile.html")
    title = f"lacectl replay: {_hostile('backend')}, {_hostile('condition')}, failed"
    browser = Chromium(tmp_path / "profile")
    shown = {}
    try:
        for t in ("0", "1000"):           # the first move under way; the end, with every failure shown
            browser.open(page.as_uri() + f"#t={t}")
            assert browser.js("typeof window.PWNED") == "undefined"
            assert browser.js("document.title") == re.sub(r"[ \t\n\f\r]+", " ", title).strip()
            assert browser.js(INJECTED) == []
            assert browser.js("document.body.dataset.replay") == "held"     # the page's own script ran to its end
            shown[t] = browser.js("document.getElementById('lacectl-overlay').textContent")
    finally:
        browser.close()
    for field in ("backend", "condition", "move 0"):         # the text shows, literally
        assert _hostile(field) in shown["0"], field
    for field in ("why", "failure"):
        assert _hostile(field) in shown["1000"], field
