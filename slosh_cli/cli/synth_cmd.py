"""``slosh synth``: render a synthetic depth recording of a sloshing glass (project layout)."""

from __future__ import annotations

import math

import click

from slosh_cli import budget
from slosh_cli.cli.common import EXIT_OK, emit_json, info, progress, warn
from slosh_cli.cli.options import NUMBER, SEED, OutputFile
from slosh_cli.errors import InputError, ModelError
from slosh_cli.io.csv_table import parse_numbers

_FLAGS = {"duration": "--duration", "fps": "--fps", "distance": "--distance",
          "camera_tilt_deg": "--camera-tilt-deg", "radius": "--radius", "fill": "--fill",
          "height": "--height", "amplitude_deg": "--amplitude-deg", "still_s": "--still",
          "noise_scale": "--noise-scale", "dropout": "--dropout", "jitter_s": "--jitter-ms",
          "drop_frames": "--drop-frames", "excite_cycles": "--shake-cycles",
          "shake_move": "--shake-move", "shake_end": "--shake-end", "omega_n": "--omega-n",
          "xi": "--xi"}
"""SynthConfig parameter -> the flag that sets it (for messages)."""


def is_realsense_name(path) -> bool:
    """Whether the output is a RealSense file (.bag, .db3) rather than a recording folder."""
    return str(path).lower().endswith((".bag", ".db3"))


