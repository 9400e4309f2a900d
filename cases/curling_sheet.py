"""Curling sheet (thesis 4.5): bend and shrink morphogen on one half rolls the sheet up.

Run it:  skfgrow run cases/curling_sheet.py --out runs/curling_sheet
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import curling_sheet


def build(**overrides):
    return curling_sheet(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/curling_sheet")["measures"])
