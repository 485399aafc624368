"""The replay's HTML page: meshcat's viewer inlined, the scene's commands, a legend."""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np

from t3kr.errors import ReplayError
from t3kr.experiments.run import Run
from t3kr.viewer._meshcat import meshcat
from t3kr.viewer.drawing import RobotDrawing
from t3kr.viewer.flights import flights
from t3kr.viewer.runs import is_serial_run
from t3kr.viewer.scene import OBJECT_COLORS, REFERENCE_COLOR, TARGET_COLOR, Entry, Scene

MESHCAT_BUNDLE = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
"""The meshcat viewer's JavaScript bundle, inlined in every replay."""
BACKGROUND_CSS = "linear-gradient(#ffffff, #d5dae1)"
"""The page's background, seen through the viewer's transparent canvas."""

_STYLE = """
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; background: %s; }
#t3kr-legend { position: absolute; left: 10px; bottom: 10px; padding: 8px 10px;
  background: rgba(255, 255, 255, 0.88); border: 1px solid #ccc; border-radius: 4px;
  font: 13px/1.45 sans-serif; color: #222; pointer-events: none; }
#t3kr-legend h1 { font-size: 14px; margin: 0 0 4px 0; }
#t3kr-legend .row { white-space: nowrap; }
#t3kr-legend .swatch { display: inline-block; width: 22px; height: 10px; margin-right: 6px;
  vertical-align: middle; border: 1px solid rgba(0, 0, 0, 0.25); }
#t3kr-legend .line { height: 0; border: 0; border-top: 2px solid; }
#t3kr-legend .hint { margin-top: 4px; color: #666; font-size: 11px; }
"""

_LOADER = """
(function () {
  var commands = %s;
  for (var i = 0; i < commands.length; i++) {
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) { bytes[j] = text.charCodeAt(j); }
    viewer.handle_command_bytearray(bytes);
  }
  // Copies of objects (a serial arm's ghosts): the source's geometries, shared, in new materials.
  var copies = %s;
  function recolour(material, copy) {
    var result = material.clone();
    if (result.color) { result.color.setHex(copy.color); }
    result.transparent = copy.opacity < 1.0;
    result.opacity = copy.opacity;
    return result;
  }
  copies.forEach(function (copy) {
    var object = viewer.scene_tree.find(copy.source.concat(["<object>"])).object.clone();
    object.traverse(function (node) {
      if (Array.isArray(node.material)) {
        node.material = node.material.map(function (m) { return recolour(m, copy); });
      } else if (node.material) {
        node.material = recolour(node.material, copy);
      }
    });
    viewer.scene_tree.find(copy.path.concat(["<object>"])).set_object(object);
  });
  viewer.set_dirty();
  // Show the animation controls, with the long scene tree folded.
  viewer.gui.open();
  if (viewer.gui.__folders && viewer.gui.__folders["Scene"]) { viewer.gui.__folders["Scene"].close(); }
  // "#t=1.25" in the URL: pause the animation at 1.25 s.
  function seekFromHash() {
    var t = parseFloat(new URLSearchParams(window.location.hash.slice(1)).get("t"));
    if (!isFinite(t)) { return; }
    viewer.animator.pause();
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
  }
  seekFromHash();
  window.addEventListener("hashchange", seekFromHash);
})();
"""


def _swatch(color: str, text: str, kind: str = "box", opacity: float = 1.0) -> str:
    style = f"border-top-color: {color};" if kind == "line" else f"background: {color}; opacity: {opacity:g};"
    css = "swatch line" if kind == "line" else "swatch"
    return f'<div class="row"><span class="{css}" style="{style}"></span>{html.escape(text)}</div>'


def _summary(run: Run) -> str:
    parts = [f"RMSE_x {_rmse_x_mm(run):.3f} mm"]
    run_flights = flights(run)
    if run_flights:
        target = np.asarray(run.metadata["target"], dtype=float)
        misses = [1e3 * float(np.linalg.norm(f.landing_position[:2] - target[:2])) for f in run_flights]
        parts.append("landing error " + " / ".join(f"{m:.1f}" for m in misses) + " mm")
    return ", ".join(parts)


