"""``slosh identify``: omega_n and xi of the liquid from a depth recording of its free decay."""

from __future__ import annotations

import contextlib
import math
import os
import time
from pathlib import Path

import click
import numpy as np

from slosh_cli import budget
from slosh_cli.cli.common import EXIT_OK, emit_json, fmt, info, progress, warn
from slosh_cli.cli.options import NUMBER, Number, OutputFile
from slosh_cli.errors import IdentificationError, InputError
from slosh_cli.io.csv_table import parse_numbers
from slosh_cli.io.frame_source import DEPTH_SCALE_RANGE


def _roi_flag(text: str | None):
    if text is None:
        return None
    vals = parse_numbers(text)
    if vals is None or len(vals) != 3:
        raise InputError(f"--roi must be CX,CY,R in pixels, got '{text}'", field="--roi")
    if vals[2] <= 0:
        raise InputError(f"empty ROI: radius must be > 0 pixels, got {vals[2]:g}", field="--roi")
    return tuple(vals)


def _roi_model_entry(roi_info: dict, pixels: int) -> dict:
    """The ROI as the model file records it: the circle given, or the automatic region."""
    if roi_info["shape"] == "circle":
        return {"roi_circle_px": [round(roi_info[k], 2) for k in ("cx", "cy", "r")]}
    return {"roi_region_px": {"centre": [round(roi_info["cx"], 2), round(roi_info["cy"], 2)],
                              "ellipse": roi_info["ellipse"], "pixels": int(pixels),
                              "margin_px": round(roi_info["margin_px"], 2)}}


@click.command("identify")
@click.argument("recording", type=click.Path())
@click.option("--intrinsics", "intrinsics_path", default=None, metavar="FILE",
              help="Open3D PinholeCameraIntrinsic JSON (overrides the recording's).")
@click.option("--depth-scale", type=Number(minimum=DEPTH_SCALE_RANGE[0],
                                          maximum=DEPTH_SCALE_RANGE[1]), default=None,
              help="Depth units per metre (default: metadata, 1000; TUM 5000; 1 to 1e6).")
@click.option("--roi", "roi_text", default=None, metavar="CX,CY,R",
              help="Disc of liquid surface in pixels (default: metadata, else automatic).")
@click.option("--start", type=NUMBER, default=None, help="Start of the free decay, s after the first frame.")
@click.option("--end", type=NUMBER, default=None, help="End of the free decay, s after the first frame.")
@click.option("--radius", type=NUMBER, default=None, help="Container radius, m (for tank theory).")
@click.option("--fill", type=NUMBER, default=None, help="Fill depth, m (for tank theory).")
@click.option("--min-cycles", type=NUMBER, default=5.0, show_default=True,
              help="Fewest free-decay cycles accepted.")
@click.option("-o", "--output", type=OutputFile(), default=None, metavar="MODEL.yaml",
              help="Write the model file.")
@click.option("--alpha-out", type=OutputFile(), default=None, metavar="CSV", help="Per-frame tilt components (deg).")
@click.option("--plot", "plot_path", type=OutputFile(), default=None, metavar="PNG", help="Measured vs fitted plot (PNG, or as the extension says: .pdf, .svg, ...).")
@click.option("--preview", type=OutputFile(), default=None, metavar="PNG", help="Draw the ROI on a depth frame (PNG, or as the extension says).")
@click.option("--stream-index", type=int, default=None,
              help="Which depth stream of a RealSense recording (if it has several).")
@click.option("--jobs", type=int, default=None,
              help="Threads decoding frames (default: all cores; 1: no helper process either).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress bar or status lines.")
