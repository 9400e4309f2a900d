"""Assemble docs/benchmarks.md from the fragments the benchmark scripts write.

    python benchmarks/merge_docs.py

Fragments (each written by its script): benchmarks_element.md (assembly.py),
benchmarks_solvers.md (solvers.py), step_cost.md (step_cost.py), benchmarks_blocking.md (blocking.py),
growth_speed_accuracy.md (growth_speed_accuracy.py), diffusion_refinement.md
(diffusion_refinement.py), source_speed_accuracy.md (source_speed_accuracy.py),
benchmarks_diffusion.md
(diffusion.py), benchmarks_remesh.md
(remesh.py), benchmarks_contact.md (contact.py), benchmarks_equilibrium.md
(equilibrium.py), benchmarks_reproducible.md (reproducible_solver.py),
benchmarks_suite.md (test_suite.py).  A missing fragment is listed as not yet measured.
"""
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"
FRAGMENTS = [("benchmarks_element.md", "benchmarks/assembly.py"),
             ("benchmarks_solvers.md", "benchmarks/solvers.py"),
             ("step_cost.md", "benchmarks/step_cost.py"),
             ("benchmarks_blocking.md", "benchmarks/blocking.py"),
             ("growth_speed_accuracy.md", "benchmarks/growth_speed_accuracy.py"),
             ("diffusion_refinement.md", "benchmarks/diffusion_refinement.py"),
             ("source_speed_accuracy.md", "benchmarks/source_speed_accuracy.py"),
             ("benchmarks_diffusion.md", "benchmarks/diffusion.py"),
             ("benchmarks_remesh.md", "benchmarks/remesh.py"),
             ("benchmarks_contact.md", "benchmarks/contact.py"),
             ("benchmarks_equilibrium.md", "benchmarks/equilibrium.py"),
             ("benchmarks_reproducible.md", "benchmarks/reproducible_solver.py"),
             ("benchmarks_suite.md", "benchmarks/test_suite.py")]

parts = ["# Benchmarks", "",
         "Speed is measured here, never in tests.  Every table is written by the script named",
         "in its section (medians of several runs; ratios measured in the same run).  The",
         "machine has 2 cores and was shared with other work while these ran: treat",
         "absolute times as ±30 %, ratios as more reliable.", "",
         "Plate speed against accuracy (plain, ans, Morley): see",
         "[verification.md](verification.md#7-plate-speed-against-accuracy).", ""]
for name, script in FRAGMENTS:
    path = DOCS / name
    parts.append(f"<!-- from {script} -->")
    parts.append(path.read_text() if path.exists() else f"*{script}: not yet measured.*\n")
(DOCS / "benchmarks.md").write_text("\n".join(parts) + "\n")