def heading_of(run: Run, visual: RobotDrawing) -> str:
    """What the runs are of: "Scenario 1" (a T3KR run), "ur5 (example-robot-data)" (a serial arm's).

    A T3KR run without a scenario (a bare `simulate` run) is of "Simulation".
    """
    scenario = run.metadata.get("scenario")
    if not is_serial_run(run):
        return "Simulation" if scenario is None else f"Scenario {scenario}"
    return visual.title + (f", scenario {scenario}" if scenario is not None else "")


def legend_html(entries: list[Entry], visual: RobotDrawing) -> str:
    """The legend's HTML: what is drawn in which colour, with each run's RMSE_x and landing errors."""
    run = entries[0].run
    heading, point = heading_of(run, visual), visual.point_name
    rows = []
    if len(entries) == 1:
        seed = f", seed {run.metadata['seed']}" if "seed" in run.metadata else ""
        title = f"{heading}: {entries[0].label}{seed}"
        rows.append(_swatch(REFERENCE_COLOR, f"reference {point} path X_d", "line"))
        rows.append(_swatch(entries[0].color, f"actual {point} path X ({_summary(run)})", "line"))
        for flight in flights(run):
            text = f"object {flight.index + 1} ({flight.mass:g} kg), released at {flight.release_time:.3f} s"
            rows.append(_swatch(OBJECT_COLORS[flight.index % len(OBJECT_COLORS)], text))
    else:
        title = f"{heading}: {len(entries)} runs compared"
        rows.append(_swatch(REFERENCE_COLOR, f"reference {point} path X_d", "line"))
        for entry in entries:
            role = "solid robot" if entry.solid else "ghost"
            drawn = f"{point} path, objects" if flights(entry.run) else f"{point} path"
            rows.append(
                _swatch(
                    entry.color,
                    f"{entry.label} — {role}, {drawn} ({_summary(entry.run)})",
                    opacity=1.0 if entry.solid else 0.55,
                )
            )
    if "target" in run.metadata:
        rows.append(_swatch(TARGET_COLOR, "target P_f"))
    hint = (
        "Controls (top right) → Animations: play, pause, reset, time slider; "
        "#t=1.2 after the file name opens paused at 1.2 s."
    )
    return (
        f'<div id="t3kr-legend"><h1>{html.escape(title)}</h1>{"".join(rows)}'
        f'<div class="hint">{html.escape(hint)}</div></div>'
    )


def page_html(scene: Scene, title: str, legend: str) -> str:
    """The whole page: meshcat's bundle inlined, then the scene's commands and copies, decoded in order.

    Raises:
        ReplayError: meshcat's viewer bundle cannot be read.
    """
    try:
        bundle = MESHCAT_BUNDLE.read_text(encoding="utf-8")
    except OSError as error:
        raise ReplayError(
            f"meshcat's viewer bundle {MESHCAT_BUNDLE} cannot be read ({error}): reinstall meshcat"
        ) from error
    commands = json.dumps([base64.b64encode(command).decode("ascii") for command in scene.commands])
    copies = json.dumps(scene.copies)
    return "\n".join(
        [
            "<!DOCTYPE html>",
            "<html>",
            f'<head><meta charset="utf-8"><title>{html.escape(title)}</title>',
            f"<style>{_STYLE % BACKGROUND_CSS}</style></head>",
            "<body>",
            '<div id="meshcat-pane"></div>',
            legend,
            f"<script>\n{bundle}\n</script>",
            '<script>\nvar viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n'
            + _LOADER % (commands, copies)
            + "</script>",
            "</body>",
            "</html>",
            "",
        ]
    )


def _rmse_x_mm(run: Run) -> float:
    error = run.X_d[:, :3] - run.X[:, :3]
    error = error[np.all(np.isfinite(error), axis=1)]
    return 1e3 * math.sqrt(float(np.mean(np.sum(error**2, axis=1)))) if error.size else math.nan
