"""Blitted frames and the GIF and MP4 files made of them.

matplotlib's ``FuncAnimation(..., blit=True)`` blits on screen only: ``Animation.save`` turns
blitting off and draws the whole figure twice per frame (once for the animation, once in the
writer's ``savefig``). Here the static scene is drawn once; each frame restores that background,
draws only the moving artists (``Axes.draw_artist``) and reads the canvas pixels, exactly the
steps ``FuncAnimation`` performs when it blits. The pixels then go straight to the encoder:
GIF frames are quantized to one shared palette (no per-frame palette search), MP4 frames are
piped to ffmpeg as raw RGBA.
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fleetplan.viz.artists import FleetArtists
from fleetplan.viz.frames import AnimationError, FrameState

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from PIL import Image

__all__ = ["blitted_frames", "shared_palette", "write_gif", "write_mp4"]


def blitted_frames(
    fig: Figure, artists: FleetArtists, states: Sequence[FrameState]
) -> Iterator[np.ndarray]:
    """Every frame's pixels ``(H, W, 4)`` RGBA uint8 (a fresh array each), drawn by blitting."""
    canvas = fig.canvas
    canvas.draw()  # the animated artists are left out: this is the background
    background = canvas.copy_from_bbox(fig.bbox)
    ax = artists.moving[0].axes
    for state in states:
        canvas.restore_region(background)
        for artist in artists.update(state):
            ax.draw_artist(artist)
        yield np.array(canvas.buffer_rgba())  # a contiguous copy: the canvas is reused


def shared_palette(samples: Sequence[np.ndarray]) -> Image.Image:
    """One 256-colour palette image for a whole animation: Pillow's median cut of a few sample
    frames ``(H, W, 4)`` (RGBA, opaque). The background and every vehicle colour are in them, so every frame's
    colours are near one of its entries, and one palette spares a per-frame palette search."""
    from PIL import Image

    mosaic = Image.fromarray(np.concatenate(list(samples), axis=0)).convert("RGB")
    return mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT)


def write_gif(
    frames: Iterable[np.ndarray], path: Path, fps: float, samples: Sequence[np.ndarray]
) -> None:
    """A looping GIF of ``frames`` (each ``(H, W, 4)`` RGBA uint8, opaque) at ``fps`` frames per second,
    every frame mapped to the :func:`shared_palette` of ``samples``.

    Frames are quantized as they come; Pillow keeps only each frame's change from the one before,
    so memory stays small however long the animation.
    """
    from PIL import Image

    palette = shared_palette(samples)
    images = (
        Image.fromarray(frame).convert("RGB").quantize(palette=palette, dither=Image.Dither.NONE)
        for frame in frames
    )
    first = next(images)
    # GIF delays are whole centiseconds; Pillow rounds the millisecond duration to them.
    first.save(
        path,
        format="GIF",
        save_all=True,
        append_images=images,
        duration=1000.0 / fps,
        loop=0,
        optimize=False,
    )


def write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float, size: tuple[int, int]) -> None:
    """An H.264 MP4 of ``frames`` (``(H, W, 4)`` RGBA uint8, ``size`` = ``(W, H)``) through
    ffmpeg, fed raw RGBA on its standard input."""
    from matplotlib import animation as mpl_animation

    width, height = size
    command = [
        str(mpl_animation.FFMpegWriter.bin_path()),
        "-y",
        "-loglevel",
        "error",
        *("-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{width}x{height}", "-r", f"{fps:g}"),
        *("-i", "pipe:0", "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p"),
        *("-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-f", "mp4", str(path)),
    ]
    with subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        pipe, errors = proc.stdin, proc.stderr  # both set: PIPE was asked for
        try:
            for frame in frames:
                pipe.write(frame.tobytes())  # type: ignore[union-attr]
        except BrokenPipeError:
            pass  # ffmpeg stopped early; its message and exit status follow
        finally:
            pipe.close()  # type: ignore[union-attr]
        message = errors.read().decode(errors="replace").strip()  # type: ignore[union-attr]
    if proc.returncode != 0:
        raise AnimationError(f"ffmpeg failed (exit {proc.returncode}): {message or 'no message'}")
