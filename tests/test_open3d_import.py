"""slosh_cli/core/identify/open3d_import.py: open3d without dash until its plotly viewer is used,
and the viewer still there when it is (a fresh interpreter each: open3d may be loaded here)."""

import subprocess
import sys

CODE = """
import sys
from slosh_cli.core.identify.open3d_import import import_open3d
o3d = import_open3d()
pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]))
plane, inliers = pc.segment_plane(0.01, 3, 50)
assert abs(abs(plane[2]) - 1) < 1e-9 and len(inliers) == 4, plane
print("dash" in sys.modules, "plotly" in sys.modules)
fig = o3d.visualization.get_plotly_fig([pc])      # the real viewer, loaded on this call
print("dash" in sys.modules, type(fig).__module__.split(".")[0])
"""


def test_open3d_without_its_viewer_until_it_is_used():
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    before, after = r.stdout.split("\n")[:2]
    assert before == "False False"          # nothing of dash or plotly loaded by the import
    assert after == "True plotly"           # the viewer works when called


def test_an_open3d_already_imported_is_returned_as_is():
    code = "import open3d, sys\nfrom slosh_cli.core.identify.open3d_import import import_open3d\n" \
           "assert import_open3d() is open3d\nprint(type(sys.modules['open3d.visualization.draw_plotly']).__name__, " \
           "hasattr(sys.modules['open3d.visualization.draw_plotly'], '_slosh_stand_in'))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "module False"
