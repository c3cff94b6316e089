"""The figure kinds, and the one place that tells them apart.

A config's ``kind`` picks its parser, its evaluation (scene -> columns) and its drawing (columns -> PNG):

========  ==============================  =====================================  ==============================
kind      parse (config -> scene)         evaluate (scene -> columns)            draw (columns -> figure)
========  ==============================  =====================================  ==============================
alpha     :func:`.scene.parse_scene`      :func:`.evaluate.evaluate_alpha`       :func:`.draw.render`
unsteady  :func:`.unsteady_scene.parse_unsteady`  :func:`.unsteady_scene.evaluate_unsteady`  :func:`.draw_unsteady.render_unsteady`
sonine    :func:`.sonine.parse_sonine`    :func:`.sonine.evaluate_sonine`        :func:`.draw_sonine.render_sonine`
========  ==============================  =====================================  ==============================

Everything else (the CLI, the golden files, the studies) calls :func:`load_scene`, :func:`load_builtin`,
:func:`evaluate` and :func:`png_bytes` here and never asks which kind it holds.
"""
from __future__ import annotations

from imm_ns.errors import InputError
from imm_ns.figures.config import _check_numbers, _show, builtin_names, find_config, read_config  # noqa: F401

KINDS = ("alpha", "unsteady", "sonine")


def kind_of(scene):
    return getattr(scene, "kind", "alpha")


def parse_config(data, source="<config>"):
    """The scene of the loaded YAML document ``data``: a :class:`.scene.Scene` (``kind: alpha``, the
    default) or an :class:`.unsteady_scene.UnsteadyScene` (``kind: unsteady``). Warnings raised while parsing
    (a label contradicting the parameters) are shown only if the config parses: a bad config gets its
    one-line error alone."""
    import warnings
    with warnings.catch_warnings(record=True) as held:
        warnings.simplefilter("always")
        scene = _parse_config(data, source)
    for w in held:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return scene


def _parse_config(data, source):
    w = str(source)
    if data is None:
        raise InputError(f"{w}: the config is empty; expected a YAML mapping with the keys figure, params, alpha, "
                         "panels, series (see imm-ns list and the shipped configs)")
    if not isinstance(data, dict):
        raise InputError(f"{w}: expected a YAML mapping of keys (figure, params, alpha, panels, series), got a "
                         f"{ {list: 'list', str: 'string'}.get(type(data), type(data).__name__)}")
    _check_numbers(data, w)
    kind = data.get("kind", "alpha")
    if kind not in KINDS:
        raise InputError(f"{w}: kind: unknown kind {_show(kind)}; allowed: {', '.join(KINDS)}")
    if kind == "unsteady":
        from imm_ns.figures.unsteady_scene import parse_unsteady
        return parse_unsteady(data, w)
    if kind == "sonine":
        from imm_ns.figures.sonine import parse_sonine
        return parse_sonine(data, w)
    from imm_ns.figures.scene import parse_scene
    return parse_scene(data, w)


def load_scene(path, label=None):
    """Read and parse one YAML config file; ``label`` names it in messages and records."""
    return parse_config(read_config(path), source=label or str(path))


def load_builtin(name):
    """The shipped config ``name``, labelled ``configs/<name>.yaml``."""
    return load_scene(find_config(name), label=f"configs/{name}.yaml")


def evaluate(scene, sim="run", cache=None, resim=False, workers=None, scheduler=None, report=None):
    """(columns, meta) of ``scene``, whatever its kind (see :func:`.evaluate.evaluate_alpha` for the
    arguments: ``sim`` 'run', 'cache' or 'off'; ``report`` a function of one line of text)."""
    if kind_of(scene) == "unsteady":
        from imm_ns.figures.unsteady_scene import evaluate_unsteady
        return evaluate_unsteady(scene, sim, cache, resim, report, workers=workers, scheduler=scheduler)
    if kind_of(scene) == "sonine":
        from imm_ns.figures.sonine import evaluate_sonine
        return evaluate_sonine(scene, sim, cache, resim, report, workers=workers, scheduler=scheduler)
    from imm_ns.figures.evaluate import evaluate_alpha
    return evaluate_alpha(scene, sim, cache, resim, workers=workers, scheduler=scheduler, report=report)


def renderer(scene):
    """The function drawing ``scene``'s kind (columns -> matplotlib Figure)."""
    kind = kind_of(scene)
    if kind == "unsteady":
        from imm_ns.figures.draw_unsteady import render_unsteady
        return render_unsteady
    if kind == "sonine":
        from imm_ns.figures.draw_sonine import render_sonine
        return render_sonine
    from imm_ns.figures.draw import render
    return render


def cost(scene):
    """A rough relative cost of computing and drawing ``scene``: its axes (matplotlib's layout and drawing of
    ticks and labels are most of ``plot``'s time), and for an unsteady figure its trajectories (DOP853).
    ``plot`` hands the costliest figures to its workers first, so that they finish together (fig9 last made
    two workers wait for one)."""
    kind = kind_of(scene)
    if kind == "sonine":
        return 2 * len(scene.quantities) * len(scene.conditions)
    if kind == "unsteady":
        return len(scene.panels) + sum(len(t.stems()) for t in scene.trajectories)
    return len(scene.panels)


def png_bytes(scene, columns):
    """The PNG of ``scene`` drawn from ``columns`` by its kind's drawing (:func:`.draw.png_bytes`)."""
    from imm_ns.figures import draw
    return draw.png_bytes(scene, columns, renderer(scene))
