"""The README's element example runs as printed and gives the numbers it quotes.

Oracle: Kirchhoff's centre deflection of a clamped square plate under a uniform
load, w = 0.00126532 q a^4 / D (Timoshenko & Woinowsky-Krieger, Theory of Plates
and Shells; skfgrow.verification.PLATE_COEFFICIENTS); the solid shell at
L/t = 100 sits slightly above it by its transverse shear.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from skfgrow.verification import PLATE_COEFFICIENTS

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_element_example_of_the_readme():
    text = README.read_text()
    section = text.split("## The element, in one call", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    points, res = scope["points"], scope["res"]
    assert res.front.shape == res.back.shape == points.shape
    centre = np.argmin(np.linalg.norm(points[:, :2], axis=1))
    w = -0.5 * (res.front[centre, 2] + res.back[centre, 2])
    D = 1e6 * 1e-2 ** 3 / (12 * (1 - 0.3 ** 2))
    kirchhoff = PLATE_COEFFICIENTS["clamped"] * 1.0 / D      # q = 1 Pa, a = 1 m
    # the figures the README quotes under the example
    quoted = re.search(r"The centre sinks ([\d.]+) m, ([\d.]+) times Kirchhoff", section)
    assert abs(w - float(quoted.group(1))) < 5e-6
    assert abs(w / kirchhoff - float(quoted.group(2))) < 5e-5
    assert 1.0 < w / kirchhoff < 1.01