def identify(recording, intrinsics_path, depth_scale, roi_text, start, end, radius, fill,
             min_cycles, output, alpha_out, plot_path, preview, stream_index, jobs, as_json,
             quiet) -> int:
    """Identify the natural frequency omega_n and damping ratio xi of a liquid.

    RECORDING is a project folder (frames.csv, intrinsics.json, optional recording.yaml), a TUM
    RGB-D folder (depth.txt) or a RealSense recording (.bag, .db3). The liquid must be opaque to
    the depth camera (milk, dyed water; clear water is invisible to IR sensors). The camera needs
    no extrinsic calibration: the rest normal is estimated from the data.
    """
    from slosh_cli.io.surface_process import SurfaceProcess

    max_jobs = 4 * (os.cpu_count() or 1)
    if jobs is not None and not 1 <= jobs <= max_jobs:
        raise InputError(f"--jobs must be 1-{max_jobs} (4 per core), got {jobs}", field="--jobs")
    for name, val in (("--start", start), ("--end", end)):
        if val is not None and val < 0:   # before the first frame: the shake would be fitted
            raise InputError(f"{name} must be >= 0 s (seconds after the first frame), got "
                             f"{val:g}", field=name)
    if not min_cycles > 0:
        raise InputError(f"--min-cycles must be > 0, got {min_cycles:g}", field="--min-cycles")
    roi_given = _roi_flag(roi_text)
    for name, val in (("--radius", radius), ("--fill", fill)):
        if val is not None and not val > 0:
            raise InputError(f"{name} must be > 0 m, got {val:g}", field=name)
    if start is not None and end is not None and end <= start:
        raise InputError(f"--end ({end:g} s) must be after --start ({start:g} s)", field="--end")

    started = time.perf_counter()
    threads = jobs or max(1, os.cpu_count() or 1)   # as io/frame_fit.py's default_threads
    # the ROI search's process first, before any thread exists (see io/surface_process.py)
    helper = SurfaceProcess() if roi_given is None and threads > 1 else None
    # the rest imported after the fork: the child starts its open3d import ~0.05 s earlier
    from slosh_cli.core.identify.pipeline import identify as identify_frames
    from slosh_cli.core.identify.pipeline import locate
    from slosh_cli.io import outputs
    from slosh_cli.io.frame_fit import FrameReader, pipeline_frames
    from slosh_cli.io.recording import open_recording

    with contextlib.ExitStack() as stack:
        if helper is not None:
            stack.enter_context(helper)
        source = open_recording(recording, intrinsics_path, depth_scale, stream_index)
        _check_span(source, start, end)
        dropped, first = source.out_of_order
        if dropped:
            warn(f"{source.path}: {dropped} frame(s) dropped, their timestamps not after an "
                 f"earlier frame's (the first: {first}): a frame delivered twice or a clock "
                 "corrected; the others are identified")
        missing = source.missing() if hasattr(source, "missing") else []
        if missing:
            warn(f"{source.path}: {len(missing)} listed frame file(s) missing (first: "
                 f"{missing[0]}): skipped, counted as unreadable")
        container = {**(source.container or {}),
                     **({"radius": radius} if radius is not None else {}),
                     **({"fill": fill} if fill is not None else {})}
        tank = _tank(container)
        opts = _options(source, roi_given, start, end, min_cycles, tank)
        if helper is not None and opts.roi_circle is not None:   # the recording names its ROI
            helper.kill()   # no waiting for its open3d import
            helper = None
        reader = stack.enter_context(FrameReader(source, threads))
        frames = pipeline_frames(reader, helper)
        try:   # what the recording does not allow: the one line names the recording
            located = locate(frames, opts)
            roi = located.roi
            info(f"{len(source)} frames, ROI ({roi.source}): {roi.describe()} ({roi.rays.size} "
                 "pixels)", quiet or as_json)
            with progress(range(len(source)), length=len(source), label="fitting planes",
                          quiet=quiet) as bar:
                res = identify_frames(frames, opts, located,
                                      on_progress=getattr(bar, "update", None))
        except IdentificationError as exc:
            raise IdentificationError(f"{source.path}: {exc}") from exc
    summary = _summary(source, res, container, tank, started)
    # outputs, all after the fit succeeded (nothing is written on an error)
    if output:
        _write_model(output, source, res, summary, tank)
    if alpha_out:
        _write_alpha(alpha_out, source, res)
    _plots(plot_path, preview, Path(source.path).name, res)
    outputs.commit()
    for w in res.warnings:
        warn(w)
    if as_json:
        emit_json(summary)
    else:
        click.echo(_human(summary, res, container, tank))
    return EXIT_OK