def _crop(text: str | None):
    if text is None:
        return None
    try:
        vals = [int(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--crop must be X,Y,W,H in pixels, got '{text}'", field="--crop") from None
    if len(vals) != 4 or vals[2] < 8 or vals[3] < 8 or vals[0] < 0 or vals[1] < 0:
        raise InputError(f"--crop must be X,Y,W,H (W, H >= 8 pixels), got '{text}'", field="--crop")
    return vals


def _pair(text: str | None) -> tuple[float, float]:
    if text is None:
        return (0.0, 0.0)
    vals = parse_numbers(text)
    if vals is None or len(vals) != 2:
        raise InputError(f"--shake-end must be DX,DY in metres, got '{text}'", field="--shake-end")
    return (vals[0], vals[1])


def _render_warnings(cfg, scene, roi, k) -> list[str]:
    """What makes the recording unable to show its truth: an aliased slosh, a record that ends
    before the free decay, a glass outside the (cropped) image."""
    out = []
    f = cfg.omega_n / (2 * math.pi)
    if f >= cfg.fps / 2:
        out.append(f"the slosh ({f:.3g} Hz) is at or above half the frame rate ({cfg.fps:g} fps): "
                   "the recording shows an alias of it")
    if scene.excite_end >= cfg.duration:
        out.append(f"the recording ({cfg.duration:g} s) ends before the shake does "
                   f"({scene.excite_end:.3g} s): there is no free decay in it")
    cx, cy, r = roi
    if not (0 <= cx < k.width and 0 <= cy < k.height):
        out.append(f"the glass's surface (centre {cx:.0f},{cy:.0f} px) is outside the "
                   f"{k.width}x{k.height} image")
    return out


@click.command("synth")
@click.argument("out_dir", type=OutputFile(folder=lambda p: not is_realsense_name(p)))
@click.option("--omega-n", type=NUMBER, required=True, help="Natural frequency, rad/s.")
@click.option("--xi", type=NUMBER, required=True, help="Damping ratio.")
@click.option("--duration", type=NUMBER, default=10.0, show_default=True, help="Record length, s.")
@click.option("--fps", type=NUMBER, default=30.0, show_default=True, help="Frame rate, Hz.")
@click.option("--distance", type=NUMBER, default=0.8, show_default=True,
              help="Camera to liquid surface, m.")
@click.option("--camera-tilt-deg", type=NUMBER, default=15.0, show_default=True,
              help="Camera axis from the vertical, deg.")
@click.option("--radius", type=NUMBER, default=0.04, show_default=True, help="Glass inner radius, m.")
@click.option("--fill", type=NUMBER, default=0.08, show_default=True, help="Fill depth, m.")
@click.option("--height", "glass_height", type=NUMBER, default=0.11, show_default=True,
              help="Glass height, m.")
@click.option("--amplitude-deg", type=NUMBER, default=4.0, show_default=True,
              help="Surface tilt amplitude when the shake ends, deg.")
@click.option("--still", type=NUMBER, default=0.5, show_default=True, help="Rest before the shake, s.")
@click.option("--shake-cycles", type=int, default=2, show_default=True,
              help="Length of the shake, periods of omega_n.")
@click.option("--shake-move", type=NUMBER, default=0.0, show_default=True,
              help="A hand shake: the glass moved to and fro by up to this much, m.")
@click.option("--shake-end", "shake_end", default=None, metavar="DX,DY",
              help="Where the shake puts the glass down, m from where it stood (world x, y).")
@click.option("--noise-scale", type=NUMBER, default=1.0, show_default=True,
              help="Multiplies the Kinect-v2 depth noise model.")
@click.option("--dropout", type=NUMBER, default=0.005, show_default=True,
              help="Probability of a pixel without data.")
@click.option("--jitter-ms", type=NUMBER, default=2.0, show_default=True,
              help="Capture-time jitter (sd), ms.")
@click.option("--drop-frames", type=NUMBER, default=0.02, show_default=True,
              help="Probability of a dropped frame.")
@click.option("--crop", default=None, metavar="X,Y,W,H", help="Keep only this pixel window.")
@click.option("--with-roi", is_flag=True, help="Write the true ROI into recording.yaml.")
@click.option("--with-colour", is_flag=True,
              help="RealSense output: record a colour stream beside the depth stream.")
@click.option("--seed", type=SEED, default=0, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print a JSON summary on stdout.")
@click.option("--quiet", is_flag=True, help="No progress output.")
def synth(out_dir, omega_n, xi, duration, fps, distance, camera_tilt_deg, radius, fill,
          glass_height, amplitude_deg, still, shake_cycles, shake_move, shake_end, noise_scale,
          dropout,
          jitter_ms, drop_frames, crop, with_roi, with_colour, seed, as_json, quiet) -> int:
    """Render a synthetic depth recording of a glass of opaque liquid into OUT.

    A Kinect-v2-like depth camera looks down at an upright glass on a table; the glass is shaken
    (--shake-cycles periods at omega_n; by hand, moving it across the image, with --shake-move)
    and the surface then decays freely (linear model). The result is a
    project-layout recording (frames.csv, intrinsics.json, recording.yaml with `source:
    synthetic` and the true values) that `slosh identify` reads; or, if OUT ends in .db3 (or
    .bag, with pyrealsense2 2.57 or older), a RealSense recording written by librealsense's own
    recorder from a software device (depth in 1 mm units; the truth only in the JSON summary).
    """
    from slosh_cli.core.liquid.tank import cylinder_frequency
    from slosh_cli.core.synth.render import SynthConfig, prepare, render_frame
    from slosh_cli.io.model_file import liquid_problem
    from slosh_cli.io.recording import write_recording

    realsense = is_realsense_name(out_dir)
    if realsense and with_roi:
        raise InputError("--with-roi needs a folder recording (a RealSense file has no place for "
                         "it)", field="--with-roi")
    if with_colour and not realsense:
        raise InputError("--with-colour applies to RealSense output (.db3, .bag) only",
                         field="--with-colour")
    window = _crop(crop)
    problem = liquid_problem(omega_n, xi)
    if problem is not None:
        raise InputError(problem[1], field="--" + problem[0].replace("_", "-"))
    try:
        cfg = SynthConfig(omega_n=omega_n, xi=xi, duration=duration, fps=fps, distance=distance,
                          camera_tilt_deg=camera_tilt_deg, radius=radius, fill=fill,
                          height=glass_height, amplitude_deg=amplitude_deg, still_s=still,
                          excite_cycles=shake_cycles, shake_move=shake_move,
                          shake_end_xy=_pair(shake_end),
                          noise_scale=noise_scale, dropout=dropout, jitter_s=jitter_ms * 1e-3,
                          drop_frames=drop_frames, seed=seed)
    except ModelError as exc:
        raise InputError(str(exc), field=_FLAGS.get(exc.param)) from exc
    budget.check_frames(duration * fps, "the recording asked for (--duration x --fps)",
                        "--duration")
    scene = prepare(cfg)
    k = cfg.intrinsics
    roi = scene.roi_truth()
    if window is not None:
        x0, y0, w, h = window
        if x0 + w > k.width or y0 + h > k.height:
            raise InputError(f"--crop window exceeds the {k.width}x{k.height} image", field="--crop")
        k = k.cropped(x0, y0, w, h)
        roi = (roi[0] - x0, roi[1] - y0, roi[2])
    meta = {
        "source": "synthetic",
        "generator": "slosh synth",
        "depth_scale": 1000.0,
        "container": {"radius": radius, "fill": fill},
        "truth": {"omega_n": omega_n, "xi": xi, "excitation_end_s": round(scene.excite_end, 6),
                  "roi_circle": [round(v, 3) for v in roi], "camera_tilt_deg": camera_tilt_deg,
                  "distance_m": distance, "shake_move_m": shake_move,
                  "shake_end_m": list(_pair(shake_end)), "seed": seed},
    }
    if with_roi:
        meta["roi"] = {"circle": [round(v, 3) for v in roi]}
    for w in _render_warnings(cfg, scene, roi, k):
        warn(w)

    def frames():
        with progress(range(len(scene.t)), length=len(scene.t), label="rendering", quiet=quiet) as bar:
            for i in bar:
                img = render_frame(scene, i)
                if window is not None:
                    img = img[window[1]:window[1] + window[3], window[0]:window[0] + window[2]]
                yield float(scene.t[i]), img

    if realsense:
        from slosh_cli.io.realsense import write_realsense

        n = write_realsense(out_dir, k, frames(), meta["depth_scale"], fps, colour=with_colour)
    else:
        n = write_recording(out_dir, k, frames(), meta)
    summary = {"out_dir": out_dir, "frames": n, "width": k.width, "height": k.height,
               "omega_n": omega_n, "xi": xi, "tank_theory_omega_n": cylinder_frequency(radius, fill),
               "excitation_end_s": scene.excite_end, "roi_circle": list(roi)}
    if as_json:
        emit_json(summary)
    else:
        info(f"wrote {n} frames ({k.width}x{k.height}) to {out_dir}: omega_n {omega_n:g} rad/s "
             f"({omega_n / (2 * math.pi):.3f} Hz), xi {xi:g}; tank theory for R={radius:g} m, "
             f"h={fill:g} m: {summary['tank_theory_omega_n']:.3f} rad/s", quiet)
    return EXIT_OK
