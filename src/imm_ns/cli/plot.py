"""``imm-ns plot`` and ``imm-ns list``: figure configs -> CSV -> PNG."""
from __future__ import annotations

import gc
import multiprocessing
import os
from pathlib import Path

import click

from imm_ns.cli.common import CACHE_HELP, check_out, main, stderr_line
from imm_ns.errors import InputError


def _config(c):
    """A --config value: a YAML file, or the name of a shipped config (fig3)."""
    from imm_ns.figures.kinds import builtin_names, load_builtin, load_scene
    path = Path(c)
    if c in builtin_names() and not path.exists():
        return load_builtin(c)
    if path.exists():                       # a directory, /dev/zero, unreadable: said by the reader
        return load_scene(path)
    raise InputError(f"--config: no such file: {c}; allowed: a YAML file, or a shipped config "
                     f"({', '.join(builtin_names())}: imm-ns config NAME prints one to copy)")


def _scenes(names, config):
    from imm_ns.figures.kinds import builtin_names, load_builtin
    scenes = [_config(c) for c in config]
    for name in names:
        scenes += [load_builtin(n) for n in (builtin_names() if name == "all" else [name])]
    if not scenes:
        raise InputError("plot: name a figure (e.g. fig3), 'all', or --config FILE")
    return scenes



# matplotlib builds a figure out of ~10^5 small objects: at Python's default thresholds (700, 10, 10) the
# cyclic collector took ~9 % of the drawing (the nine figures drawn alternately at both settings in one
# process: 0.91x the CPU time); with collections ~30x rarer a figure's cycles are still collected, a
# few figures later
DRAWING_GC_THRESHOLDS = (20000, 20, 20)


def _figure_worker(parent):
    """A figure worker: the DSMC workers' set-up (the terminal's Ctrl-C ignored, the parent stops the pool;
    SIGTERM ends it; it dies with the parent), and the collector's thresholds for drawing."""
    from imm_ns.dsmc.sweep import _worker_init
    _worker_init(parent)
    gc.set_threshold(*DRAWING_GC_THRESHOLDS)


def _product(job):
    """(scene, CSV text, PNG bytes or None) of one figure: its columns (DSMC from the store), then the PNG
    drawn from the CSV's own numbers."""
    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.records import format_csv, parse_csv
    scene, no_sim, cache, no_png = job
    text = format_csv(*evaluate(scene, sim="off" if no_sim else "cache", cache=cache, report=stderr_line))
    png = None
    if not no_png:
        from imm_ns.figures.kinds import png_bytes
        png = png_bytes(scene, parse_csv(text)[0])
    return scene, text, png


@main.command()
@click.argument("names", nargs=-1)
@click.option("--config", "config", multiple=True, type=str, help="A YAML figure config to run (repeatable).")
@click.option("--out", "out", default="figures", show_default=True, help="Output folder.")
@click.option("--no-png", is_flag=True, help="Write the CSV only.")
@click.option("--no-sim", is_flag=True, help="Theory only: skip the DSMC series.")
@click.option("--resim", is_flag=True, help="Rerun the DSMC series even if cached.")
@click.option("--cache", "cache", default=None, help=CACHE_HELP)
@click.option("--workers", default=None, help="Local processes for DSMC sweeps and for computing and drawing the "
              "figures (integer >= 1) [default: all cores].")
