"""Pictures of a simulated run: a force/position plot per task, keyframes, a video.

* :func:`plot_task` — the TCP contact force components (N, world frame) and the
  height of the held part's tip along the task's insertion axis (mm above the hole
  entry, ``TaskGeometry.height``) over sim time (s), each primitive's start marked
  and numbered, the numbers listed beside the plot;
* :func:`save_png` — one rendered picture (an ``H x W x 3`` uint8 array);
* :func:`write_video` — an animated GIF (always) or MP4 (when the ``imageio-ffmpeg``
  plugin is installed) of pictures taken at a fixed rate of sim time.

Every file is written to a temporary name beside its target and renamed over it,
so a failure never leaves half a picture.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from highlap_mde.runtime.geometry import TaskGeometry
from highlap_mde.runtime.report import TaskReport
from highlap_mde.simreport.recorder import TaskTrace, primitive_spans

__all__ = ["plot_task", "save_png", "write_video", "atomic_write", "mp4_available", "VIDEO_SUFFIXES"]

VIDEO_SUFFIXES = (".gif", ".mp4")


def atomic_write(path: Path, write: Callable[[Path], object]) -> int:
    """Call ``write(tmp)`` for a temporary file beside ``path``, then rename it to ``path``;
    the size written (bytes). The temporary file keeps ``path``'s suffix (writers choose
    their format by it) and is removed when ``write`` fails."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path.stat().st_size


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def plot_task(trace: TaskTrace, report: TaskReport, path: Path) -> int:
    """Write the force/position plot of one task to ``path`` (PNG); its size in bytes."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    g = TaskGeometry(trace.task)
    t = [s.time for s in trace.samples]
    fig = Figure(figsize=(11, 6), dpi=90)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for i, label in enumerate(("Fx", "Fy", "Fz")):
        top.plot(t, [s.force[i] for s in trace.samples], label=label, linewidth=0.9)
    top.set_ylabel("TCP force (N, world)")
    top.legend(loc="upper left", fontsize=8)
    heights = [g.height((s.tcp @ g.tip).position) * 1000.0 for s in trace.samples]
    bottom.plot(t, heights, color="black", linewidth=0.9)
    bottom.axhline(g.assembled_height * 1000.0, color="grey", linestyle=":", linewidth=0.8)
    bottom.set_ylabel("tip height above hole entry (mm)")
    bottom.set_xlabel("sim time (s)")
    spans = primitive_spans(trace, report) or []
    legend = []
    for k, ((start, _end), outcome) in enumerate(zip(spans, report.outcomes, strict=True), 1):
        if start >= len(trace.samples):
            continue
        x = trace.samples[start - 1].time if start > 0 else trace.samples[0].time
        for ax in (top, bottom):
            ax.axvline(x, color="tab:red" if not outcome.ok else "tab:grey", linewidth=0.6, alpha=0.7)
        top.annotate(str(k), (x, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                     ha="left", va="bottom")
        legend.append(f"{k} {outcome.label[:38]}" + ("" if outcome.ok else f" [{outcome.status}]"))
    task = trace.task
    fig.suptitle(f"{task.name} ({task.type}): {'ok' if report.ok else report.status}", fontsize=11)
    fig.text(0.745, 0.90, "\n".join(legend[:40]), fontsize=6.5, va="top", family="monospace")
    fig.subplots_adjust(left=0.08, right=0.73, top=0.9, bottom=0.09, hspace=0.12)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))


def save_png(image: Any, path: Path) -> int:
    """Write an ``H x W x 3`` uint8 picture as PNG; its size in bytes."""
    import imageio.v3 as iio

    return atomic_write(path, lambda tmp: iio.imwrite(tmp, image, extension=".png"))


def write_video(frames: Sequence[Any], path: Path, fps: float) -> int:
    """Write ``frames`` (equal-sized ``H x W x 3`` uint8) as an animated GIF or MP4 at ``fps``."""
    import imageio.v2 as imageio

    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"{path}: a video is .gif or .mp4")

    def write(tmp: Path) -> None:
        if suffix == ".gif":
            imageio.mimsave(tmp, list(frames), format="GIF", duration=1000.0 / fps, loop=0)
        else:
            imageio.mimsave(tmp, list(frames), format="FFMPEG", fps=fps)

    return atomic_write(path, write)


def mp4_available() -> bool:
    """Whether imageio can write MP4 here (the ``imageio-ffmpeg`` plugin is installed)."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True