def _plots(plot_path: str | None, preview: str | None, name: str, res) -> None:
    """The measured-against-fitted plot and the ROI preview, as asked for."""
    fit = res.fit
    if plot_path:
        from slosh_cli.plots.identify_plot import plot_fit

        model_t, model_tilt = res.fitted_curve()
        plot_fit(plot_path, res.t_rel[res.ok], np.degrees(res.tilt), fit.used, model_t,
                 np.degrees(model_tilt), (fit.t_start, fit.t_end),
                 f"{name}: omega_n = {fit.omega_n:.3f} +- {fit.omega_n_std:.3f} rad/s, "
                 f"xi = {fit.xi:.4f} +- {fit.xi_std:.4f}")
    if preview:
        from slosh_cli.plots.identify_plot import plot_preview

        auto = res.roi.auto
        plot_preview(preview, res.reference_m, res.roi.circle,
                     f"{name}: ROI ({res.roi.source}) {res.roi.short()}",
                     mask=None if auto is None else auto.mask,
                     ellipse=None if auto is None else auto.ellipse)


def _tank(container: dict) -> float | None:
    """Tank theory's omega_n (rad/s) of the container, None unless radius and fill are known."""
    if "radius" not in container or "fill" not in container:
        return None
    from slosh_cli.core.liquid.tank import cylinder_frequency

    return cylinder_frequency(container["radius"], container["fill"])


def _options(source, roi_given, start, end, min_cycles, tank=None):
    """The pipeline's options from the flags and the recording; InputError for a disc without
    pixels in this image or a start past the end of the record."""
    from slosh_cli.core.identify.pipeline import IdentifyOptions, disc_roi

    t = source.t
    if start is not None and start >= t[-1] - t[0]:
        raise InputError(f"--start {start:g} s is at or after the end of the record "
                         f"({t[-1] - t[0]:.2f} s after the first frame)", field="--start")
    if roi_given is not None:
        circle, roi_source = roi_given, "--roi"
    elif source.roi is not None:
        circle, roi_source = source.roi, "recording.yaml"
    else:
        circle, roi_source = None, "automatic"
    if circle is not None:
        k = source.intrinsics
        roi = disc_roi(k, circle, roi_source)
        if roi.rays.size < 3:
            raise InputError(f"empty ROI: the {roi.describe()} holds {roi.rays.size} pixels of "
                             f"the {k.width}x{k.height} image", field="roi")
    return IdentifyOptions(roi_circle=circle, roi_source=roi_source, start=start, end=end,
                           min_cycles=min_cycles, expected_omega=tank)


def _summary(source, res, container: dict, tank: float | None, started: float) -> dict:
    """The JSON summary (also what the human output prints from)."""
    fit, st = res.fit, res.stamps
    dropped = source.out_of_order[0]   # not in the source: counted as rejected frames here
    n = res.n_frames + dropped
    reasons = res.counts() | ({"timestamp not after an earlier frame's": dropped} if dropped else {})
    return {
        "recording": str(source.path), "format": source.kind,
        "omega_n": fit.omega_n, "xi": fit.xi, "omega_n_std": fit.omega_n_std, "xi_std": fit.xi_std,
        "omega_n_std_iid": fit.omega_n_std_iid, "xi_std_iid": fit.xi_std_iid,
        "frequency_hz": fit.omega_n / (2 * math.pi),
        "frames_total": n, "frames_used": res.frames_used, "frames_rejected": n - res.n_ok,
        "frames_unreadable": res.n_unreadable, "frames_with_plane": res.n_ok,
        "frames_out_of_order": dropped, "reject_reasons": reasons,
        "frames_moving": res.n_moving, "still_window_s": None if res.window is None else
        list(res.window),
        "fit_outliers": int(fit.in_region[:].sum() - res.frames_used),
        "fit_region_s": [fit.t_start, fit.t_end], "cycles": fit.cycles,
        "decay_ratio": fit.decay_ratio, "rms_deg": math.degrees(fit.rms),
        "roi": {**res.roi.info(), "pixels": res.roi.rays.size, "source": res.roi.source},
        "rest_normal_camera": res.rest.tolist(),
        "tank_theory_omega_n": tank, "container": container or None,
        "warnings": list(res.warnings),
        "timing_s": {"open_and_roi": st["roi"] - started,
                     "decode_and_planes": st["planes"] - st["roi"],
                     "decay_fit": st["fit"] - st["planes"],
                     "frames_per_s": n / max(st["fit"] - started, 1e-9)},
    }


