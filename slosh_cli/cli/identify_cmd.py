"""``slosh identify``: omega_n and xi of the liquid from a depth recording of its free decay."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import click
import numpy as np

from slosh_cli import budget
from slosh_cli.cli.common import EXIT_OK, emit_json, fmt, info, progress, warn
from slosh_cli.cli.options import NUMBER, OutputFile
from slosh_cli.errors import IdentificationError, InputError

MIN_USABLE_FRACTION = 0.5
REF_FRAMES = 11


def _roi_flag(text: str | None):
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--roi must be CX,CY,R in pixels, got '{text}'", field="--roi") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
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


def _reference_indices(n: int) -> list[int]:
    """Frames for the reference image (automatic ROI): spread over the last 20 % of the record,
    where the liquid is nearest to rest."""
    lo = int(0.8 * n)
    idx = np.unique(np.linspace(lo, n - 1, min(REF_FRAMES, n - lo)).astype(int))
    return [int(i) for i in idx]


@click.command("identify")
@click.argument("recording", type=click.Path())
@click.option("--intrinsics", "intrinsics_path", default=None, metavar="FILE",
              help="Open3D PinholeCameraIntrinsic JSON (overrides the recording's).")
@click.option("--depth-scale", type=NUMBER, default=None,
              help="Depth units per metre (default: metadata, 1000; TUM 5000).")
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
@click.option("--plot", "plot_path", type=OutputFile(), default=None, metavar="PNG", help="Measured vs fitted plot.")
@click.option("--preview", type=OutputFile(), default=None, metavar="PNG", help="Draw the ROI on a depth frame.")
@click.option("--jobs", type=int, default=None, help="Worker processes (default: all cores).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress bar or status lines.")
def identify(recording, intrinsics_path, depth_scale, roi_text, start, end, radius, fill,
             min_cycles, output, alpha_out, plot_path, preview, jobs, as_json, quiet) -> int:
    """Identify the natural frequency omega_n and damping ratio xi of a liquid.

    RECORDING is a project folder (frames.csv, intrinsics.json, optional recording.yaml), a TUM
    RGB-D folder (depth.txt) or a RealSense .bag. The liquid must be opaque to the depth camera
    (milk, dyed water; clear water is invisible to IR sensors). The camera needs no extrinsic
    calibration: the rest normal is estimated from the data.
    """
    from slosh_cli.io.frame_fit import FramePool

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

    clock = {"start": time.perf_counter()}
    with FramePool(jobs) as pool:   # started first: see FramePool
        return _run(pool, clock, recording, intrinsics_path, depth_scale, roi_given, start, end, radius,
                    fill, min_cycles, output, alpha_out, plot_path, preview, as_json, quiet)


def _run(pool, clock, recording, intrinsics_path, depth_scale, roi_given, start, end, radius, fill,
         min_cycles, output, alpha_out, plot_path, preview, as_json, quiet) -> int:
    from slosh_cli.core.identify.decay_fit import fit_decay
    from slosh_cli.core.identify.plane_fit import (
        PlaneFitParams,
        mask_rays,
        rest_normal,
        roi_rays,
        rotate_rest,
        tilt_components,
    )
    from slosh_cli.core.identify.roi import find_surface, reference_image
    from slosh_cli.io import outputs
    from slosh_cli.io.frame_fit import fit_frames
    from slosh_cli.io.recording import open_recording, read_bag, read_depth_png

    path = Path(recording)
    items: list
    if path.suffix.lower() == ".bag" and path.is_file():
        rec, items = read_bag(path, intrinsics_path, depth_scale)
    else:
        rec = open_recording(path, intrinsics_path, depth_scale)
        items = list(rec.files)
    t = rec.t
    n = len(items)
    budget.check_frames(n, "the recording", path=rec.path)
    if end is not None and end <= 0:
        raise InputError(f"--end must be > 0 s after the first frame, got {end:g}", field="--end")
    if start is not None and start >= t[-1] - t[0]:
        raise InputError(f"--start {start:g} s is at or after the end of the record "
                         f"({t[-1] - t[0]:.2f} s after the first frame)", field="--start")
    k = rec.intrinsics
    shape = (k.height, k.width)

    # the reference frames: shape/bit-depth check and the automatic ROI
    ref_imgs, n_unreadable_ref = [], 0
    for i in _reference_indices(n) if n > 1 else [0]:
        img = items[i] if not isinstance(items[i], str) else read_depth_png(items[i])
        if img is None:
            n_unreadable_ref += 1
            continue
        if img.shape != shape:
            raise InputError(f"image is {img.shape[1]}x{img.shape[0]} pixels, the intrinsics say "
                             f"{k.width}x{k.height}", path=items[i] if isinstance(items[i], str) else None)
        ref_imgs.append(img)
    if not ref_imgs:
        raise InputError("none of the reference frames near the end of the record could be read "
                         "(corrupt PNGs?)", path=rec.path)
    ref = reference_image(ref_imgs) / rec.depth_scale

    auto = None
    if roi_given is not None:
        roi, roi_source = roi_given, "--roi"
    elif rec.roi is not None:
        roi, roi_source = rec.roi, "recording.yaml"
    else:
        auto = pool.call(find_surface, ref, k)
        roi_source = "automatic"
    if auto is None:
        rays = roi_rays(k, *roi)
        roi_info = {"shape": "circle", "cx": roi[0], "cy": roi[1], "r": roi[2]}
        roi_text = f"disc ({roi[0]:.1f}, {roi[1]:.1f}) r={roi[2]:.1f} px"
        roi_short = f"{roi[0]:.1f},{roi[1]:.1f},{roi[2]:.1f} px"
    else:
        rays = mask_rays(k, auto.mask)
        ell = [round(v, 2) for v in auto.ellipse]
        roi_info = {"shape": "region", "cx": auto.cx, "cy": auto.cy, "ellipse": ell,
                    "margin_px": auto.margin_px, "liquid_region_pixels": auto.region_pixels}
        roi_text = (f"region at ({auto.cx:.1f}, {auto.cy:.1f}), ~ellipse semi-axes {ell[2]:.1f} x "
                    f"{ell[3]:.1f} px at {ell[4]:.0f} deg, {auto.margin_px:.1f} px inside the liquid region")
        roi_short = f"region centred {auto.cx:.1f},{auto.cy:.1f}, {rays.size} px"
    clock["roi"] = time.perf_counter()
    if rays.size < 3:
        raise InputError(f"empty ROI: the {roi_text} holds {rays.size} pixels of the "
                         f"{k.width}x{k.height} image", field="roi")
    info(f"{n} frames, ROI ({roi_source}): {roi_text} ({rays.size} pixels)", quiet or as_json)

    with progress(range(n), length=n, label="fitting planes", quiet=quiet) as bar:
        res = fit_frames(items, rays, rec.depth_scale, shape, PlaneFitParams(), pool=pool,
                         on_progress=getattr(bar, "update", None))
    clock["frames"] = time.perf_counter()
    ok = res.ok
    counts = res.counts()
    n_ok = int(ok.sum())
    n_unreadable = counts.get("unreadable or corrupt PNG", 0)
    if n_ok < max(12, MIN_USABLE_FRACTION * n):
        detail = ", ".join(f"{v} {k_}" for k_, v in counts.items()) or "none"
        raise IdentificationError(f"too few usable frames: {n_ok} of {n} gave a surface plane "
                                  f"(rejected: {detail}); need at least "
                                  f"{max(12, math.ceil(MIN_USABLE_FRACTION * n))}")
    t_rel = t - t[0]
    n0 = rest_normal(res.normals[ok])
    tilt0 = tilt_components(res.normals[ok], n0)
    try:
        fit = fit_decay(t_rel[ok], tilt0, start=start, end=end, min_cycles=min_cycles)
    except IdentificationError as exc:
        raise IdentificationError(f"{exc} [ROI ({roi_source}) {roi_short}]") from exc
    rest = rotate_rest(n0, fit.offset)
    tilt = tilt_components(res.normals[ok], rest)
    clock["fit"] = time.perf_counter()
    model_t = np.linspace(fit.t_start, fit.t_end, max(200, int((fit.t_end - fit.t_start) * 200)))
    model_tilt = fit.predict(model_t) - fit.offset
    container = rec.container or {}
    if radius is not None:
        container = {**container, "radius": radius}
    if fill is not None:
        container = {**container, "fill": fill}
    tank = None
    if "radius" in container and "fill" in container:
        from slosh_cli.core.liquid.tank import cylinder_frequency

        tank = cylinder_frequency(container["radius"], container["fill"])

    frames_used = int(fit.used.sum())
    frames_rejected = n - n_ok
    summary = {
        "recording": str(path), "format": rec.kind,
        "omega_n": fit.omega_n, "xi": fit.xi, "omega_n_std": fit.omega_n_std, "xi_std": fit.xi_std,
        "omega_n_std_iid": fit.omega_n_std_iid, "xi_std_iid": fit.xi_std_iid,
        "frequency_hz": fit.omega_n / (2 * math.pi),
        "frames_total": n, "frames_used": frames_used, "frames_rejected": frames_rejected,
        "frames_unreadable": n_unreadable, "frames_with_plane": n_ok,
        "reject_reasons": counts, "fit_outliers": int(fit.in_region[:].sum() - frames_used),
        "fit_region_s": [fit.t_start, fit.t_end], "cycles": fit.cycles,
        "decay_ratio": fit.decay_ratio, "rms_deg": math.degrees(fit.rms),
        "roi": {**roi_info, "pixels": rays.size, "source": roi_source},
        "rest_normal_camera": rest.tolist(),
        "tank_theory_omega_n": tank, "container": container or None,
        "warnings": list(fit.warnings),
        "timing_s": {"open_and_roi": clock["roi"] - clock["start"],
                     "decode_and_planes": clock["frames"] - clock["roi"],
                     "decay_fit": clock["fit"] - clock["frames"],
                     "frames_per_s": n / max(clock["fit"] - clock["start"], 1e-9)},
    }

    # outputs, all after the fit succeeded (nothing is written on an error)
    if output:
        from slosh_cli.core.liquid.model import LiquidModel
        from slosh_cli.io.model_file import ModelFile, write_model

        extra = {"identify": {"recording": str(path), "fit_region_s": [round(fit.t_start, 4),
                                                                       round(fit.t_end, 4)],
                              "frames_used": frames_used, "frames_rejected": frames_rejected,
                              "rms_deg": round(math.degrees(fit.rms), 5),
                              **_roi_model_entry(roi_info, rays.size), "roi_source": roi_source}}
        if container:
            extra["container"] = container
        if tank is not None:
            extra["tank_theory_omega_n"] = round(tank, 5)
        write_model(output, ModelFile(LiquidModel(fit.omega_n, fit.xi), fit.omega_n_std,
                                      fit.xi_std, f"slosh identify {path.name} (free decay "
                                      f"{fit.t_start:.2f}-{fit.t_end:.2f} s, {frames_used} frames)",
                                      False, extra))
    if alpha_out:
        from slosh_cli.io.alpha_csv import write_alpha_csv

        write_alpha_csv(alpha_out, t_rel[ok], np.degrees(tilt), {
            "source": f"slosh identify {path.name}", "t0_s": f"{t[0]:.6f}",
            **({"roi_circle_px": ",".join(f"{v:.2f}" for v in roi)} if auto is None else
               {"roi_region_px": f"centre {auto.cx:.2f},{auto.cy:.2f}; ellipse "
                                 + ",".join(f"{v:.2f}" for v in auto.ellipse)
                                 + f"; {rays.size} pixels"}),
            "tilt_axes": "a: camera x made perpendicular to the rest normal; b = rest x a"})
    if plot_path:
        from slosh_cli.plots.identify_plot import plot_fit

        used_ok = fit.used
        plot_fit(plot_path, t_rel[ok], np.degrees(tilt), used_ok, model_t, np.degrees(model_tilt),
                 (fit.t_start, fit.t_end),
                 f"{path.name}: omega_n = {fit.omega_n:.3f} +- {fit.omega_n_std:.3f} rad/s, "
                 f"xi = {fit.xi:.4f} +- {fit.xi_std:.4f}")
    if preview:
        from slosh_cli.plots.identify_plot import plot_preview

        plot_preview(preview, ref, roi if auto is None else None,
                     f"{path.name}: ROI ({roi_source}) {roi_short}",
                     mask=None if auto is None else auto.mask,
                     ellipse=None if auto is None else auto.ellipse)
    outputs.commit()
    for w in fit.warnings:
        warn(w)
    if as_json:
        emit_json(summary)
    else:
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
            f"frames    {n} total, {n_ok} with a plane, {frames_used} used in the fit, "
            f"{frames_rejected} rejected" + (f" ({', '.join(f'{v} {k_}' for k_, v in counts.items())})"
                                             if counts else ""),
            f"ROI       {roi_text}, {rays.size} pixels, {roi_source}",
        ]
        click.echo("\n".join(lines))
    return EXIT_OK

