"""The hostile-input corpus: malformed, extreme and hostile inputs for every command.

Each case is a command line, the files it needs (made from the shipped samples in ``data/``,
edited), the exit codes it may end with, and which files it may write when it succeeds.
``tests/hostile/test_corpus.py`` runs every case through the real CLI in a subprocess and checks
what the README promises (exit code, one ``error:`` line, no traceback, inputs and existing
outputs byte-identical, no temporary file left, a time and a memory bound).

    python scripts/hostile_corpus.py OUT_DIR     # writes every case into OUT_DIR/NAME/

Placeholders in a command line: ``{d}`` is the case's folder. ``quick`` cases (refusals that
need no heavy import) also run in the default test run.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"

OK, LIMIT, BAD, ABORTED = 0, 1, 2, 130


@dataclass(frozen=True)
class Case:
    """One hostile input.

    Attributes:
        name: unique, a folder name.
        args: the command line after ``slosh`` (``{d}``: the case's folder).
        allowed: exit codes the case may end with.
        make: writes the case's files into its folder.
        written: files (relative) a successful run may create or change.
        quick: part of the default (fast) test run.
        interrupt_after: send SIGINT to the process group after this many seconds.
        max_s: wall-clock bound of the run.
        known: why the case is expected to fail on this branch (xfail), if it is.
    """

    name: str
    args: tuple[str, ...]
    allowed: tuple[int, ...]
    make: Callable[[Path], None] = lambda d: None
    written: tuple[str, ...] = ()
    quick: bool = False
    interrupt_after: float | None = None
    max_s: float = 60.0
    known: str | None = None


# ----------------------------------------------------------------------------- file makers
def _text(name: str) -> str:
    return (DATA / name).read_text(encoding="utf-8")


def _write(rel: str, content: str | bytes) -> Callable[[Path], None]:
    def make(d: Path) -> None:
        p = d / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8")
    return make


def _all(*makers: Callable[[Path], None]) -> Callable[[Path], None]:
    def make(d: Path) -> None:
        for m in makers:
            m(d)
    return make


def _path(old: str | None = None, new: str = "", extra: str = "", name: str = "p.yaml"):
    text = _text("sample_path.yaml")
    if old is not None:
        assert old in text, old
        text = text.replace(old, new)
    return _write(name, text + extra)


def _traj_lines() -> list[str]:
    return _text("sample_traj.csv").splitlines()


def _header_index(lines: list[str]) -> int:
    return next(i for i, ln in enumerate(lines) if ln.startswith("t_s"))


def _traj(edit: Callable[[list[str]], list[str]], name: str = "t.csv"):
    return _write(name, "\n".join(edit(_traj_lines())) + "\n")


def _cell(row: int, col: int, value: str):
    """The sample trajectory with one data cell replaced (row 0 = first data row)."""
    def edit(lines):
        k = _header_index(lines) + 1 + row
        cells = lines[k].split(",")
        cells[col] = value
        lines[k] = ",".join(cells)
        return lines
    return edit


def _meta(key: str, value: str):
    def edit(lines):
        for i, ln in enumerate(lines):
            if ln.startswith(f"# {key}:"):
                lines[i] = f"# {key}: {value}"
        return lines
    return edit


def _shift_time(after_row: int, by: float):
    def edit(lines):
        k0 = _header_index(lines)
        for i in range(k0 + 1 + after_row, len(lines)):
            cells = lines[i].split(",")
            cells[0] = f"{float(cells[0]) + by:.6f}"
            lines[i] = ",".join(cells)
        return lines
    return edit


def _add_column(name: str, fn: Callable[[list[str]], str]):
    def edit(lines):
        k0 = _header_index(lines)
        lines[k0] += "," + name
        for i in range(k0 + 1, len(lines)):
            lines[i] += "," + fn(lines[i].split(","))
        return lines
    return edit


def _recording(edit: Callable[[Path], None] | None = None, name: str = "rec"):
    def make(d: Path) -> None:
        shutil.copytree(DATA / "sample_recording", d / name)
        if edit is not None:
            edit(d / name)
    return make


def _frames_line(k: int, text: str):
    def edit(rec: Path) -> None:
        lines = (rec / "frames.csv").read_text().splitlines()
        lines[k] = text
        (rec / "frames.csv").write_text("\n".join(lines) + "\n")
    return edit


def _fifo(rel: str):
    def make(d: Path) -> None:
        (d / rel).parent.mkdir(parents=True, exist_ok=True)
        os.mkfifo(d / rel)
    return make


def _symlink(rel: str, target: str):
    def make(d: Path) -> None:
        os.symlink(target, d / rel)
    return make


def _many_pass_through(n: int) -> str:
    lines, out, skip = _text("sample_path.yaml").splitlines(), [], False
    for ln in lines:
        if ln.startswith("waypoints:"):
            out.append("waypoints:")
            out += [f"  - {{xyz: [0.45, {0.25 - 0.5 * (i + 1) / n:.6f}, 0.40], pass: true}}"
                    for i in range(n - 1)]
            out.append("  - {xyz: [0.45, -0.25, 0.40]}")
            skip = True
            continue
        if skip and ln.startswith("  - "):
            continue
        skip = False
        out.append(ln)
    return "\n".join(out) + "\n"


def _alias_bomb() -> str:
    levels = ["&a [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        prev, cur = "abcdefghij"[i - 1], "abcdefghij"[i]
        levels.append(f"&{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "[" + ", ".join(levels) + "]"


GOOD = "yesterday's good output, must survive a failed run\n"
NOISE = bytes((i * 73 + 11) % 256 for i in range(4096))   # not UTF-8 (deterministic)
TRAJ = ("verify", "{d}/t.csv")
PLAN = ("plan", "{d}/p.yaml", "-o", "{d}/out.csv")


# ----------------------------------------------------------------------------- the cases
def _verify_cases() -> list[Case]:
    c = []
    bad_cells = {"nan": "nan", "inf": "-inf", "underscore": "0_450", "arabic": "\u0661\u0662",
                 "fullwidth": "\uff11", "word": "abc", "huge": "1e308", "empty_cell": ""}
    for key, val in bad_cells.items():
        c.append(Case(f"verify_cell_{key}", TRAJ, (BAD,), _traj(_cell(50, 2, val))))
    c += [
        Case("verify_ragged_row", TRAJ, (BAD,), _traj(lambda ls: ls[:20] + [ls[20] + ",1"] + ls[21:])),
        Case("verify_time_decreasing", TRAJ, (BAD,), _traj(_cell(30, 0, "0.001"))),
        Case("verify_time_repeated", TRAJ, (BAD,), _traj(_cell(31, 0, "0.120000"))),
        Case("verify_unknown_column", TRAJ, (BAD,), _traj(_add_column("w_m", lambda r: "0"))),
        Case("verify_unknown_unit", TRAJ, (BAD,), _traj(_add_column("alpha_grad", lambda r: "0"))),
        Case("verify_duplicate_column", TRAJ, (BAD,), _traj(_add_column("x_m", lambda r: r[1]))),
        Case("verify_two_units_of_y", TRAJ, (BAD,),
             _traj(_add_column("y_mm", lambda r: f"{float(r[2]) * 1000 + 500:.6f}"))),
        Case("verify_two_units_of_t", TRAJ, (BAD,),
             _traj(_add_column("t_ms", lambda r: f"{float(r[0]) * 2000:.3f}"))),
        Case("verify_header_4mb", TRAJ, (BAD,),
             _write("t.csv", ",".join(f"c{i}_m" for i in range(400_000)) + ",c7_m\n0,1\n")),
        Case("verify_gap_1e6_s", TRAJ, (BAD,), _traj(_shift_time(450, 1e6))),
        Case("verify_epoch_time", TRAJ, (OK,), _traj(_shift_time(0, 1.7e9))),
        Case("verify_omega_1e6", TRAJ, (BAD,), _traj(_meta("omega_n", "1e6"))),
        Case("verify_omega_1e-9", TRAJ, (BAD,), _traj(_meta("omega_n", "1e-9"))),
        Case("verify_xi_5", TRAJ, (BAD,), _traj(_meta("xi", "5"))),
        Case("verify_alpha_lim_meta_200", TRAJ, (BAD,), _traj(_meta("alpha_lim_deg", "200"))),
        Case("verify_metadata_twice", TRAJ, (BAD,), _traj(lambda ls: ["# xi: 0.5"] + ls)),
        Case("verify_bom", TRAJ, (OK,), _write("t.csv", b"\xef\xbb\xbf" + _text(
            "sample_traj.csv").encode())),
        Case("verify_crlf", TRAJ, (OK,), _write("t.csv", _text("sample_traj.csv").replace(
            "\n", "\r\n"))),
        Case("verify_empty_file", TRAJ, (BAD,), _write("t.csv", "")),
        Case("verify_header_only", TRAJ, (BAD,), _traj(lambda ls: ls[:_header_index(ls) + 1])),
        Case("verify_binary_file", TRAJ, (BAD,), _write("t.csv", NOISE)),
        Case("verify_nul_bytes", TRAJ, (BAD,), _write("t.csv", "t_s,x_m\n0,\0\n")),
        Case("verify_folder_as_input", ("verify", "{d}"), (BAD,)),
        Case("verify_missing_file", ("verify", "{d}/nothing.csv"), (BAD,)),
        Case("verify_plot_is_input", (*TRAJ, "--plot", "{d}/t.csv"), (BAD,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_plot_missing_folder", (*TRAJ, "--plot", "{d}/no/a.png"), (BAD,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_plot_dev_null", (*TRAJ, "--plot", "/dev/null"), (OK,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_plot_symlink", (*TRAJ, "--plot", "{d}/link.png"), (OK,),
             _all(_write("t.csv", _text("sample_traj.csv")), _write("real.png", GOOD),
                  _symlink("link.png", "real.png")), written=("real.png",)),
        Case("verify_plot_kept_on_bad_model", (*TRAJ, "--plot", "{d}/a.png", "--omega-n", "22",
                                                "--xi", "1.5"), (BAD,),
             _all(_write("t.csv", _text("sample_traj.csv")), _write("a.png", GOOD))),
        Case("verify_limit_exceeded", (*TRAJ, "--alpha-lim", "5"), (LIMIT,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_debug_limit_exceeded", ("--debug", *TRAJ, "--alpha-lim", "5"), (LIMIT,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_alpha_lim_nan", (*TRAJ, "--alpha-lim", "nan"), (BAD,),
             _write("t.csv", _text("sample_traj.csv"))),
        Case("verify_joints_without_robot", TRAJ, (BAD,),
             _write("t.csv", "# omega_n: 22\n# xi: 0.01\nt_s,q1_deg\n0,0\n1,0\n")),
        Case("verify_binary_urdf", (*TRAJ, "--robot", "{d}/r.urdf", "--flange", "tool0"), (BAD,),
             _all(_write("t.csv", "# omega_n: 22\n# xi: 0.01\nt_s,q1_deg\n0,0\n1,0\n"),
                  _write("r.urdf", NOISE))),
        Case("verify_malformed_urdf", (*TRAJ, "--robot", "{d}/r.urdf", "--flange", "tool0"),
             (BAD,), _all(_write("t.csv", "# omega_n: 22\n# xi: 0.01\nt_s,q1_deg\n0,0\n1,0\n"),
                          _write("r.urdf", '<robot name="x"><link name="a"></robot>'))),
        Case("verify_measured_garbage", (*TRAJ, "--measured", "{d}/m.csv", "--plot", "{d}/a.png"),
             (BAD,), _all(_write("t.csv", _text("sample_traj.csv")), _write("m.csv", NOISE))),
        Case("verify_model_dup_key", (*TRAJ, "--model", "{d}/m.yaml"), (BAD,),
             _all(_write("t.csv", _text("sample_traj.csv")),
                  _write("m.yaml", "omega_n: 22.7\nxi: 0.01\nomega_n: 2.27\n"))),
        Case("verify_model_python_tag", (*TRAJ, "--model", "{d}/m.yaml"), (BAD,),
             _all(_write("t.csv", _text("sample_traj.csv")),
                  _write("m.yaml", "omega_n: !!python/object/apply:os.system ['true']\nxi: 0\n"))),
    ]
    return c


def _plan_cases() -> list[Case]:
    limits2 = ("limits: {velocity: 50.0, acceleration: 250.0, jerk: 5000.0, yaw_velocity_deg: 90, "
               "yaw_acceleration_deg: 360}\n")
    return [
        Case("plan_limits_twice", PLAN, (BAD,), _path(extra=limits2)),
        Case("plan_liquid_key_twice", PLAN, (BAD,),
             _path("liquid: {omega_n: 22.7, xi: 0.008}", "liquid: {omega_n: 22.7, xi: 0.008, "
                   "omega_n: 2.27}")),
        Case("plan_alias_bomb", PLAN, (BAD,),
             _path("  - {xyz: [0.45, -0.25, 0.40]}",
                   f"  - {{xyz: [0.45, -0.25, 0.40], name: {_alias_bomb()}}}")),
        Case("plan_recursive_alias", PLAN, (BAD,), _path("start_deg: [0, 20, 10, 0, 60, 0]",
                                                         "start_deg: &s [0, *s]")),
        Case("plan_deep_nesting", PLAN, (BAD,), _write("p.yaml", "a: " + "[" * 5000 + "]" * 5000)),
        Case("plan_python_tag", PLAN, (BAD,), _path("robot: irb140",
                                                    "robot: !!python/object/apply:os.getcwd []")),
        Case("plan_not_a_mapping", PLAN, (BAD,), _write("p.yaml", "- 1\n- 2\n")),
        Case("plan_empty", PLAN, (BAD,), _write("p.yaml", "")),
        Case("plan_binary", PLAN, (BAD,), _write("p.yaml", NOISE)),
        Case("plan_bom", PLAN, (OK,), _write("p.yaml", b"\xef\xbb\xbf" + _text(
            "sample_path.yaml").encode()), written=("out.csv",)),
        Case("plan_sample_time_1e-6", PLAN, (BAD,), _path("sample_time: 0.004",
                                                          "sample_time: 0.000001")),
        Case("plan_settle_1e6", PLAN, (BAD,), _path(extra="settle_time: 1.0e6\n")),
        Case("plan_velocity_1e-6", PLAN, (BAD,), _path("limits: {velocity: 1.0",
                                                       "limits: {velocity: 1.0e-6")),
        Case("plan_omega_1e-9", PLAN, (BAD,), _path("omega_n: 22.7", "omega_n: 1.0e-9")),
        Case("plan_omega_1e6", PLAN, (BAD,), _path("omega_n: 22.7", "omega_n: 1e6")),
        Case("plan_jerk_1e12", PLAN, (OK, BAD), _path("jerk: 100.0", "jerk: 1.0e12"),
             written=("out.csv",), max_s=120),
        Case("plan_pass_yes", PLAN, (BAD,), _path("  - {xyz: [0.45, -0.25, 0.40]}",
                                                  "  - {xyz: [0.45, -0.25, 0.40], pass: yes}")),
        Case("plan_waypoint_1e308", PLAN, (BAD,), _path("[0.45, -0.25, 0.40]", "[1e308, 0, 0]")),
        Case("plan_waypoint_unreachable", PLAN, (BAD,), _path("[0.45, -0.25, 0.40]",
                                                              "[3.0, 0, 0.4]")),
        Case("plan_start_nan", PLAN, (BAD,), _path("start_deg: [0, 20, 10, 0, 60, 0]",
                                                   "start_deg: [0, .nan, 10, 0, 60, 0]")),
        Case("plan_tool_huge", PLAN, (BAD,), _path("xyz: [0, 0, 0.10]", "xyz: [0, 0, 1e308]")),
        Case("plan_999_pass_through_optimal", (*PLAN, "--method", "optimal"), (BAD,),
             _write("p.yaml", _many_pass_through(999))),
        Case("plan_output_is_input", ("plan", "{d}/p.yaml", "-o", "{d}/p.yaml"), (BAD,), _path()),
        Case("plan_output_is_model", ("plan", "{d}/p.yaml", "-o", "{d}/m.yaml"), (BAD,),
             _all(_path("liquid: {omega_n: 22.7, xi: 0.008}", "model: m.yaml"),
                  _write("m.yaml", _text("sample_model.yaml")))),
        Case("plan_two_outputs_one_file", (*PLAN, "--plot", "{d}/out.csv"), (BAD,), _path()),
        Case("plan_rapid_missing_folder", (*PLAN, "--rapid", "{d}/no/t.mod"), (BAD,),
             _all(_path(), _write("out.csv", GOOD))),
        Case("plan_output_empty", ("plan", "{d}/p.yaml", "-o", ""), (BAD,), _path()),
        Case("plan_output_folder", ("plan", "{d}/p.yaml", "-o", "{d}"), (BAD,), _path()),
        Case("plan_output_trailing_slash", ("plan", "{d}/p.yaml", "-o", "{d}/new/"), (BAD,),
             _path()),
        Case("plan_output_dev_null", ("plan", "{d}/p.yaml", "-o", "/dev/null"), (OK,), _path()),
        Case("plan_alpha_lim_tiny_keeps_outputs", (*PLAN, "--rapid", "{d}/t.mod", "--alpha-lim",
                                                   "0.0001"), (BAD,),
             _all(_path(), _write("out.csv", GOOD), _write("t.mod", GOOD))),
        Case("plan_ctrl_c", PLAN, (ABORTED, OK), _all(_path(), _write("out.csv", GOOD)),
             written=("out.csv",), interrupt_after=2.0),
        Case("plan_alpha_lim_minus", (*PLAN, "--alpha-lim", "-3"), (BAD,), _path()),
    ]


def _bound_cases() -> list[Case]:
    b = ("bound", "{d}/p.yaml")
    return [
        Case("bound_dt_1e-5", (*b, "--dt", "1e-5"), (BAD,), _path()),
        Case("bound_dt_zero", (*b, "--dt", "0"), (BAD,), _path()),
        Case("bound_max_time_nan", (*b, "--max-time", "nan"), (BAD,), _path()),
        Case("bound_999_pass_through", b, (BAD,), _write("p.yaml", _many_pass_through(999))),
        Case("bound_jerk_1e12", b, (OK,), _path("jerk: 100.0", "jerk: 1.0e12"), max_s=120),
        Case("bound_velocity_1e-6", b, (BAD,), _path("limits: {velocity: 1.0",
                                                     "limits: {velocity: 1.0e-6")),
        Case("bound_alpha_lim_inf", (*b, "--alpha-lim", "inf"), (OK,), _path(), max_s=120),
        Case("bound_alpha_lim_tiny", (*b, "--alpha-lim", "0.0001"), (BAD,), _path()),
    ]


def _model_cases() -> list[Case]:
    m = ("model",)
    return [
        Case("model_radius_1e-9", (*m, "--radius", "1e-9", "--fill", "0.08"), (BAD,)),
        Case("model_fill_1e-12", (*m, "--radius", "0.035", "--fill", "1e-12"), (BAD,)),
        Case("model_radius_nan", (*m, "--radius", "nan", "--fill", "0.08"), (BAD,)),
        Case("model_radius_negative", (*m, "--radius", "-1", "--fill", "0.08"), (BAD,)),
        Case("model_nu_zero", (*m, "--radius", "0.035", "--fill", "0.08", "--nu", "0"), (BAD,)),
        Case("model_out_dev_full", (*m, "--radius", "0.035", "--fill", "0.08", "-o", "/dev/full"),
             (BAD,)),
        Case("model_out_empty", (*m, "--radius", "0.035", "--fill", "0.08", "-o", ""), (BAD,)),
        Case("model_out_folder", (*m, "--radius", "0.035", "--fill", "0.08", "-o", "{d}"), (BAD,)),
        Case("model_out_symlink_loop", (*m, "--radius", "0.035", "--fill", "0.08", "-o",
                                        "{d}/loop"), (BAD,),
             _all(_symlink("loop", "loop2"), _symlink("loop2", "loop"))),
        Case("model_out_dangling_symlink", (*m, "--radius", "0.035", "--fill", "0.08", "-o",
                                            "{d}/link.yaml"), (OK,),
             _symlink("link.yaml", "target.yaml"), written=("target.yaml",)),
        Case("model_out_existing", (*m, "--radius", "0.035", "--fill", "0.08", "-o",
                                    "{d}/m.yaml"), (OK,), _write("m.yaml", GOOD),
             written=("m.yaml",)),
    ]


def _synth_cases() -> list[Case]:
    s = ("synth", "{d}/out", "--omega-n", "22", "--xi", "0.01")
    return [
        Case("synth_fps_zero", (*s, "--fps", "0"), (BAD,)),
        Case("synth_duration_1e7", (*s, "--duration", "1e7"), (BAD,)),
        Case("synth_omega_1e6", ("synth", "{d}/out", "--omega-n", "1e6", "--xi", "0.01"), (BAD,)),
        Case("synth_jitter_huge", (*s, "--jitter-ms", "1e6"), (BAD,)),
        Case("synth_crop_outside", (*s, "--crop", "500,400,100,100"), (BAD,)),
        Case("synth_out_not_empty", s, (BAD,), _write("out/keep.txt", GOOD)),
        Case("synth_out_is_file", s, (BAD,), _write("out", GOOD)),
        Case("synth_out_empty", ("synth", "", "--omega-n", "22", "--xi", "0.01"), (BAD,)),
        Case("synth_ctrl_c", (*s, "--duration", "30", "--quiet"), (ABORTED,),
             interrupt_after=2.0),
        Case("synth_small", (*s, "--duration", "0.3", "--crop", "200,150,40,40", "--quiet"), (OK,),
             written=("out",)),
    ]


def _identify_cases() -> list[Case]:
    i = ("identify", "{d}/rec", "--jobs", "2")
    rec = _recording()

    def png_8bit(r: Path) -> None:   # a reference frame (last 20 %) in 8 bits
        import cv2
        import numpy as np

        _, buf = cv2.imencode(".png", np.zeros((8, 8), dtype=np.uint8))
        (r / "depth" / "000290.png").write_bytes(buf.tobytes())

    def corrupt(r: Path) -> None:
        for k in (100, 101, 102):
            p = r / "depth" / f"{k:06d}.png"
            p.write_bytes(p.read_bytes()[:300])

    def decreasing(r: Path) -> None:   # one frame out of order: dropped, counted, warned
        lines = (r / "frames.csv").read_text().splitlines()
        lines[10], lines[11] = lines[11], lines[10]
        (r / "frames.csv").write_text("\n".join(lines) + "\n")

    def shuffled(r: Path) -> None:     # 10 of them: a broken clock, refused
        lines = (r / "frames.csv").read_text().splitlines()
        lines[10:21] = lines[10:21][::-1]
        (r / "frames.csv").write_text("\n".join(lines) + "\n")

    def bom(r: Path) -> None:
        for name in ("frames.csv", "intrinsics.json", "recording.yaml"):
            if (r / name).exists():
                (r / name).write_bytes(b"\xef\xbb\xbf" + (r / name).read_bytes())

    def fifo(r: Path) -> None:
        os.mkfifo(r / "depth" / "fifo.png")
        _frames_line(5, "0.160000,depth/fifo.png")(r)

    def dup_json(r: Path) -> None:
        k = json.loads((r / "intrinsics.json").read_text())
        (r / "intrinsics.json").write_text(json.dumps(k)[:-1] + ', "width": 1}')

    return [
        Case("identify_start_negative", (*i, "--start", "-5"), (BAD,), rec),
        Case("identify_end_zero", (*i, "--end", "0"), (BAD,), rec),
        Case("identify_start_after_end", (*i, "--start", "1e6"), (BAD,), rec),
        Case("identify_jobs_huge", (*i[:2], "--jobs", "100000"), (BAD,), rec),
        Case("identify_out_folder", (*i, "-o", "{d}"), (BAD,), rec),
        Case("identify_out_empty", (*i, "-o", ""), (BAD,), rec),
        Case("identify_out_into_recording", (*i, "-o", "{d}/rec/frames.csv"), (BAD,), rec),
        Case("identify_plot_to_proc_keeps_model", (*i, "-o", "{d}/m.yaml", "--plot",
                                                   "/proc/p.png"), (BAD,),
             _all(rec, _write("m.yaml", GOOD)), max_s=120),
        Case("identify_fifo_frame", i, (BAD,), _recording(fifo)),
        Case("identify_frames_bom", i, (OK,), _recording(bom), max_s=120),
        Case("identify_corrupt_pngs", i, (OK,), _recording(corrupt), max_s=120),
        Case("identify_8bit_png", i, (BAD,), _recording(png_8bit), max_s=120),
        Case("identify_bad_header", i, (BAD,), _recording(_frames_line(0, "time,file"))),
        Case("identify_timestamp_underscore", i, (BAD,),
             _recording(_frames_line(3, "0_1,depth/000002.png"))),
        Case("identify_timestamps_decreasing", i, (OK,), _recording(decreasing)),
        Case("identify_timestamps_shuffled", i, (BAD,), _recording(shuffled)),
        Case("identify_intrinsics_dup", i, (BAD,), _recording(dup_json)),
        Case("identify_intrinsics_missing", i, (BAD,),
             _recording(lambda r: (r / "intrinsics.json").unlink())),
        Case("identify_recording_yaml_bomb", i, (BAD,), _recording(
            lambda r: (r / "recording.yaml").write_text(f"source: {_alias_bomb()}\n"))),
        Case("identify_recording_yaml_dup", i, (BAD,), _recording(
            lambda r: (r / "recording.yaml").write_text("depth_scale: 1000\ndepth_scale: 1\n"))),
        Case("identify_empty_listing", i, (BAD,),
             _recording(lambda r: (r / "frames.csv").write_text("t,file\n"))),
        # the sample takes a few seconds; a run that ends before the signal must still be clean
        Case("identify_ctrl_c", (*i, "-o", "{d}/m.yaml"), (ABORTED, OK), _all(rec, _write(
            "m.yaml", GOOD)), written=("m.yaml",), interrupt_after=1.0),
    ]


def _export_cases() -> list[Case]:
    planned = _write("j.csv", "# robot: irb140\n# tool: 0,0,0.1,180,0,0\n# omega_n: 22.7\n# xi: 0.008\n"
                     "t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n"
                     + "".join(f"{k * 0.004:.3f},0,20,10,0,60,0\n" for k in range(50)))
    return [
        Case("rapid_output_is_input", ("rapid", "{d}/j.csv", "-o", "{d}/j.csv"), (BAD,), planned),
        Case("rapid_output_empty", ("rapid", "{d}/j.csv", "-o", ""), (BAD,), planned),
        Case("rapid_spacing_nan", ("rapid", "{d}/j.csv", "-o", "{d}/m.mod", "--spacing", "nan"),
             (BAD,), planned),
        Case("ros_yaml_and_mcap_same_file", ("ros", "{d}/j.csv", "--yaml", "{d}/x", "--mcap",
                                             "{d}/x"), (BAD,), planned),
        Case("ros_yaml_dev_full", ("ros", "{d}/j.csv", "--yaml", "/dev/full"), (BAD,), planned),
        Case("ros_mcap_folder", ("ros", "{d}/j.csv", "--mcap", "{d}"), (BAD,), planned),
        Case("stream_log_empty", ("stream", "{d}/j.csv", "--log", ""), (BAD,), planned),
        Case("egm_sim_duration_nan", ("egm-sim", "--duration", "nan"), (BAD,)),
    ]


def _cli_cases() -> list[Case]:
    return [
        Case("cli_unknown_command", ("fly",), (BAD,)),
        Case("cli_debug_usage_error", ("--debug", "verify", "--no-such-flag", "x"), (BAD,)),
        Case("cli_debug_input_error", ("--debug", "verify", "{d}/missing.csv"), (BAD,)),
    ]


QUICK = {"verify_cell_underscore", "verify_header_4mb", "verify_gap_1e6_s", "verify_plot_is_input",
         "plan_limits_twice", "plan_alias_bomb", "plan_rapid_missing_folder", "bound_dt_1e-5",
         "model_fill_1e-12", "model_out_dev_full", "synth_duration_1e7",
         "ros_yaml_and_mcap_same_file"}
"""A sample of the classes for the default test run (refusals before any heavy work)."""


def cases() -> list[Case]:
    """Every case of the corpus."""
    out = (_verify_cases() + _plan_cases() + _bound_cases() + _model_cases() + _synth_cases()
           + _identify_cases() + _export_cases() + _cli_cases())
    names = [c.name for c in out]
    assert len(names) == len(set(names)), "case names must be unique"
    assert QUICK <= set(names)
    return [replace(c, quick=c.name in QUICK) for c in out]


def materialise(case: Case, folder: Path) -> list[str]:
    """Write the case's files into ``folder``; its command line with ``{d}`` filled in."""
    folder.mkdir(parents=True, exist_ok=True)
    case.make(folder)
    return [a.replace("{d}", str(folder)) for a in case.args]


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.strip().splitlines()[0], "\nusage: hostile_corpus.py OUT_DIR", file=sys.stderr)
        return 2
    root = Path(argv[0])
    index = {}
    for case in cases():
        args = materialise(case, root / case.name)
        index[case.name] = {"args": args, "allowed": list(case.allowed), "quick": case.quick}
    (root / "cases.json").write_text(json.dumps(index, indent=1) + "\n")
    print(f"{len(index)} cases in {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