def _write_model(output: str, source, res, summary: dict, tank: float | None) -> None:
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.io.model_file import ModelFile, write_model

    fit = res.fit
    extra = {"identify": {"recording": str(source.path),
                          "fit_region_s": [round(fit.t_start, 4), round(fit.t_end, 4)],
                          "frames_used": res.frames_used,
                          "frames_rejected": summary["frames_rejected"],
                          "rms_deg": round(math.degrees(fit.rms), 5),
                          **_roi_model_entry(res.roi.info(), res.roi.rays.size),
                          "roi_source": res.roi.source}}
    container = summary["container"]
    if container:
        extra["container"] = container
    if tank is not None:
        extra["tank_theory_omega_n"] = round(tank, 5)
    write_model(output, ModelFile(LiquidModel(fit.omega_n, fit.xi), fit.omega_n_std, fit.xi_std,
                                  f"slosh identify {Path(source.path).name} (free decay "
                                  f"{fit.t_start:.2f}-{fit.t_end:.2f} s, {res.frames_used} frames)",
                                  False, extra))


def _write_alpha(alpha_out: str, source, res) -> None:
    from slosh_cli.io.alpha_csv import write_alpha_csv

    roi, auto = res.roi, res.roi.auto
    where = ({"roi_circle_px": ",".join(f"{v:.2f}" for v in roi.circle)} if auto is None else
             {"roi_region_px": f"centre {auto.cx:.2f},{auto.cy:.2f}; ellipse "
                               + ",".join(f"{v:.2f}" for v in auto.ellipse)
                               + f"; {roi.rays.size} pixels"})
    write_alpha_csv(alpha_out, res.t_rel[res.ok], np.degrees(res.tilt), {
        "source": f"slosh identify {Path(source.path).name}", "t0_s": f"{source.t[0]:.6f}",
        **where, "tilt_axes": "a: camera x made perpendicular to the rest normal; b = rest x a"})


def _human(summary: dict, res, container: dict, tank: float | None) -> str:
    fit = res.fit
    counts = summary["reject_reasons"]
    lines = [
        f"omega_n   {fmt(fit.omega_n, '.4f')} +- {fmt(fit.omega_n_std, '.4f')} rad/s "
        f"({fmt(summary['frequency_hz'], '.4f')} Hz)",
        f"xi        {fmt(fit.xi, '.5f')} +- {fmt(fit.xi_std, '.5f')}",
    ]
    if tank is not None:
        lines.append(f"tank theory omega_n {tank:.4f} rad/s (R = {container['radius']:g} m, "
                     f"h = {container['fill']:g} m; identified/theory = {fit.omega_n / tank:.4f})")
    lines += [
        f"free decay {fit.t_start:.2f}-{fit.t_end:.2f} s ({fit.cycles:.1f} cycles, amplitude "
        f"ratio {fit.decay_ratio:.2f}), fit RMS {math.degrees(fit.rms):.3f} deg",
        f"frames    {summary['frames_total']} total, {res.n_ok} with a plane, {res.frames_used} used in the "
        f"fit, {summary['frames_rejected']} rejected"
        + (f" ({', '.join(f'{v} {k_}' for k_, v in counts.items())})" if counts else ""),
        f"ROI       {res.roi.describe()}, {res.roi.rays.size} pixels, {res.roi.source}",
    ]
    return "\n".join(lines)


def _check_span(source, start, end) -> None:
    """The recording's size within the work budget, and --start/--end inside the record."""
    t = np.asarray(source.t, dtype=float)
    budget.check_frames(len(source), "the recording", path=source.path)
    if end is not None and end <= 0:
        raise InputError(f"--end must be > 0 s after the first frame, got {end:g}", field="--end")
    if start is not None and start >= t[-1] - t[0]:
        raise InputError(f"--start {start:g} s is at or after the end of the record "
                         f"({t[-1] - t[0]:.2f} s after the first frame)", field="--start")