@click.option("--scheduler", default=None, help="Dask scheduler ADDRESS for DSMC sweeps (pip install imm-ns[dask]).")
def plot(names, config, out, no_png, no_sim, resim, cache, workers, scheduler):
    """Compute figure NAMES (shipped names such as fig3, or all; imm-ns list shows them): write OUT/NAME.csv, then draw
    OUT/NAME.png from it. DSMC points the figures ask for are read from the shipped results or the cache,
    else run as one sweep (forecast first; Ctrl-C stops it, rerunning resumes)."""
    from imm_ns.dsmc.store import cache_dir
    from imm_ns.dsmc.sweep import check_scheduler, check_workers
    from imm_ns.figures.records import write_all
    from imm_ns.figures.simulated import prefetch
    from imm_ns.models.state import as_number
    workers = None if workers is None else check_workers(as_number(workers, "--workers", integer=True,
                                                                   what="an integer >= 1"))
    check_scheduler(scheduler)
    cache_dir(cache)                                 # an empty --cache is an error before anything runs
    scenes = _scenes(names, config)
    outputs = [s.output for s in scenes]
    dup = sorted({o for o in outputs if outputs.count(o) > 1})
    if dup:
        raise InputError(f"plot: two configs write the same output {dup[0]!r}; give one a distinct 'output'")
    out = check_out(out)
    # the DSMC points of every figure first, as one sweep; then everything is computed and drawn in memory:
    # any input error surfaces before a file is written
    if not no_sim:
        prefetch(scenes, cache, resim, workers, scheduler, report=stderr_line)
    jobs = [(scene, no_sim, cache, no_png) for scene in scenes]
    n = min(len(jobs), workers or os.cpu_count() or 1, os.cpu_count() or 1)
    if n > 1 and "fork" in multiprocessing.get_all_start_methods():
        # every figure computed and drawn in its own forked process (matplotlib's layout and drawing are most of
        # plot all's time): two cores make it about twice as fast; errors come back as themselves
        import matplotlib                                   # loaded once, before the fork
        from concurrent.futures import ProcessPoolExecutor
        from imm_ns.figures.kinds import cost
        order = sorted(range(len(jobs)), key=lambda i: -cost(jobs[i][0]))      # the costliest first
        from imm_ns.dsmc.sweep import _stop_pool
        gc.freeze()                   # what the parent has built (modules, scenes) is never scanned in the workers
        pool = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork"), initializer=_figure_worker,
                                   initargs=(os.getpid(),))
        try:
            done = dict(zip(order, pool.map(_product, [jobs[i] for i in order])))
        except BaseException:
            # Ctrl-C, or a figure's error: the workers are stopped, not left behind. (A worker that took the
            # terminal's Ctrl-C inside a figure passed it back as that figure's result and waited for the next
            # job of a parent that had gone: idle orphans, found 38 of them after interrupted runs.)
            _stop_pool(pool, [], grace=2.0)
            raise
        finally:
            gc.unfreeze()
        pool.shutdown()
        products = [done[i] for i in range(len(jobs))]
    else:
        before = gc.get_threshold()
        gc.set_threshold(*DRAWING_GC_THRESHOLDS)
        try:
            products = [_product(job) for job in jobs]
        finally:
            gc.set_threshold(*before)
    files = [(out / f"{scene.output}.{ext}", data) for scene, text, png in products
             for ext, data in (("csv", text), ("png", png)) if data is not None]
    write_all(files)              # all written, or (disk full, permissions) none
    for scene, text, png in products:
        msg = f"wrote {out / (scene.output + '.csv')}"
        if png is not None:
            msg += f", {out / (scene.output + '.png')}"
        if scene.simulated and no_sim:
            msg += " (DSMC series skipped: --no-sim)"
        click.echo(msg)


@main.command("list")
def list_figures():
    """List the figure configs shipped with imm-ns, with their files."""
    from imm_ns.figures.kinds import builtin_names, find_config, load_builtin
    for name in builtin_names():
        click.echo(f"{name:8s} {load_builtin(name).description}\n         {find_config(name)}")
    click.echo("Copy one to change it: imm-ns config fig3 > my.yaml; then imm-ns plot --config my.yaml")


@main.command("config")
@click.argument("name")
def config_text(name):
    """Print the shipped config NAME (e.g. fig3), to copy and change: imm-ns config fig3 > my.yaml."""
    from imm_ns.figures.kinds import find_config
    click.echo(find_config(name).read_text(encoding="utf-8"), nl=False)


